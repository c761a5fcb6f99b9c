description: Person changes their mind and pulls the plum back 25 cm a second after the arm starts.
object: plum
human:
  side: front
  mode: pinch
  motion: withdraw
  motion_params: {trigger: arm_moved, delay: 1.0, offset: [-0.25, 0.0, 0.0], speed: 0.25}
