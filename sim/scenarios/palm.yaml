description: Person in front offers the spam can lying on the open palm.
object: spam
human: {side: front, mode: palm, motion: still}
