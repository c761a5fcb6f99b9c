"""ROS 2 tests run real rclpy in-process. Each test process gets its own DDS domain (from its
pid) and discovery stays on this host, so parallel runs and other people's nodes never cross."""

import os

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import importlib.util

if importlib.util.find_spec("rclpy") is None and os.environ.get("H2R_NO_ROS") == "1":
    # installed without the ROS 2 extra on purpose (H2R_NO_ROS=1 bash scripts/install.sh);
    # anywhere else a missing rclpy fails loudly
    collect_ignore_glob = ["test_*.py"]
else:
    from ros2_fixtures import cfg, nodes, sim_world  # noqa: F401
