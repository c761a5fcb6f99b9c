description: Person in front pinches the spam can and never lets go, even when the gripper pulls.
object: spam
human: {side: front, mode: pinch, motion: still, release: never}
