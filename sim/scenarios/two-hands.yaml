description: Person in front holds the mustard bottle with both hands, one on each side.
object: mustard
human: {side: front, mode: two-hands, motion: still}
