description: Static pinch of the tuna can while a second person stands behind, plus desk clutter.
object: tuna
human: {side: front, mode: pinch, motion: still}
background_person: true
clutter: 3
