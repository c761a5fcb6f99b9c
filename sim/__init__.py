"""MuJoCo simulation of the handover world: Panda, eye-in-hand RGB-D camera, human, objects.

Entry points: :func:`sim.world.HandoverWorld` (or :func:`sim.build_world`),
:func:`sim.scenarios.load_scenario`, :func:`sim.scenarios.list_scenarios`. See sim/README.md.
"""

import os

# Headless rendering on the CPU; set before mujoco (and PyOpenGL) are imported anywhere.
os.environ.setdefault("MUJOCO_GL", "egl")
if os.environ["MUJOCO_GL"] in ("egl", "osmesa"):
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def build_world(scenario, seed: int = 0, **kw):
    """``HandoverWorld(scenario, seed, **kw)``; see :mod:`sim.world`."""
    from sim.world import HandoverWorld

    return HandoverWorld(scenario, seed, **kw)
