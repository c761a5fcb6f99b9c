"""Helpers for the ROS 2 tests (a uniquely named module: ``conftest`` names clash across folders)."""

import time

import numpy as np


def wait_until(predicate, timeout=5.0, poll=0.005, action=None):
    """Poll ``predicate`` (calling ``action`` each round, e.g. a re-publish) until it is true."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if action is not None:
            action()
        value = predicate()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"condition not met within {timeout} s")


def fake_fk(q):
    """A stand-in FK for port tests: translation = first three joints (exact, easy to check)."""
    T = np.eye(4)
    T[:3, 3] = np.asarray(q, float)[:3]
    return T


def centre_predict(depth):
    """Stand-in for the GG-CNN network (tests of the ROS path, not of the network): quality
    peaks at the crop centre, angle 0, 30 px wide."""
    from perception.ggcnn.postprocess import GraspMaps

    r, c = np.mgrid[0:depth.shape[0], 0:depth.shape[1]]
    d2 = (r - depth.shape[0] / 2) ** 2 + (c - depth.shape[1] / 2) ** 2
    q = np.exp(-d2 / (2 * 20.0 ** 2)).astype(np.float32)
    return GraspMaps(quality=q, angle=np.zeros_like(q), width_px=np.full_like(q, 30.0))
