description: Person beside the desk on the robot's left presents the custard box pinched from above.
object: custard
human: {side: left, mode: pinch, motion: still}
