"""Named poses: inside the limits, and they look / reach where the docs say."""

import numpy as np
import pytest

from control.poses import check_named_poses, named_pose, solve_ik
from h2r_bt import yamlpos
from h2r_bt.errors import LocatedError

HANDOVER = np.array([0.55, 0.0, 0.30])


def test_all_named_poses_inside_limits(cfg, kin):
    poses = check_named_poses(cfg, kin)
    assert {"home", "bin", "start"} <= set(poses)


def test_home_camera_looks_at_handover_area(cfg, kin):
    T = kin.fk(named_pose(cfg, "home"), "camera")
    ray = HANDOVER - T[:3, 3]
    dist = np.linalg.norm(ray)
    off_axis = np.degrees(np.arccos(T[:3, 2] @ ray / dist))
    assert 0.40 <= dist <= 0.50
    assert off_axis < 2.0
    tilt = np.degrees(np.arcsin(-T[2, 2]))
    assert T[0, 2] > 0.3 and abs(T[1, 2]) < 0.02 and 30.0 <= tilt <= 70.0  # forward and down
    assert T[1, 0] < -0.99  # upright image: camera x points to the robot's right (-y)


def test_bin_pose_over_the_bin(cfg, kin):
    T = kin.fk(named_pose(cfg, "bin"))
    assert np.linalg.norm(T[:2, 3] - [0.0, -0.45]) < 0.02
    assert T[2, 3] >= 0.30  # well above the bin's 0.15 m top
    assert T[2, 2] < -0.99  # hand points down


def test_missing_and_malformed_pose_are_located_errors(cfg):
    bad = yamlpos.loads("named_poses:\n  home: [1, 2]\n", "robot.yaml")
    with pytest.raises(LocatedError, match=r"robot.yaml:2:9: named_poses.home: expected 7"):
        named_pose(bad, "home")
    with pytest.raises(LocatedError, match="no pose 'nowhere'"):
        named_pose(cfg, "nowhere")


def test_ik_recovers_fk(kin):
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = kin.random_q(rng, inset=0.3)
        seed = q + rng.normal(0.0, 0.2, 7)
        q_ik = solve_ik(kin, kin.fk(q), seed, posture_gain=0.0)
        T_err = np.linalg.inv(kin.fk(q)) @ kin.fk(q_ik)
        assert np.linalg.norm(T_err[:3, 3]) < 1e-5
