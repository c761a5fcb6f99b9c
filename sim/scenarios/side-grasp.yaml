description: Person in front holds the sugar box from its side, thumb up.
object: sugar
human: {side: front, mode: side, motion: still}
