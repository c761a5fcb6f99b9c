"""The Clock port on ROS time: the node's clock (``/clock`` when ``use_sim_time`` is set)."""

from __future__ import annotations

import time

from rclpy.node import Node


class Ros2Clock:
    """``now()`` in seconds on the node clock: system time, or sim time from ``/clock``.

    With sim time the clock reads 0 until the first ``/clock`` message; :meth:`wait_until_active`
    blocks (wall time) until then.
    """

    def __init__(self, node: Node):
        self._clock = node.get_clock()

    def now(self) -> float:
        return self._clock.now().nanoseconds * 1e-9

    @property
    def uses_sim_time(self) -> bool:
        return self._clock.ros_time_is_active

    def wait_until_active(self, timeout_s: float) -> bool:
        """True once the clock reads > 0 (sim time started), False after ``timeout_s`` wall s."""
        deadline = time.monotonic() + timeout_s
        while self.now() <= 0.0:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.005)
        return True
