description: Person in front holds the spam can still, pinched from above.
object: spam
human: {side: front, mode: pinch, motion: still}
