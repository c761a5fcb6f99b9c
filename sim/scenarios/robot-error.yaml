description: Static pinch of the spam can; the robot reports an injected error 3 s in.
object: spam
human: {side: front, mode: pinch, motion: still}
faults:
  robot_error: {time: 3.0}
