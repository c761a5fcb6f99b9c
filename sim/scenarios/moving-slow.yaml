description: Person in front sways the lemon slowly (about 3 cm, 0.25 Hz) during the whole handover.
object: lemon
human:
  side: front
  mode: pinch
  motion: drift
  motion_params: {amplitude: [0.03, 0.03, 0.02], frequency: 0.25}
