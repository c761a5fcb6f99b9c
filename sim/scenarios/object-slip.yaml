description: Static pinch of the strawberry; it slips out of the person's hand at t = 2.5 s.
object: strawberry
human: {side: front, mode: pinch, motion: still}
faults:
  object_slip: {time: 2.5}
