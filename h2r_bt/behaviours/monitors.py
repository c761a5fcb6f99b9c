"""Monitors that run in parallel with the approach and abort it (the paper's Sec. IV-E).

Each monitor is RUNNING while all is well and FAILS -- stopping the arm and writing ``abort``
-- when it sees a reason to give up the attempt; the tree then returns home and restarts the
handover. :class:`RobotFault` is the condition that starts recovery.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from h2r_bt.behaviours import keys
from h2r_bt.registry import register_behaviour
from h2r_bt.behaviours.base import H2RBehaviour, OutcomeMixin
from h2r_bt.behaviours.geometry import deproject, patch_depth, project, to_camera
from h2r_bt.behaviours.perception import fresh_view


def next_checked_frame(monitor, max_age_s: float):
    """``(view, grasp)`` when a fresh frame arrived since the monitor's last check, else None.

    Monitors judge each camera frame once; ticks between frames (100 Hz vs 30 fps) skip."""
    view = fresh_view(monitor, max_age_s)
    grasp = monitor.read(keys.GRASP)
    if view is None or grasp is None or view.seq == monitor.last_seq:
        return None
    monitor.last_seq = view.seq
    return view, grasp


@register_behaviour("MonitorDeviation")
class MonitorDeviation(H2RBehaviour, OutcomeMixin):
    """Abort when the measured distance to the object departs from the expected one.

    On each new frame the grasp point is projected into the image; the expected distance is its
    depth in the camera frame, the measured one the median depth in a ``patch_px`` patch around
    its pixel. Their difference is compared with its value on the approach's first frame (so a
    grasp point set inside the object does not count); a change beyond ``margin`` m in
    ``consecutive`` frames in a row aborts (the object moved away from the frozen target). Checks
    stop when the expected distance falls below ``min_expected`` m (the camera's blind zone).
    """

    PARAMS = {
        "margin": (float, 0.05, "abort beyond this change of the measured distance (m)"),
        "consecutive": (int, 3, "in this many frames in a row"),
        "min_expected": (float, 0.15, "no checks once the grasp is nearer than this (m)"),
        "patch_px": (int, 4, "half size of the depth patch at the grasp pixel (px)"),
        "max_age_s": (float, 0.2, "frames older than this are not checked (s)"),
    }

    READS = (keys.PERCEPTION, keys.GRASP)
    WRITES = (keys.ABORT,)

    def start(self) -> None:
        self.last_seq = None
        self.baseline = None
        self.bad = 0
        self.worst = 0.0

    def update(self) -> Status:
        p = self.params
        checked = next_checked_frame(self, p["max_age_s"])
        if checked is None:
            return Status.RUNNING
        view, grasp = checked
        frame = view.frame
        p_cam = to_camera(frame.T_base_camera, grasp.position)
        if p_cam[2] < p["min_expected"]:
            return self.say("inside the camera's near range: not checked")
        uv = project(frame.K, p_cam)
        measured = patch_depth(frame.depth, uv, p["patch_px"]) if uv is not None else None
        if measured is None:
            return self.say("no depth at the grasp point")
        offset = measured - p_cam[2]
        if self.baseline is None:
            self.baseline = offset
        deviation = offset - self.baseline
        self.worst = max(self.worst, abs(deviation))
        self.bad = self.bad + 1 if abs(deviation) > p["margin"] else 0
        if self.bad >= p["consecutive"]:
            return self.abort(f"object moved: measured {measured:.3f} m where {p_cam[2]:.3f} m "
                              f"was expected (deviation {deviation:+.3f} m > {p['margin']} m)")
        return self.say(f"deviation {deviation * 1000:+.0f} mm")


def _box_distance(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 3) to the axis-aligned box [lo, hi] (0 inside)."""
    below = np.maximum(lo - points, 0.0)
    above = np.maximum(points - hi, 0.0)
    return np.linalg.norm(np.maximum(below, above), axis=1)


def ungrown_human_mask(view, grown_m: float, depth: float, extra_px: int = 0) -> np.ndarray:
    """The human mask with perception's safety growth taken back (``grown_m`` at ``depth``).

    Perception grows its human masks by a margin in the image (so that grasp candidates keep
    clear of fingers); lifted to 3-D, the grown ring lands on the object's own surface right
    where the fingers go. Eroding by the same radius (a morphological closing of the raw mask:
    it never loses a raw pixel, so no finger disappears) gives back the segmented human; the
    trees then apply their own metric margins in 3-D. The radius is the growth's radius plus
    ``extra_px`` (the segmentation's bleed across object edges); that costs the raw mask at
    most ``extra_px`` at its rim, far less than the trees' metric margins.
    """
    import cv2

    mask = view.human_mask
    if (grown_m <= 0 and extra_px <= 0) or not mask.any():
        return mask
    radius = int(np.ceil(grown_m * float(view.frame.K[0, 0]) / max(depth, 0.05))) + extra_px
    if radius <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.erode(mask.astype(np.uint8), kernel).astype(bool)


def human_clearance(view, T_grasp: np.ndarray, open_width: float, T_base_ee: np.ndarray,
                    volume: dict, stride: int = 2, grown_m: float = 0.0) -> tuple[float, str]:
    """Smallest distance (m) from a human point to the gripper's swept volume, and which part.

    Human pixels (body or hand mask) with depth are lifted to 3-D and expressed in the TCP
    frame at the grasp (y = closing axis, z = approach). The volume: the two fingers with the gap
    between them (``volume``: finger_width, finger_thickness, finger_length) and the hand body
    behind them (hand_width, hand_depth, hand_length), swept back along the approach axis to
    where the TCP is now. Pixels without depth (holes, the blind zone) cannot be placed and are
    skipped. ``grown_m``: perception's mask growth, taken back first (:func:`ungrown_human_mask`).
    inf when no human point is seen.
    """
    frame = view.frame
    grasp_depth = float(to_camera(frame.T_base_camera, T_grasp[:3, 3])[2])
    mask = ungrown_human_mask(view, grown_m, grasp_depth, int(volume.get("ungrow_extra_px", 0)))
    rows, cols = np.nonzero(mask[::stride, ::stride])
    rows, cols = rows * stride, cols * stride
    z = frame.depth[rows, cols].astype(float)
    valid = z > 0
    rows, cols, z = rows[valid], cols[valid], z[valid]
    if rows.size == 0:
        return np.inf, ""
    cam = deproject(frame.K, rows.astype(float), cols.astype(float), z)
    base = cam @ frame.T_base_camera[:3, :3].T + frame.T_base_camera[:3, 3]
    local = (base - T_grasp[:3, 3]) @ T_grasp[:3, :3]  # into the grasp's TCP frame
    travel = float(np.linalg.norm(T_base_ee[:3, 3] - T_grasp[:3, 3]))
    fl, hl = volume["finger_length"], volume["hand_length"]
    fx, fy = volume["finger_width"] / 2, open_width / 2 + volume["finger_thickness"]
    hx, hy = volume["hand_depth"] / 2, volume["hand_width"] / 2
    d_fingers = _box_distance(local, np.array([-fx, -fy, -fl - travel]), np.array([fx, fy, 0.0]))
    d_hand = _box_distance(local, np.array([-hx, -hy, -fl - hl - travel]), np.array([hx, hy, -fl]))
    i, j = int(np.argmin(d_fingers)), int(np.argmin(d_hand))
    if d_fingers[i] <= d_hand[j]:
        return float(d_fingers[i]), "fingers"
    return float(d_hand[j]), "hand"


def gripper_volume(ctx) -> dict:
    """The gripper's size for the clearance checks (robot.yaml ``gripper.geometry``, the one
    place perception's grasp layer reads it from too), executive.yaml ``gripper_volume`` (how
    much of the masks' growth to take back) and ``grown_m``, perception's human-mask growth
    (perception.yaml segmentation margins)."""
    from h2r_bt.config import load_config

    cfg = ctx.config.get("executive") if ctx is not None else None
    pcfg = ctx.config.get("perception") if ctx is not None else None
    rcfg = ctx.config.get("robot") if ctx is not None else None
    volume = dict((rcfg or load_config("robot"))["gripper"]["geometry"])
    volume.update((cfg or load_config("executive"))["gripper_volume"])
    seg = (pcfg or load_config("perception"))["segmentation"]
    volume["grown_m"] = max(float(seg["hand"].get("margin_m", 0.0)),
                            float(seg["body"].get("margin_m", 0.0)))
    return volume


@register_behaviour("MonitorHumanProximity")
class MonitorHumanProximity(H2RBehaviour, OutcomeMixin):
    """Abort when a human point (body *or* hand segmentation) gets near the gripper's volume.

    The volume that must stay free of people (:func:`human_clearance`): the two fingers with
    the gap between them (where a finger would be pinched) and the hand body behind them, at the
    grasp and swept back along the approach axis to where the TCP is now (sizes in
    robot.yaml ``gripper.geometry``). The attempt aborts when a human point is within
    ``margin`` m of it, or when the closest one came ``approach_margin`` m nearer than on the
    approach's first frame (a hand moving in). Pixels without depth (the blind zone in the last
    centimetres) are not placed; the slow zone is there so the person can react.
    """

    PARAMS = {
        "margin": (float, 0.005, "abort when a human point is this close to the gripper (m)"),
        "approach_margin": (float, 0.03, "abort when the closest human point came this much "
                                         "closer during the approach (m)"),
        "stride": (int, 2, "check every n-th mask pixel in each direction"),
        "max_age_s": (float, 0.2, "frames older than this are not checked (s)"),
    }

    READS = (keys.PERCEPTION, keys.GRASP, keys.ROBOT_STATE)
    WRITES = (keys.ABORT,)

    def start(self) -> None:
        self.last_seq = None
        self.baseline = None
        self.closest = np.inf
        self.volume = gripper_volume(self.ctx)

    def clearance(self, view, grasp, state) -> tuple[float, str]:
        T_grasp, open_width = self.motion.grasp_to_tcp(grasp, state)
        return human_clearance(view, T_grasp, open_width, state.T_base_ee, self.volume,
                               self.params["stride"], self.volume["grown_m"])

    def update(self) -> Status:
        p = self.params
        checked = next_checked_frame(self, p["max_age_s"])
        if checked is None:
            return Status.RUNNING
        view, grasp = checked
        if view.human_mask is None:
            return self.abort("no human segmentation in this frame")
        nearest, part = self.clearance(view, grasp, self.state())
        self.closest = min(self.closest, nearest)
        if self.baseline is None:
            self.baseline = nearest
        if nearest < p["margin"]:
            return self.abort(f"human {nearest * 1000:.0f} mm from the gripper's {part} "
                              f"(margin {p['margin'] * 1000:.0f} mm)")
        if np.isfinite(self.baseline) and self.baseline - nearest > p["approach_margin"]:
            return self.abort(f"human moved {(self.baseline - nearest) * 1000:.0f} mm toward "
                              f"the gripper's {part} (now {nearest * 1000:.0f} mm)")
        return self.say("no human pixels" if not np.isfinite(nearest)
                        else f"nearest human {nearest * 1000:.0f} mm from the {part}")


@register_behaviour("RobotFault")
class RobotFault(H2RBehaviour):
    """Succeed (start recovery) when the robot reports an error or senses a contact.

    A contact is an external force above ``max_force`` N at the end effector (0 disables it;
    the robot's own reflex error still counts). Writes ``fault``; fails while all is well.
    """

    PARAMS = {
        "max_force": (float, 0.0, "sensed contact above this external force (N); 0 = off"),
    }

    READS = (keys.ROBOT_STATE,)
    WRITES = (keys.FAULT,)

    def update(self) -> Status:
        state = self.state()
        fault = None
        if state.error is not None:
            fault = {"kind": state.error.kind, "message": state.error.message}
        elif self.params["max_force"] > 0:
            force = float(np.linalg.norm(np.asarray(state.external_wrench)[:3]))
            if force > self.params["max_force"]:
                fault = {"kind": "sensed_contact",
                         "message": f"external force {force:.1f} N > {self.params['max_force']} N"}
        if fault is None:
            self.feedback_message = "ok"
            return Status.FAILURE
        fault["t"] = self.now()
        self.write(keys.FAULT, fault)
        self.timeline.add(self.now(), "fault", fault=fault["kind"], message=fault["message"])
        self.robot.stop()
        self.feedback_message = f"{fault['kind']}: {fault['message']}"
        return Status.SUCCESS
