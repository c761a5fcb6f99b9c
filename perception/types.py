"""Immutable results that perception workers write and the tree reads.

Every worker result is a :class:`Stamped` value: which frame it came from (``seq``, capture
``stamp``), when it was ready, how long the computation took, and either a value or an error
string. A :class:`PerceptionSnapshot` bundles one consistent set (all from one frame) for one tree
tick. Arrays inside are read-only so a snapshot can be shared between threads without copies.

Image conventions: masks are ``HxW`` bool at the frame's resolution; pixels are (row, col);
bounding boxes are ``(x0, y0, x1, y1)`` in pixels, x1/y1 exclusive (x = column, y = row).
Poses and points in the robot base frame follow ``h2r_bt.ports``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

import numpy as np

from h2r_bt.ports import Frame


def frozen(array: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """Mark an array read-only (no copy) so it can be shared safely; None passes through."""
    if array is not None:
        array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Stamped:
    """One worker's output for one frame.

    ``stamp`` is the frame's capture time and ``done`` the clock time the result was stored
    (both on the pipeline's clock); ``latency = done - stamp`` is the age of the result when it
    appeared. ``compute_s`` is the wall time the worker spent on it. Exactly one of ``value`` and
    ``error`` is set (``error`` is ``"ExceptionType: message"``).
    """

    worker: str
    seq: int
    stamp: float
    done: float
    compute_s: float
    value: Any = None
    error: Optional[str] = None

    @property
    def latency(self) -> float:
        return self.done - self.stamp

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Candidate:
    """A detector's object candidate: box, pixel mask (may include touching human pixels for the
    depth detector; the grasp layer removes them), detector score and label."""

    bbox: tuple[int, int, int, int]
    mask: Optional[np.ndarray]
    score: float
    label: str
    mean_depth: float  # m, over valid pixels of the mask (or box), before human removal


@dataclass(frozen=True)
class Detections:
    """The detection worker's output: candidates nearest first (persons never included)."""

    candidates: tuple[Candidate, ...]
    backend: str


@dataclass(frozen=True)
class HumanMask:
    """A segmentation worker's output: the human pixels one method found."""

    mask: np.ndarray
    method: str


@dataclass(frozen=True)
class Target:
    """The handover object chosen in the grasp layer (human pixels removed).

    ``mean_depth`` is the mean valid depth (m) of ``mask``; ``centroid_camera`` its 3-D mean in
    the camera optical frame and ``centroid_base`` the same in the robot base frame.
    """

    bbox: tuple[int, int, int, int]
    mask: np.ndarray
    mean_depth: float
    centroid_camera: np.ndarray
    centroid_base: np.ndarray
    pixels: int
    label: str
    score: float


@dataclass(frozen=True)
class Grasp:
    """The best grasp, GG-CNN style: top-down along the camera's viewing axis at capture.

    - ``position_base``: grasp centre on the object surface (m, base frame).
    - ``approach_base``: unit approach axis = camera optical z at capture, in the base frame.
    - ``angle``: rotation of the closing axis about the approach axis (rad), GG-CNN/Cornell image
      convention (counter-clockwise from the image column axis, rows down).
    - ``closing_axis_base``: unit vector between the fingers (base frame), ``R_base_grasp`` the
      rotation with columns (closing axis, approach x closing, approach) and ``T_base_grasp``.
    - ``width``: opening in metres (``width_px * depth / fx``) clipped to the gripper's maximum,
      ``width_raw`` before clipping, ``width_px`` in image pixels.
    - ``quality``: GG-CNN quality at the chosen pixel; ``pixel`` (row, col) in the frame;
      ``depth``: camera-frame z of the point (m); ``position_camera`` the point in the camera frame.
    - ``fingers_clear``: the gripper keeps off the person (grasp.jaw_clearance): its finger
      footprints (opened for ``width``) hit no human pixel in the image and its whole volume
      (fingers, hand body, swept along the approach) stays ``min_clearance_m`` from every human
      point; False when no candidate managed that and this is simply the best one.
    - ``rotation_deg``: the rotation of GG-CNN's input crop this grasp came from (grasp.rotations).
    - ``clearance_m``: the gripper volume's distance to the nearest human point (inf: none seen,
      or the volume check off; nan: not clear, not measured).
    """

    position_base: np.ndarray
    approach_base: np.ndarray
    closing_axis_base: np.ndarray
    R_base_grasp: np.ndarray
    T_base_grasp: np.ndarray
    angle: float
    width: float
    width_raw: float
    width_px: float
    quality: float
    pixel: tuple[int, int]
    depth: float
    position_camera: np.ndarray
    fingers_clear: bool = True
    rotation_deg: float = 0.0
    clearance_m: float = float("inf")


