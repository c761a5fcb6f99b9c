# expect: 7:7: inverter 'Not' needs exactly one child, has 2
root:
  type: sequence
  children:
    - type: inverter
      name: Not
      children:
        - {type: Success}
        - {type: Failure}
