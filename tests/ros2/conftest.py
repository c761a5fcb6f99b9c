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


@pytest.fixture
def sim_world(cfg):
    """Start a MuJoCo HandoverWorld behind a SimBridge in its own thread (its EGL renderer
    belongs to the thread that built it); returns ``start(**world_kwargs) -> dict`` with
    world, bridge, frames (the world's own frames by stamp) and crashed (exceptions)."""
    import threading

    from h2r_bt.ros2.cli import start_pose_override
    from h2r_bt.ros2.sim_bridge import SimBridge
    from sim.world import HandoverWorld

    stop, threads = threading.Event(), []

    def start(scenario="static-pinch", seed=0, resolution="low", duration_s=60.0):
        made = {"frames": {}, "crashed": []}

        def serve():
            try:
                world = HandoverWorld(scenario, seed=seed, resolution=resolution,
                                      sim_overrides=start_pose_override(cfg))
                frames, real_capture = made["frames"], world.camera.capture_if_due

                def capture_and_remember():
                    captured = real_capture()
                    if captured:
                        f = world.camera.latest()
                        frames[round(f.stamp, 6)] = f
                    return captured

                world.camera.capture_if_due = capture_and_remember
                first = world.camera.latest()
                if first is not None:
                    frames[round(first.stamp, 6)] = first
                with world, RosNode(f"sim_{next(_names)}") as node:
                    made["bridge"] = SimBridge(world, node, cfg)
                    made["world"] = world
                    made["bridge"].run(stop=stop, duration_s=duration_s)
            except BaseException as exc:
                made["crashed"].append(exc)
                raise
            finally:
                made.setdefault("world", None)

        thread = threading.Thread(target=serve, daemon=True)
        thread.start()
        threads.append(thread)
        wait_until(lambda: "world" in made, timeout=30.0)
        assert not made["crashed"], made["crashed"]
        return made

    yield start
    stop.set()
    for thread in threads:
        thread.join(5)
