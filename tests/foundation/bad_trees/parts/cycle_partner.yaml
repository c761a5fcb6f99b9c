# Part of include_cycle.yaml: includes it back.
root:
  type: selector
  children:
    - {type: Success}
    - include: ../include_cycle.yaml
