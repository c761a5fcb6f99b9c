"""Clock implementations. Simulation provides its own clock (sim time)."""

from __future__ import annotations

import time


class WallClock:
    """Monotonic wall time in seconds (for the real robot without ROS time)."""

    def now(self) -> float:
        return time.monotonic()


class ManualClock:
    """A clock that moves only when told to: for unit tests of time-based behaviours."""

    def __init__(self, start: float = 0.0):
        self._t = float(start)

    def now(self) -> float:
        return self._t

    def advance(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError("a clock does not run backwards")
        self._t += seconds

    def set(self, t: float) -> None:
        if t < self._t:
            raise ValueError("a clock does not run backwards")
        self._t = float(t)
