# expect: 6:16: include not found: parts/missing.yaml ...
root:
  type: selector
  children:
    - {type: Failure}
    - include: parts/missing.yaml
