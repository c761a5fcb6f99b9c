"""PBVS and joint moves on the simulated Panda (sim.world's SimRobot, MuJoCo physics with the
Panda's velocity servos): 30 random starts converge to 5 mm / 2 deg, slow in the last 7 cm,
no limit violations (the SimRobot's own reflexes would raise an error), joint moves end within
0.5 deg. One world; the arm is driven from start to start by joint moves."""

import math

import numpy as np
import pytest

from control.joint_move import JointMoveParams, joint_move_step, plan_joint_move
from control.pbvs import ServoParams
from control.poses import named_pose
from control.rollout import run_servo
from sim.world import HandoverWorld

from test_pbvs import random_problem

EMPTY_WORLD = ["human.present=false", "object=none", "camera.noise=false"]


@pytest.fixture(scope="module")
def world():
    w = HandoverWorld("static-pinch", seed=0, render=False, overrides=EMPTY_WORLD)
    yield w
    w.close()


def joint_move(world, kin, q_goal, jp, dt):
    """Drive the sim arm to q_goal; return the final joint error (rad) and whether it errored."""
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


def test_pbvs_converges_in_sim_from_30_random_starts(world, kin, cfg):
    sp = ServoParams.from_config(cfg)
    jp = JointMoveParams.from_config(cfg)
    rng = np.random.default_rng(0)
    assert joint_move(world, kin, named_pose(cfg, "home"), jp, sp.dt) < math.radians(0.5)
    for i in range(30):
        q0, T = random_problem(kin, cfg, rng)
        err = joint_move(world, kin, q0, jp, sp.dt)
        assert err < math.radians(0.5), f"joint move to start {i}: {math.degrees(err):.2f} deg"
        r = run_servo(kin, world.robot, world.advance, T, sp, t_max=15.0)
        assert r.error is None, f"start {i}: robot error {r.error}"
        assert r.converged, f"start {i}: {r.position_error:.4f} m, {math.degrees(r.angle_error):.2f} deg"
        assert r.position_error <= 0.005 and math.degrees(r.angle_error) <= 2.0
        assert r.max_speed_in(sp.slow_radius) <= sp.slow_linear_speed, f"start {i}"
        assert r.max_velocity_ratio <= 1.0
        assert r.max_accel_ratio <= 1.0 + 1e-9  # commands change within the joint accel limits
        assert r.min_limit_room > 0.0
    assert world.robot.state().error is None
