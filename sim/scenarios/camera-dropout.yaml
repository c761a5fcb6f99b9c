description: Static pinch of the banana; the camera stops delivering frames for 1.5 s from t = 2 s.
object: banana
human: {side: front, mode: pinch, motion: still}
faults:
  camera_dropout: {start: 2.0, duration: 1.5}
