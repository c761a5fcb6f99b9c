description: Cracker box (biscuits) held with its 15.8 cm face toward the robot, wider than the 7 cm gripper.
object: biscuits
object_rpy_deg: [0.0, 0.0, 90.0]
human: {side: front, mode: pinch, motion: still}
