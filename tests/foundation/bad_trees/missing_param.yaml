# expect: 5:7: retry 'Again': missing required parameter 'num_failures' (int: FAILURE only after this many failures in a row)
root:
  type: sequence
  children:
    - type: retry
      name: Again
      child: {type: Failure}
