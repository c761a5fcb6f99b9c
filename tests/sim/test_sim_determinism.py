"""Same scenario + same seed -> the same run, bit for bit."""

import numpy as np

from sim.demo import ScriptedArm


def _run(make_world, seed):
    w = make_world("moving-slow", seed=seed, render=True, resolution="low")
    arm = ScriptedArm(w)
    w.advance(1.0)
    target = w.object_pose()[:3, 3] - 0.15 * w.robot.state().T_base_ee[:3, 2]
    R = w.data.site_xmat[w.robot._tcp].reshape(3, 3).copy()
    for _ in range(50):
        dq, _ = arm.velocity_toward(target, R)
        w.robot.command_joint_velocity(dq)
        w.advance(0.01)
    f = w.camera.latest()
    return w.data.qpos.copy(), w.data.qvel.copy(), f, w.metrics.summary()


def test_two_runs_with_one_seed_are_identical(make_world):
    q1, v1, f1, m1 = _run(make_world, 7)
    q2, v2, f2, m2 = _run(make_world, 7)
    assert np.array_equal(q1, q2) and np.array_equal(v1, v2)
    assert np.array_equal(f1.rgb, f2.rgb) and np.array_equal(f1.depth, f2.depth)
    assert m1 == m2
    q3, _, _, _ = _run(make_world, 8)  # another seed: another sway phase
    assert not np.array_equal(q1, q3)
