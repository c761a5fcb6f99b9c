"""ROS 2 tests run real rclpy in-process. Each test process gets its own DDS domain (from its
pid) and discovery stays on this host, so parallel runs and other people's nodes never cross."""

import os

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import itertools
import time

import numpy as np
import pytest

from h2r_bt.ros2.node import RosNode, load_ros2_config

_names = itertools.count()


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


@pytest.fixture
def cfg():
    return load_ros2_config()


@pytest.fixture
def nodes():
    """Make RosNodes with unique names; all closed after the test."""
    made = []

    def make(prefix="t", **kw):
        node = RosNode(f"{prefix}_{next(_names)}", **kw)
        made.append(node)
        return node

    yield make
    for node in reversed(made):
        node.close()
