"""``h2r ros run``: a tree against the ROS 2 ports (the real robot, or ``h2r ros sim``).

The same pieces as the simulated session (:mod:`h2r_bt.runner`), with the world replaced by the
ROS 2 ports: the tree file and ``--set`` overrides (``tree.``, ``perception.``, ``robot.``,
``executive.`` prefixes, :func:`h2r_bt.runner.split_overrides`), the perception pipeline in
concurrent mode fed by :class:`~h2r_bt.ros2.camera.Ros2Camera` (or, with ``run.perception:
remote``, the results of ``h2r ros perceive`` on another machine), the control adapter
(:class:`h2r_bt.behaviours.motion_adapter.ControlMotion`) and the executive. The loop ticks at
``executive.yaml tick_hz`` on the ROS clock (sim time with ``--sim-time``), never faster; a tick
that overruns is not caught up (the next one starts a period after it ends). On exit, for any
reason, the tree is shut down and the arm is stopped.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import IO, Any, Callable, Iterable, Optional, Union

import py_trees
from py_trees.common import Status

from h2r_bt.config import get, load_config
from h2r_bt.errors import H2RError
from h2r_bt.ros2.ports import Ros2Ports
from h2r_bt.ros2.robot import default_kinematics


class RosRun:
    """One tree, run on :class:`Ros2Ports` until it finishes or ``max_time`` (ROS clock) passes.

    ``pipeline_factory(clock, robot_cfg, perception_cfg)`` builds the perception pipeline
    (default: :func:`perception.build.build_pipeline` in concurrent mode); it must not be started.
    """

    def __init__(self, tree: Union[str, Path], ros_cfg: dict, sets: Iterable[str] = (),
                 log: Optional[Union[str, Path, IO[str]]] = None,
                 pipeline_factory: Optional[Callable[..., Any]] = None):
        from h2r_bt import loader
        from h2r_bt.runner import split_overrides

        ov = split_overrides(sets)
        if ov.scenario:
            raise H2RError(f"--set {ov.scenario[0]}: on ROS there is no scenario; use the "
                           "tree., perception., robot. or executive. prefix")
        self.tree_path = str(tree)
        self.ros_cfg = ros_cfg
        self.exe_cfg = load_config("executive", ov.executive)
        self.desc = loader.load(tree, ov.tree)            # tree errors before any ROS traffic
        self.robot_cfg = load_config("robot", ov.robot)
        self.perception_cfg = load_config("perception", ov.perception)
        self.tick_period = 1.0 / float(self.exe_cfg["tick_hz"])
        self._log = log
        self._pipeline_factory = pipeline_factory or _default_pipeline
        self.ports: Optional[Ros2Ports] = None
        self.exe = None
        self.status = Status.INVALID
        self.timed_out = False

    def run(self, max_time: Optional[float] = None) -> dict:
        """Open the ports, wait for data, tick until done; return the result summary."""
        from h2r_bt.ros2.node import gil_switch_interval

        with gil_switch_interval(self.ros_cfg):
            return self._run(max_time)

    def _run(self, max_time: Optional[float]) -> dict:
        from h2r_bt import loader
        from h2r_bt.behaviours.context import make_context
        from h2r_bt.behaviours.motion_adapter import ControlMotion
        from h2r_bt.executive import Executive
        from h2r_bt.ticklog import TickLog

        kin = default_kinematics(self.robot_cfg)
        self.ports = ports = Ros2Ports.open(self.ros_cfg, fk=lambda q: kin.fk(q, "ee"),
                                            camera_fk=lambda q: kin.fk(q, "camera"))
        pipe = None
        try:
            ports.wait_for_data(float(get(self.ros_cfg, "run.wait_for_data_s")))
            pipe = self._perception(ports)
            motion = ControlMotion(self.robot_cfg, self.tick_period)
            py_trees.blackboard.Blackboard.clear()
            ctx = make_context(ports.clock, ports.robot, pipe, motion, self.tick_period,
                               config={"robot": self.robot_cfg, "perception": self.perception_cfg,
                                       "executive": self.exe_cfg, "ros2": self.ros_cfg},
                               camera=ports.camera)
            observers = [TickLog(self._log)] if self._log is not None else []
            self.exe = Executive(loader.build(self.desc, ctx), ctx, self.desc, observers)
            pipe.start()
            pipe.feed_from(ports.camera)
            self._loop(max_time)
        finally:
            if self.exe is not None:
                self.exe.shutdown()
            ports.robot.stop()
            if pipe is not None:
                pipe.stop()
            time.sleep(0.05)  # let the stop command leave before the node goes
            ports.close()
        return self.result()

    def _perception(self, ports: Ros2Ports) -> Any:
        """The local pipeline, or the remote node's results (``ros2.yaml run.perception``)."""
        where = str(get(self.ros_cfg, "run.perception"))
        if where == "local":
            return self._pipeline_factory(ports.clock, self.robot_cfg, self.perception_cfg)
        if where == "remote":
            from h2r_bt.ros2.perception_remote import Ros2Perception

            return Ros2Perception(ports.ros.node, self.ros_cfg, ports.camera, ports.clock,
                                  float(self.perception_cfg["pipeline"]["max_age_s"]))
        raise H2RError(f"ros2.yaml run.perception: '{where}', expected local or remote")

    def _loop(self, max_time: Optional[float]) -> None:
        clock = self.ports.clock
        self.exe.setup()
        t0 = clock.now()
        next_tick = t0
        while True:
            self.status = self.exe.tick()
            if self.status != Status.RUNNING:
                return
            if not self.ports.ros.ok:
                raise H2RError("ROS 2 shut down while the tree was running")
            now = clock.now()
            if max_time is not None and now - t0 >= max_time:
                self.timed_out = True
                return
            next_tick = max(next_tick + self.tick_period, now)
            # sleep toward the next tick in short steps: with sim time the clock moves only as
            # /clock arrives, so it is re-read rather than trusted to run at wall speed
            while (remaining := next_tick - clock.now()) > 0:
                time.sleep(min(remaining, 0.005))

    def result(self) -> dict:
        """Outcome and bookkeeping from the blackboard, like ``h2r run`` (no sim truth here)."""
        from h2r_bt.behaviours import keys

        storage = py_trees.blackboard.Blackboard.storage
        value = lambda k, d=None: storage.get("/" + k, d)  # noqa: E731
        errors = self.exe.errors if self.exe is not None else []
        outcome = value(keys.OUTCOME)
        reasons = list(value(keys.REASONS) or [])
        if errors:
            outcome = "error"
            reasons = [f"{e.path} raised in {e.phase}: {e.error}" for e in errors[:5]] + reasons
        elif self.timed_out and outcome is None:
            outcome = "timeout"
            reasons.append("--max-time reached")
        elif outcome is None:
            outcome = "error"
            reasons.append(f"the tree finished ({self.status.name}) without writing an outcome")
        return {
            "outcome": outcome,
            "reasons": reasons,
            "aborts": len(value(keys.ABORTS) or []),
            "recoveries": int(value(keys.RECOVERIES) or 0),
            "tree": self.tree_path,
            "ticks": self.exe.count if self.exe is not None else 0,
            "timed_out": self.timed_out,
            "camera_dropped": dict(self.ports.camera.dropped) if self.ports else {},
            "node_errors": [e.to_json() for e in errors],
        }


def _default_pipeline(clock, robot_cfg: dict, perception_cfg: dict):
    from perception.build import build_pipeline

    return build_pipeline(perception_cfg, clock=clock, mode="concurrent", robot_cfg=robot_cfg)


def run_tree(tree: str, ros_cfg: dict, overrides: Iterable[str] = (),
             max_time: Optional[float] = None, log: Optional[str] = None) -> int:
    """The CLI's entry: run, print the result as JSON; exit 0 when the tree wrote an outcome."""
    result = RosRun(tree, ros_cfg, overrides, log).run(max_time)
    print(json.dumps(result, indent=2))
    return 1 if result["outcome"] in ("error",) else 0