@dataclass(frozen=True)
class GraspResult:
    """The grasp layer's output for one frame.

    ``human_mask`` is the union of the body and hand masks; ``blocked`` the dilated union used to
    keep grasps away from people (the 5 px margin). ``crop`` is (row0, col0, size) of the GG-CNN
    window in the frame; ``crop_depth`` the imaginary-plane depth fed to GG-CNN and ``quality``
    its filtered quality map (both ``size x size``, kept for overlays). ``reason`` says why there is
    no target or no grasp (e.g. ``"no object near a person"``), empty when there is one.
    """

    target: Optional[Target]
    grasp: Optional[Grasp]
    human_mask: np.ndarray
    blocked: Optional[np.ndarray]
    crop: Optional[tuple[int, int, int]]
    crop_depth: Optional[np.ndarray]
    quality: Optional[np.ndarray]
    angle: Optional[np.ndarray]
    reason: str = ""


@dataclass(frozen=True)
class SlotStatus:
    """The state of one worker slot as seen by a snapshot."""

    seq: Optional[int]
    stamp: Optional[float]
    latency: Optional[float]
    compute_s: Optional[float]
    error: Optional[str]
    stale: bool


@dataclass(frozen=True)
class PerceptionSnapshot:
    """One consistent view of perception, copied into the blackboard at the start of a tick.

    All data fields come from the same frame ``seq`` (captured at ``frame_stamp``): the newest
    frame the grasp layer has finished, or, before that, the newest frame whose detection and
    masks are all done. Fields are None when their worker has no result (or failed) for it.

    - ``target``: :class:`Target` (bbox, mask, mean_depth, centroid_base...) or None.
    - ``grasp``: :class:`Grasp` (position_base, approach_base, angle, width, quality, pixel...).
    - ``human_mask``: union of ``body_mask`` and ``hand_mask`` (either method's pixels count).
    - ``candidates``: the detector's raw candidates.
    - ``T_base_camera``, ``K``: the camera pose and intrinsics of that frame; ``frame`` the
      frame itself (its depth serves the tree's distance and human-proximity monitors);
      ``grasp_layer`` the full :class:`GraspResult` (crop, imaginary-plane depth, quality map).
    - ``age``: ``taken - frame_stamp`` (inf with no data); ``stale``: True when there is no data,
      when ``age`` exceeds ``pipeline.max_age_s`` or when any slot's newest result is stale.
    - ``slots``: per worker :class:`SlotStatus` of its newest result (which may be newer than
      ``seq``); ``errors``: worker -> error string of its newest result, only failed ones.
    - ``reason``: why there is no target/grasp, from the grasp layer.
    """

    taken: float
    seq: Optional[int]
    frame_stamp: Optional[float]
    age: float
    stale: bool
    target: Optional[Target]
    grasp: Optional[Grasp]
    human_mask: Optional[np.ndarray]
    body_mask: Optional[np.ndarray]
    hand_mask: Optional[np.ndarray]
    candidates: tuple[Candidate, ...]
    T_base_camera: Optional[np.ndarray]
    K: Optional[np.ndarray]
    frame: Optional[Frame] = None
    grasp_layer: Optional[GraspResult] = None
    slots: Mapping[str, SlotStatus] = field(default_factory=dict)
    errors: Mapping[str, str] = field(default_factory=dict)
    reason: str = ""

    @property
    def has_grasp(self) -> bool:
        return self.grasp is not None and not self.stale
