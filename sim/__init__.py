"""MuJoCo simulation of the handover world: Panda, eye-in-hand RGB-D camera, human, objects."""

import os

# Headless rendering on the CPU; set before mujoco is imported anywhere.
os.environ.setdefault("MUJOCO_GL", "egl")
