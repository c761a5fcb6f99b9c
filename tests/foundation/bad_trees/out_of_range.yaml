# expect: 4:25: repeat 'repeat': parameter 'num_success': -3 is outside [-1, inf]
root:
  type: repeat
  params: {num_success: -3}
  child: {type: Success}
