# expect: 9:13: duplicate name 'Step' among the children of sequence 'Main' (first at line 7)
root:
  type: sequence
  name: Main
  children:
    - type: Success
      name: Step
    - type: Failure
      name: Step
