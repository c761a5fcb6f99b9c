# expect: 4:20: one_shot 'one_shot': parameter 'policy': must be one of on_success, on_completion (did you mean 'on_completion'?)
root:
  type: one_shot
  params: {policy: on_complete}
  child: {type: Success}
