"""Rendered handover frames (640x480, with truth) for the perception tests.

Frames come from :class:`sim.world.HandoverWorld` with the person presenting at once
(``human.arrive.duration`` short) so a test renders only a few frames per world.
"""

from __future__ import annotations

import warnings
from functools import lru_cache

MODES = {  # presentation mode -> scenario overrides on static-pinch
    "pinch": (),
    "side-grasp": ("human.mode=side",),
    "palm": ("human.mode=palm",),
    "two-hands": ("human.mode=two-hands",),
    "left": ("human.side=left",),
    "right": ("human.side=right",),
}
NOTHING = {
    "empty-hand": ("human.mode=empty", "object=none"),
    "no-human": ("human.present=false",),
}


def frames(overrides=(), seed: int = 0, start: float = 0.3, count: int = 1,
           every: float = 1 / 30, noise: bool = True):
    """``count`` frames from ``start`` s, ``every`` s apart, of static-pinch with overrides."""
    from sim.world import HandoverWorld

    ov = ["human.arrive.duration=0.1", f"camera.noise={'true' if noise else 'false'}", *overrides]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        world = HandoverWorld("static-pinch", seed, overrides=ov)
    try:
        world.advance(start)
        out = [world.camera.latest()]
        for _ in range(count - 1):
            world.advance(every)
            out.append(world.camera.latest())
        return out
    finally:
        world.close()


@lru_cache(maxsize=None)
def one(name: str, seed: int = 0, noise: bool = True):
    """One frame of a named case from MODES or NOTHING (cached for the test session)."""
    table = {**MODES, **NOTHING}
    return frames(table[name], seed=seed, noise=noise)[0]
