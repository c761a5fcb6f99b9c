description: Bridge test - gather state each tick, move from home to the start pose, succeed.
blackboard:
  outcome: null
  reasons: []
root:
  type: sequence
  name: Trip
  params: {memory: false}
  children:
    - type: GatherPerception
      name: Gather
    - type: sequence
      name: Moves
      params: {memory: true}
      children:
        - type: MoveToNamedPose
          name: ToStart
          params: {pose: start, timeout_s: 15.0}
        - type: SetOutcome
          name: Done
          params: {outcome: success, reason: "at the start pose"}
