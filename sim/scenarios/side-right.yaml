description: Person beside the desk on the robot's right presents the jelly box pinched from above.
object: jelly
human: {side: right, mode: pinch, motion: still}
