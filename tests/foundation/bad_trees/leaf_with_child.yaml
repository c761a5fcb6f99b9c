# expect: 5:3: WaitFor 'WaitFor' is a leaf and takes no 'child'
root:
  type: WaitFor
  params: {duration_s: 1}
  child: {type: Success}
