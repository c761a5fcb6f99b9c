# expect: 6:4: malformed YAML: ...
root:
  type: sequence
  children:
    - type: Success
   - type: Failure
