"""Arm motion: joint moves to named poses, visual servoing to the grasp, retreat, stop.

Motion behaviours command joint velocities each tick through the Robot port (the Panda's
velocity interface) and stop the arm whenever they end early (interrupted by a monitor, an
abort or a fault). The planning and control maths live in ``control/`` behind the
:class:`~.context.Motion` adapter.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from h2r_bt.behaviours import keys
from h2r_bt.registry import register_behaviour
from h2r_bt.behaviours.base import H2RBehaviour


class _Commanding(H2RBehaviour):
    """A behaviour that sends joint-velocity commands: stops the arm when it ends."""

    def send(self, dq: np.ndarray) -> None:
        dq = np.asarray(dq, dtype=float)
        if self.timeline.first("motion_started") is None and np.max(np.abs(dq)) > 0.0:
            self.timeline.add(self.now(), "motion_started", by=self.name)
        self.robot.command_joint_velocity(dq)

    def finish(self, new_status: Status) -> None:
        self.robot.stop()


@register_behaviour("MoveToNamedPose")
class MoveToNamedPose(_Commanding):
    """Joint-space move to a named pose from robot.yaml (``home``, ``bin``, ``start``...).

    A smooth time-scaled profile from ``control`` (scaled by ``speed_scale``). Succeeds when
    every joint is within ``tolerance`` rad of the goal -- at once, without moving, when the arm
    is already there. Fails after ``timeout_s``.
    """

    PARAMS = {
        "pose": (str, None, "named pose in robot.yaml (home, bin, start...)"),
        "speed_scale": (float, 1.0, "fraction of the joint-move speed limits"),
        "tolerance": (float, 0.0087, "done when every joint is this close (rad)"),
        "timeout_s": (float, 20.0, "fail if not there after this long (s)"),
    }

    READS = (keys.ROBOT_STATE,)

    def start(self) -> None:
        self.t0 = self.now()
        self.q_goal = np.asarray(self.motion.named_pose(self.params["pose"]), dtype=float)
        self.plan = None

    def update(self) -> Status:
        state = self.state()
        t = self.now()
        error = float(np.max(np.abs(state.q - self.q_goal)))
        if self.plan is None:
            if error <= self.params["tolerance"]:
                self.feedback_message = f"at {self.params['pose']}"
                return Status.SUCCESS
            self.plan = self.motion.plan_joint_move(state, self.q_goal, t,
                                                        self.params["speed_scale"])
        if self.plan.done(t, state) and error <= self.params["tolerance"]:
            self.robot.stop()
            self.feedback_message = f"at {self.params['pose']}"
            return Status.SUCCESS
        if t - self.t0 > self.params["timeout_s"]:
            self.feedback_message = f"move to {self.params['pose']} timed out ({error:.3f} rad off)"
            return Status.FAILURE
        self.send(self.plan.command(t, state))
        return self.say(f"to {self.params['pose']}: {np.degrees(error):.1f} deg to go")


def servo_params(params: dict) -> dict:
    """The servo overrides a tree may set (the rest comes from robot.yaml's servo section)."""
    return {k: params[k] for k in ("slow_zone", "slow_speed") if params.get(k) is not None}


@register_behaviour("ServoToGrasp")
class ServoToGrasp(_Commanding):
    """Position-based visual servoing of the TCP to the grasp target, slowing near the object.

    Reads ``grasp`` every tick (the closed-loop tracker may move it) and converts it to a TCP
    pose with the control package's grasp geometry. Within ``slow_zone`` m of the target the
    speed is capped at ``slow_speed`` m/s so the person can react. Succeeds when the TCP is
    within ``position_tolerance`` m and ``angle_tolerance`` rad; fails after ``timeout_s``.
    Writes its progress to ``approach`` for the monitors.
    """

    PARAMS = {
        "slow_zone": (float, 0.07, "slow down within this distance of the grasp (m)"),
        "slow_speed": (float, 0.05, "speed cap inside the slow zone (m/s)"),
        "position_tolerance": (float, 0.005, "at the grasp within this distance (m)"),
        "angle_tolerance": (float, 0.035, "and within this angle (rad)"),
        "timeout_s": (float, 20.0, "fail if not at the grasp after this long (s)"),
    }

    READS = (keys.ROBOT_STATE, keys.GRASP)
    WRITES = (keys.APPROACH,)

    def start(self) -> None:
        self.t0 = self.now()
        self.motion.reset_servo()

    def update(self) -> Status:
        grasp = self.read(keys.GRASP)
        if grasp is None:
            self.feedback_message = "no grasp on the blackboard"
            return Status.FAILURE
        state = self.state()
        T_target, _width = self.motion.grasp_to_tcp(grasp, state)
        dq, info = self.motion.servo(state, T_target, self.tick_period,
                                         servo_params(self.params))
        distance, angle = float(info["distance"]), float(info["angle"])
        self.write(keys.APPROACH, {"distance": distance, "angle": angle, "T_target": T_target})
        if distance <= self.params["position_tolerance"] and angle <= self.params["angle_tolerance"]:
            self.robot.stop()
            self.timeline.add(self.now(), "grasp_reached", distance=round(distance, 4))
            self.feedback_message = f"at the grasp ({distance * 1000:.1f} mm)"
            return Status.SUCCESS
        if self.now() - self.t0 > self.params["timeout_s"]:
            self.feedback_message = f"servo timed out {distance * 1000:.0f} mm from the grasp"
            return Status.FAILURE
        self.send(dq)
        return self.say(f"{distance * 1000:.0f} mm, {np.degrees(angle):.1f} deg to go")


@register_behaviour("RetreatFromGrasp")
class RetreatFromGrasp(_Commanding):
    """Back the TCP out along its approach axis by ``distance`` m (pulls the object free).

    The cooperative person lets go once the gripper holds the object and pulls. Succeeds
    within ``tolerance`` m of the retreat pose; fails after ``timeout_s``.
    """

    PARAMS = {
        "distance": (float, 0.12, "back out this far along the approach axis (m)"),
        "tolerance": (float, 0.01, "done within this distance of the retreat pose (m)"),
        "timeout_s": (float, 6.0, "fail after this long (s)"),
    }

    READS = (keys.ROBOT_STATE,)

    def start(self) -> None:
        self.t0 = self.now()
        self.motion.reset_servo()
        T = np.array(self.robot.state().T_base_ee, dtype=float)
        T[:3, 3] -= self.params["distance"] * T[:3, 2]  # hand z is the approach axis
        self.T_goal = T

    def update(self) -> Status:
        state = self.state()
        dq, info = self.motion.servo(state, self.T_goal, self.tick_period,
                                         {"slow_zone": 0.0})
        if float(info["distance"]) <= self.params["tolerance"]:
            self.robot.stop()
            return Status.SUCCESS
        if self.now() - self.t0 > self.params["timeout_s"]:
            self.feedback_message = "retreat timed out"
            return Status.FAILURE
        self.send(dq)
        return self.say(f"retreating, {float(info['distance']) * 1000:.0f} mm to go")


@register_behaviour("StopArm")
class StopArm(H2RBehaviour):
    """Command zero joint velocity; succeed once every joint is slower than ``still_speed``.

    Gives up waiting (and succeeds: the command was sent) after ``timeout_s``.
    """

    PARAMS = {
        "still_speed": (float, 0.01, "stopped when every joint is slower than this (rad/s)"),
        "timeout_s": (float, 1.0, "stop waiting after this long (s)"),
    }

    READS = (keys.ROBOT_STATE,)

    def start(self) -> None:
        self.t0 = self.now()
        self.robot.stop()

    def update(self) -> Status:
        self.robot.stop()
        speed = float(np.max(np.abs(self.robot.state().dq)))
        if speed <= self.params["still_speed"] or self.now() - self.t0 >= self.params["timeout_s"]:
            self.feedback_message = f"stopped ({speed:.3f} rad/s)"
            return Status.SUCCESS
        return self.say(f"stopping ({speed:.3f} rad/s)")
