# expect: 6:13: unknown node type 'WaitForr' (did you mean 'WaitFor'?)
root:
  type: sequence
  name: Main
  children:
    - type: WaitForr
      params: {duration_s: 1.0}
