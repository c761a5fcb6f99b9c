# expect: 5:24: unknown tree parameter '$timeout' (known: timeout_s)
params: {timeout_s: 3.0}
root:
  type: WaitFor
  params: {duration_s: $timeout}
