description: Person pushes the pear toward the gripper once the arm moves (stops 12 cm from the TCP).
object: pear
human:
  side: front
  mode: pinch
  motion: toward-gripper
  motion_params: {trigger: arm_moved, delay: 0.3, speed: 0.08, stop_distance: 0.12, max_travel: 0.15}
