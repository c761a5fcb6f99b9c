# expect: 6:5: WaitFor 'Settle': unknown parameter 'duration' (did you mean 'duration_s'?) (parameters: duration_s)
root:
  type: WaitFor
  name: Settle
  params:
    duration: 1.0
