description: >
  Person beside the desk on the robot's right presents the custard box pinched from above (the
  mirror image of side-left: the other hand, the thumb on the other side).
object: custard
human: {side: right, mode: pinch, motion: still}
