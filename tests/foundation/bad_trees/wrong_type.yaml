# expect: 5:24: timeout 'Limit': parameter 'duration_s': expected float, got str 'ten'
root:
  type: timeout
  name: Limit
  params: {duration_s: ten}
  child: {type: Running}
