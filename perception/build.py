"""Wiring: the perception pipeline from ``perception.yaml`` (and the gripper from ``robot.yaml``).

    from perception.build import build_pipeline
    pipe = build_pipeline(clock=sim.clock, mode="lockstep")        # or mode=None: the config's
    snap = pipe.process(frame)                                       # lockstep
    with build_pipeline(clock=WallClock(), mode="concurrent") as pipe:
        pipe.feed_from(camera)                                       # concurrent
        snap = pipe.snapshot()                                       # at the start of each tick
"""

from __future__ import annotations

from typing import Callable, Iterable, Optional

import cv2

from h2r_bt.clock import WallClock
from h2r_bt.config import load_config
from perception.detection import make_detector
from perception.grasp import GraspSelector
from perception.segmentation import make_segmenters
from perception.target import TargetSelector
from perception.workers import PerceptionPipeline


def load_perception_config(overrides: Iterable[str] = ()) -> dict:
    return load_config("perception", overrides)


def load_grasp_net(grasp_cfg: dict):
    """GG-CNN (perception.ggcnn.GraspNet) with the configured weights, backend and threads."""
    from perception.ggcnn import GraspNet

    gg = load_config("ggcnn", [f"inference.threads={int(grasp_cfg['threads'])}"])
    return GraspNet.load(weights=grasp_cfg["weights"], backend=grasp_cfg["backend"], cfg=gg)


def build_modules(cfg: dict, robot_cfg: Optional[dict] = None,
                  predict: Optional[Callable] = None) -> dict:
    """The four worker functions: detection, body, hand (frame -> result), grasp (LayerInput)."""
    robot_cfg = robot_cfg or load_config("robot")
    threads = int(cfg["pipeline"]["opencv_threads"])
    detection = make_detector(cfg["detection"], threads)
    body, hand = make_segmenters(cfg["segmentation"], threads)
    if predict is None:
        predict = load_grasp_net(cfg["grasp"]).predict
    target = TargetSelector(cfg["target"], cfg["detection"], cfg["grasp"]["plane_offset"])
    grasp = GraspSelector(cfg["grasp"], target, predict, float(robot_cfg["gripper"]["max_width"]))
    return {"detection": detection, "body": body, "hand": hand, "grasp": grasp}


def build_pipeline(cfg: Optional[dict] = None, clock=None, mode: Optional[str] = None,
                   overrides: Iterable[str] = (), robot_cfg: Optional[dict] = None,
                   predict: Optional[Callable] = None, modules: Optional[dict] = None
                   ) -> PerceptionPipeline:
    """A ready pipeline; ``modules`` replaces individual worker functions (tests)."""
    cfg = cfg or load_perception_config(overrides)
    p = cfg["pipeline"]
    cv2.setNumThreads(int(p["opencv_threads"]))
    built = build_modules(cfg, robot_cfg, predict) if modules is None or len(modules) < 4 else {}
    built.update(modules or {})
    return PerceptionPipeline(built, clock or WallClock(), max_age_s=float(p["max_age_s"]),
                              history=int(p["history"]), mode=mode or p["mode"],
                              poll_s=float(p["feeder_poll_s"]))
