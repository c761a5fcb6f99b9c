description: >
  Recovery after a robot error or a sensed contact (the paper, Sec. IV-E): stop the arm, open the
  gripper, wait 3 s on the run's clock, clear the error, go home. Included by the handover trees.
params:
  wait_s: 3.0            # s, the paper's pause before moving again
  home: home             # named pose (robot.yaml) to return to
inputs: [robot_state]       # written by the parent tree's GatherPerception
root:
  type: sequence
  name: Recovery
  params: {memory: true}
  children:
    - type: StopArm
      name: Stop
    - type: OpenGripper
      name: Open
    - type: WaitFor
      name: Pause
      params: {duration_s: $wait_s}
    - type: ClearRobotError
      name: ClearError
    - type: MoveToNamedPose
      name: Home
      params: {pose: $home}
