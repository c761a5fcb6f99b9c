"""The servo rollout (control/reach.py) and the hand orientation it picks: near the workspace's
edge one of a grasp's two hand orientations stalls at a joint limit, the other arrives."""

import numpy as np
import pytest

from control.kinematics import Kinematics
from control.pbvs import ServoParams
from control.reach import ReachParams, rollout
from h2r_bt.behaviours.grasp_window import Grasp
from h2r_bt.behaviours.motion_adapter import ControlMotion
from h2r_bt.config import load_config
from h2r_bt.ports import RobotState

# side-right (custard box, person on the robot's right), seed 0: the grasp SelectGrasp chose,
# the arm at home. The orientation grasp_target picks drives joint 6 into its upper limit 38 mm
# short of the grasp (the servo then pushed there until the time limit).
SIDE_RIGHT_GRASP = Grasp(position=np.array([0.499491, -0.10041, 0.270416]),
                         R=np.array([[-0.521276, -0.741621, 0.42222],
                                     [-0.818095, 0.575084, 0.000096],
                                     [-0.242883, -0.345366, -0.906493]]),
                         width=0.062211)


@pytest.fixture(scope="module")
def cfg():
    return load_config("robot")


def home_state(kin, cfg):
    q = np.array(cfg["named_poses"]["home"], float)
    return RobotState(stamp=0.0, q=q, dq=np.zeros(7), T_base_ee=kin.fk(q), gripper_width=0.07,
                      gripper_force=0.0, error=None)


def test_a_near_pose_is_reached_and_a_far_one_is_not(cfg):
    kin = Kinematics.from_config(cfg)
    servo, p = ServoParams.from_config(cfg), ReachParams.from_config(cfg)
    state = home_state(kin, cfg)
    near = state.T_base_ee.copy()
    near[:3, 3] += [0.05, 0.03, -0.04]
    r = rollout(kin, state, [near], servo, p)
    assert r.reached and r.position_error <= p.tolerance_m
    assert np.allclose(kin.fk(r.q)[:3, 3], near[:3, 3], atol=p.tolerance_m)
    far = state.T_base_ee.copy()
    far[:3, 3] = [1.5, 0.0, 0.3]  # beyond the arm's reach
    r = rollout(kin, state, [far], servo, p)
    assert not r.reached and r.position_error > 0.3
    assert r.steps < p.max_steps  # a stall ends it early


def test_the_twin_is_taken_when_the_picked_orientation_stalls(cfg):
    motion = ControlMotion(cfg, 0.01, 35.0)
    state = home_state(motion.kin, cfg)
    T, _ = motion.grasp_to_tcp(SIDE_RIGHT_GRASP, state)
    unchecked = ControlMotion(load_config("robot", ["grasp.reach_check.enabled=false"]), 0.01, 35.0)
    T0, _ = unchecked.grasp_to_tcp(SIDE_RIGHT_GRASP, state)
    assert np.allclose(T[:3, 3], T0[:3, 3]) and np.allclose(T[:3, 2], T0[:3, 2])
    assert np.allclose(T[:3, 1], -T0[:3, 1])  # the same grasp, the hand turned 180 degrees
    pre = T.copy()
    pre[:3, 3] -= motion.grasp_params.pregrasp_distance * T[:3, 2]
    pre0 = T0.copy()
    pre0[:3, 3] -= motion.grasp_params.pregrasp_distance * T0[:3, 2]
    p = motion.reach_params
    assert rollout(motion.kin, state, [pre, T], motion.servo_params, p).reached
    stalled = rollout(motion.kin, state, [pre0, T0], motion.servo_params, p)
    assert not stalled.reached and stalled.position_error > 0.02
    # The tracker's moved copies of that grasp keep the orientation, however the hand turned.
    moved = Grasp(position=SIDE_RIGHT_GRASP.position + [0.0, 0.01, 0.0], R=SIDE_RIGHT_GRASP.R,
                  width=SIDE_RIGHT_GRASP.width)
    turned = RobotState(stamp=1.0, q=stalled.q, dq=np.zeros(7), T_base_ee=motion.kin.fk(stalled.q),
                        gripper_width=0.07, gripper_force=0.0, error=None)
    T2, _ = motion.grasp_to_tcp(moved, turned)
    assert np.dot(T2[:3, 1], T[:3, 1]) > 0.99


# static-pinch, seed 0: the can in front of the robot, closed across; both orientations reach.
STATIC_PINCH_GRASP = Grasp(position=np.array([0.516752, 0.000409, 0.338637]),
                           R=np.array([[-0.049037, -0.905166, 0.42222],
                                       [-0.998533, 0.05414, 0.000096],
                                       [-0.022946, -0.421596, -0.906493]]),
                           width=0.069834)


def test_a_reachable_grasp_keeps_the_orientation_grasp_target_picks(cfg):
    motion = ControlMotion(cfg, 0.01, 35.0)
    unchecked = ControlMotion(load_config("robot", ["grasp.reach_check.enabled=false"]), 0.01, 35.0)
    state = home_state(motion.kin, cfg)
    T, _ = motion.grasp_to_tcp(STATIC_PINCH_GRASP, state)
    T0, _ = unchecked.grasp_to_tcp(STATIC_PINCH_GRASP, state)
    assert np.allclose(T, T0)
