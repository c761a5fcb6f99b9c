description: Person in front holds the peach with a slight physiological tremor (4 mm, 8 Hz).
object: peach
human:
  side: front
  mode: pinch
  motion: tremor
  motion_params: {amplitude: [0.004, 0.004, 0.004], frequency: 8.0}
