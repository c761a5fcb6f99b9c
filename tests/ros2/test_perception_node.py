"""The perception pipeline as a ROS node: a frame on the camera topics -> grasp PoseStamped +
JSON results, equal to the same pipeline run in lockstep on that frame."""

import json
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from h2r_bt.clock import ManualClock
from h2r_bt.ros2 import convert
from h2r_bt.ros2.camera import Ros2Camera
from h2r_bt.ros2.clock import Ros2Clock
from h2r_bt.ros2.node import qos
from h2r_bt.ros2.perception_node import PerceptionNode, snapshot_to_json
from perception.build import build_pipeline
from perception.ggcnn.postprocess import GraspMaps

from ros2_helpers import wait_until

H, W = 120, 160


def predict(depth):
    """Stand-in for GG-CNN: quality peaks at the crop centre, angle 0, 30 px wide."""
    r, c = np.mgrid[0:depth.shape[0], 0:depth.shape[1]]
    d2 = (r - depth.shape[0] / 2) ** 2 + (c - depth.shape[1] / 2) ** 2
    q = np.exp(-d2 / (2 * 20.0 ** 2)).astype(np.float32)
    return GraspMaps(quality=q, angle=np.zeros_like(q), width_px=np.full_like(q, 30.0))


def scene(stamp):
    """The perception tests' painted handover frame (person, hand pinching a box), small."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "perception" / "painted.py"
    spec = importlib.util.spec_from_file_location("painted_for_ros2", path)
    painted = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(painted)
    return painted.scene(stamp=stamp, h=H, w=W)


def test_perception_node_publishes_the_pipelines_grasp(cfg, nodes):
    cfg["camera"]["pose"]["source"] = "topic"
    cfg["camera"]["sync"]["tolerance_s"] = 0.005
    stamp = time.time()
    frame = scene(stamp)
    expected = build_pipeline(clock=ManualClock(stamp), mode="lockstep", predict=predict).process(frame)
    assert expected.grasp is not None, expected.reason

    perc, peer = nodes("perc"), nodes("cam")
    camera = Ros2Camera(perc.node, cfg)
    pipe = build_pipeline(clock=Ros2Clock(perc.node), mode="concurrent", predict=predict)
    grasps, results = [], []
    cam, p = cfg["camera"], cfg["perception"]
    peer.node.create_subscription(PoseStamped, p["grasp_topic"], grasps.append, qos(p["qos"]))
    peer.node.create_subscription(String, p["result_topic"], results.append, qos(p["qos"]))
    pubs = [peer.node.create_publisher(Image, cam["topics"]["color"], qos(cam["qos"]["image"])),
            peer.node.create_publisher(Image, cam["topics"]["depth"], qos(cam["qos"]["image"])),
            peer.node.create_publisher(CameraInfo, cam["topics"]["camera_info"],
                                       qos(cam["qos"]["camera_info"])),
            peer.node.create_publisher(PoseStamped, cam["pose"]["topic"], qos(cam["pose"]["qos"]))]

    def send():
        pubs[3].publish(convert.matrix_to_pose(frame.T_base_camera, stamp, "panda_link0"))
        pubs[2].publish(convert.K_to_camera_info(frame.K, W, H, stamp))
        pubs[0].publish(convert.rgb_to_image(frame.rgb, stamp))
        pubs[1].publish(convert.depth_to_image(frame.depth, stamp))

    with pipe:
        pipe.feed_from(camera)
        PerceptionNode(perc, cfg, pipe, "panda_link0")
        wait_until(lambda: grasps and results, timeout=10.0, action=send, poll=0.05)

    g = grasps[-1]
    assert g.header.frame_id == "panda_link0"
    assert convert.from_time(g.header.stamp) == pytest.approx(stamp, abs=1e-6)
    assert np.allclose(convert.pose_to_matrix(g), expected.grasp.T_base_grasp, atol=1e-6)
    data = json.loads(results[-1].data)
    assert data["frame_stamp"] == pytest.approx(stamp, abs=1e-6)
    assert data["grasp"]["width"] == pytest.approx(expected.grasp.width)
    assert data["target"]["bbox"] == list(expected.target.bbox)
    assert set(data["slots"]) == {"detection", "body", "hand", "grasp"}
    assert data == json.loads(json.dumps(snapshot_to_json(expected))) | {
        k: data[k] for k in ("taken", "age", "stale", "slots", "seq")}
