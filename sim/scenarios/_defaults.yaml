# Defaults every scenario starts from; a scenario file lists only what differs.
# Field reference: sim/README.md ("Scenario files").
description: ""
object: spam                      # one of sim/objects.yaml, or none
object_rpy_deg: [0.0, 0.0, 0.0]   # extra turn of the object in the hand (deg)
human:
  present: true                   # false: nobody in front of the robot
  side: front                     # front | left | right
  mode: pinch                     # pinch | side | palm | two-hands | empty (open hand, no object)
  motion: still                   # still | tremor | drift | move-after-start | toward-gripper | withdraw
  motion_params:
    amplitude: [0.004, 0.004, 0.004]   # m, tremor/drift amplitude per axis (world)
    frequency: 5.0                # Hz, tremor/drift base frequency
    trigger: arm_moved            # arm_moved | time: when move-after-start/toward-gripper/withdraw begin
    delay: 0.5                    # s after the arm first moves
    start_time: 3.0               # s, with trigger: time
    offset: [0.0, 0.10, 0.05]     # m (forward, right, up of the person): move-after-start target
    speed: 0.10                   # m/s
    stop_distance: 0.12           # m, toward-gripper stops this far from the TCP
    max_travel: 0.15              # m, toward-gripper moves at most this far
  arrive: {start: 0.0, duration: 1.0}   # s: the hand rises from rest to the presentation pose
  present_offset: [0.0, 0.0, 0.0] # m, shift of the presentation point (world)
  release: cooperative            # cooperative (lets go when both fingers hold and pull) | never
background_person: false
clutter: 0                        # number of objects lying on the desk
camera:
  resolution: full                # full (camera.yaml) | low (sim.yaml camera.low_resolution) | [w, h]
  noise: true                     # depth noise, edge holes, RGB noise
faults:
  camera_dropout: null            # {start: s, duration: s}: no new frames in that window
  robot_error: null               # {time: s}: the robot reports an 'injected' error
  object_slip: null               # {time: s}: the hand loses the object
time_limit: 30.0                  # s of sim time a run may take
