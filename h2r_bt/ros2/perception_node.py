"""Perception workers on another machine (``h2r ros perceive``): frames in, stamped results out.

The paper ran its detector, segmentation and grasp networks on separate computers. Here the
same :class:`perception.workers.PerceptionPipeline` (concurrent mode: each worker on the newest
frame, dropping what it cannot keep up with) is fed by a :class:`~h2r_bt.ros2.camera.Ros2Camera`
and, at ``perception.rate_hz``, every new snapshot is published:

- ``perception.grasp_topic`` (``geometry_msgs/PoseStamped``): ``T_base_grasp`` of the selected
  grasp in the base frame, stamped with the frame's capture time (only when there is a grasp);
- ``perception.result_topic`` (``std_msgs/String``): :func:`snapshot_to_json` of the snapshot
  (frame seq/stamp, age, staleness, each worker's seq/latency/error, target, grasp, candidates).
"""

from __future__ import annotations

import json
import math
import threading
from typing import Any, Optional

import numpy as np
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import String

from h2r_bt.config import get
from h2r_bt.ros2 import convert
from h2r_bt.ros2.node import RosNode, qos


def _num(x: Any) -> Any:
    """JSON-safe number: non-finite floats become None."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(a: Optional[np.ndarray]) -> Optional[list]:
    return None if a is None else [_num(v) for v in np.asarray(a, float).ravel()]


def snapshot_to_json(snap: Any) -> dict:
    """A :class:`perception.types.PerceptionSnapshot` as plain JSON data (no images or masks)."""
    target = grasp = None
    if snap.target is not None:
        t = snap.target
        target = {"bbox": list(map(int, t.bbox)), "mean_depth": _num(t.mean_depth),
                  "centroid_base": _vec(t.centroid_base), "pixels": int(t.pixels),
                  "label": t.label, "score": _num(t.score)}
    if snap.grasp is not None:
        g = snap.grasp
        grasp = {"position_base": _vec(g.position_base), "approach_base": _vec(g.approach_base),
                 "closing_axis_base": _vec(g.closing_axis_base), "angle": _num(g.angle),
                 "width": _num(g.width), "width_raw": _num(g.width_raw),
                 "width_px": _num(g.width_px), "quality": _num(g.quality),
                 "pixel": list(map(int, g.pixel)), "depth": _num(g.depth),
                 "T_base_grasp": _vec(g.T_base_grasp)}
    slots = {name: {"seq": s.seq, "stamp": _num(s.stamp), "latency": _num(s.latency),
                    "compute_s": _num(s.compute_s), "error": s.error, "stale": bool(s.stale)}
             for name, s in snap.slots.items()}
    return {"seq": snap.seq, "frame_stamp": _num(snap.frame_stamp), "taken": _num(snap.taken),
            "age": _num(snap.age), "stale": bool(snap.stale), "reason": snap.reason,
            "errors": dict(snap.errors), "slots": slots, "target": target, "grasp": grasp,
            "candidates": [{"bbox": list(map(int, c.bbox)), "score": _num(c.score),
                            "label": c.label, "mean_depth": _num(c.mean_depth)}
                           for c in snap.candidates]}


class PerceptionNode:
    """Publish a running pipeline's snapshots (newest only, at most ``perception.rate_hz``)."""

    def __init__(self, ros: RosNode, cfg: dict, pipeline: Any, base_frame: str):
        p = get(cfg, "perception")
        self.pipeline = pipeline
        self._base_frame = base_frame
        q = qos(get(p, "qos"))
        self._grasp_pub = ros.node.create_publisher(PoseStamped, str(get(p, "grasp_topic")), q)
        self._result_pub = ros.node.create_publisher(String, str(get(p, "result_topic")), q)
        self._last_key: Optional[tuple] = None
        self._lock = threading.Lock()
        self.published = 0
        self._timer = ros.node.create_timer(1.0 / float(get(p, "rate_hz")), self.publish_once)

    def publish_once(self) -> bool:
        """Publish the newest snapshot if it differs from the last published; True if it did."""
        snap = self.pipeline.snapshot()
        if snap.seq is None:
            return False
        key = (snap.seq, snap.grasp is not None, tuple(sorted(snap.errors)))
        with self._lock:
            if key == self._last_key:
                return False
            self._last_key = key
            self.published += 1
        if snap.grasp is not None:
            self._grasp_pub.publish(convert.matrix_to_pose(snap.grasp.T_base_grasp,
                                                           snap.frame_stamp, self._base_frame))
        self._result_pub.publish(String(data=json.dumps(snapshot_to_json(snap))))
        return True
