"""A whole handover over ROS 2 (slow: ~30 s wall): the MuJoCo world behind SimBridge, the open-loop
handover tree on Ros2Robot/Ros2Camera/Ros2Clock with local concurrent perception. The grasp
network is the centre-peaked stand-in of ros2_helpers (this tests the ROS path, not
GG-CNN). Run with ``pytest -m slow tests/ros2``."""

import pytest

from h2r_bt.config import REPO_ROOT
from h2r_bt.ros2.run import RosRun
from perception.build import build_pipeline
from ros2_helpers import centre_predict


@pytest.mark.slow
def test_open_loop_handover_over_ros(cfg, sim_world):
    cfg["clock"]["use_sim_time"] = True
    cfg["sim"]["real_time_factor"] = 1.0
    made = sim_world(duration_s=45.0)
    run = RosRun(REPO_ROOT / "trees" / "handover.yaml", cfg,
                 pipeline_factory=lambda clock, robot_cfg, pcfg: build_pipeline(
                     pcfg, clock=clock, mode="concurrent", robot_cfg=robot_cfg, predict=centre_predict))
    result = run.run(max_time=40.0)
    assert result["outcome"] == "success", result
    assert result["node_errors"] == [] and result["recoveries"] == 0
    world = made["world"]
    assert world.metrics.contact_count == 0
    assert world.metrics.object_state == "in_bin"
    assert made["bridge"].counts["gripper_commands"] >= 2
    assert not made["crashed"]
