"""Shared problem generators for the control tests (not a test module)."""

import math

import numpy as np

from control.grasp import GraspParams, GraspSpec, grasp_target
from control.joint_move import joint_move_step, plan_joint_move
from control.poses import named_pose

HANDOVER = np.array([0.55, 0.0, 0.30])


def random_problem(kin, cfg, rng):
    """A start near home and a grasp target on an object in the handover area, as the tree
    would make it (approach along the camera ray, random grasp angle)."""
    home = named_pose(cfg, "home")
    lim = kin.limits
    q0 = np.clip(home + rng.uniform(-0.25, 0.25, 7), lim.lower + 0.1, lim.upper - 0.1)
    T_cam = kin.fk(q0, "camera")
    p = HANDOVER + rng.uniform(-0.08, 0.08, 3)
    ray = (p - T_cam[:3, 3]) / np.linalg.norm(p - T_cam[:3, 3])
    spec = GraspSpec(p, ray, rng.uniform(-math.pi, math.pi), 0.05, T_cam[:3, 0])
    tgt = grasp_target(spec, kin.fk(q0), q0, lim, GraspParams.from_config(cfg))
    return q0, tgt.T_grasp


def joint_move(world, kin, q_goal, jp, dt):
    """Drive the sim arm to q_goal with a joint move; return the final joint error (rad)."""
    robot = world.robot
    move = plan_joint_move(robot.state().q, q_goal, kin.limits, jp)
    t, prev = 0.0, None
    while t < move.duration + 5.0:
        st = robot.state()
        assert st.error is None, st.error
        cmd = joint_move_step(move, st, t, kin.limits, jp, dt, prev)
        if cmd.done:
            break
        robot.command_joint_velocity(cmd.dq)
        world.advance(dt)
        t, prev = t + dt, cmd.dq
    robot.stop()
    return float(np.max(np.abs(robot.state().q - q_goal)))
