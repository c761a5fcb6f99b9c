description: >
  Person on the robot's right pinches the jelly box from above, seen end-on, the fingers down
  the face toward the person: they leave 15 mm of it free above the bottom at the near end,
  less than the gripper's 22 mm finger pads, on the only axis a 70 mm gripper can close on (the
  others are 73 and 85 mm). There is no safe grasp: the arm must abort before touching the hand
  and never close the gripper on it.
object: jelly
human: {side: right, mode: pinch, motion: still}
