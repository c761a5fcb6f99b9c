# expect: 7:21: CheckBlackboard 'Ready' reads blackboard key 'handover/ready' but nothing writes it (no leaf in the tree, no 'blackboard:' or 'inputs:' entry, not provided by the environment)
root:
  type: sequence
  children:
    - type: CheckBlackboard
      name: Ready
      params: {key: handover/ready, value: true}
