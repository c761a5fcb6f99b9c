description: Person moves the spam can 10 cm to their right and 5 cm up half a second after the arm starts.
object: spam
human:
  side: front
  mode: pinch
  motion: move-after-start
  motion_params: {trigger: arm_moved, delay: 0.5, offset: [0.0, 0.10, 0.05], speed: 0.10}
