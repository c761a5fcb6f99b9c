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
from h2r_bt.behaviours.geometry import (deproject, distance_to_segment, patch_depth, project,
                                        to_camera)
from h2r_bt.behaviours.perception import fresh_view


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
        view = fresh_view(self, p["max_age_s"])
        grasp = self.read(keys.GRASP)
        if view is None or grasp is None or view.seq == self.last_seq:
            return Status.RUNNING
        self.last_seq = view.seq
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


@register_behaviour("MonitorHumanProximity")
class MonitorHumanProximity(H2RBehaviour, OutcomeMixin):
    """Abort when a human pixel (body *or* hand segmentation) comes too close to the grasp.

    Human pixels are lifted to 3-D with their depth (pixels without depth are put at the grasp
    point's depth, so the check works in the blind zone too). The attempt aborts when any human
    point is

    - within ``margin`` m of the grasp point, or
    - ``approach_margin`` m nearer to it than on the approach's first frame (a hand moving in), or
    - within ``corridor_radius`` m of the gripper's path: the segment from the TCP to
      ``end_clearance`` m short of the grasp point (something human in the way).
    """

    PARAMS = {
        "margin": (float, 0.015, "abort when a human point is this close to the grasp (m)"),
        "approach_margin": (float, 0.03, "abort when a human point came this much closer (m)"),
        "corridor_radius": (float, 0.04, "abort when a human point is this near the path (m)"),
        "end_clearance": (float, 0.05, "the path ends this far short of the grasp (m)"),
        "stride": (int, 2, "check every n-th mask pixel in each direction"),
        "max_age_s": (float, 0.2, "frames older than this are not checked (s)"),
    }

    READS = (keys.PERCEPTION, keys.GRASP, keys.ROBOT_STATE)
    WRITES = (keys.ABORT,)

    def start(self) -> None:
        self.last_seq = None
        self.baseline = None
        self.closest = np.inf

    def update(self) -> Status:
        p = self.params
        view = fresh_view(self, p["max_age_s"])
        grasp = self.read(keys.GRASP)
        if view is None or grasp is None or view.seq == self.last_seq:
            return Status.RUNNING
        self.last_seq = view.seq
        mask = view.human_mask
        if mask is None:
            return self.abort("no human segmentation in this frame")
        frame = view.frame
        rows, cols = np.nonzero(mask[::p["stride"], ::p["stride"]])
        if rows.size == 0:
            self.baseline = np.inf if self.baseline is None else self.baseline
            return self.say("no human pixels")
        rows, cols = rows * p["stride"], cols * p["stride"]
        target = to_camera(frame.T_base_camera, grasp.position)
        z = frame.depth[rows, cols].astype(float)
        z[z <= 0] = target[2]
        points = deproject(frame.K, rows.astype(float), cols.astype(float), z)
        nearest = float(np.min(np.linalg.norm(points - target, axis=1)))
        self.closest = min(self.closest, nearest)
        if self.baseline is None:
            self.baseline = nearest
        if nearest < p["margin"]:
            return self.abort(f"human {nearest * 1000:.0f} mm from the grasp point "
                              f"(margin {p['margin'] * 1000:.0f} mm)")
        if np.isfinite(self.baseline) and self.baseline - nearest > p["approach_margin"]:
            return self.abort(f"human moved {(self.baseline - nearest) * 1000:.0f} mm toward "
                              f"the grasp point (now {nearest * 1000:.0f} mm)")
        tcp = to_camera(frame.T_base_camera, self.state().T_base_ee[:3, 3])
        direction = target - tcp
        length = float(np.linalg.norm(direction))
        if length > p["end_clearance"]:
            end = target - direction / length * p["end_clearance"]
            in_path = float(np.min(distance_to_segment(points, tcp, end)))
            if in_path < p["corridor_radius"]:
                return self.abort(f"human in the gripper's path ({in_path * 1000:.0f} mm "
                                  f"from it)")
        return self.say(f"nearest human {nearest * 1000:.0f} mm")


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
