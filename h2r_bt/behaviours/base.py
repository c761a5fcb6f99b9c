"""Common ground for the handover behaviours: the run's services, outcome and abort writers.

Every handover behaviour is a registered :class:`h2r_bt.registry.H2RBehaviour` (parameters in
``self.params``/``self.p``, context in ``self.ctx``, declared blackboard keys through
``self.read``/``self.write``). The context's ``services`` carry what the runner provides (see
:mod:`.context`): the perception source, the motion adapter, the timeline and the tick period.
``start``/``finish`` are the once-per-activation versions of ``initialise``/``terminate``.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional

from py_trees.common import Status

from h2r_bt import registry
from h2r_bt.behaviours import keys
from h2r_bt.behaviours.context import Timeline, services_of


class H2RBehaviour(registry.H2RBehaviour):
    """Base class of the handover leaves.

    Tests may pass parameters as keywords: ``WaitForObject("wait", ctx=ctx, timeout_s=2)``.
    """

    #: name -> (type, default, doc); default None means required. The registry publishes these.
    PARAMS: dict = {}
    READS: tuple = ()
    WRITES: tuple = ()

    def __init__(self, name: str, params: Optional[Mapping[str, Any]] = None,
                 ctx: Optional[registry.Context] = None,
                 keys: Optional[Mapping[str, str]] = None, **kw: Any):
        merged = {**dict(params or {}), **kw}
        unknown = set(merged) - set(self.PARAMS)
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown parameter(s) {sorted(unknown)}")
        super().__init__(name, params=merged, ctx=ctx, keys=keys)
        missing = [k for k in self.PARAMS if k not in self.params]
        if missing:
            raise TypeError(f"{type(self).__name__}: missing parameter(s) {missing}")
        self._active = False

    # -- the run's services --------------------------------------------------------------------
    @property
    def robot(self):
        if self.ctx.robot is None:
            raise RuntimeError(f"{self.name}: this tree runs without a robot")
        return self.ctx.robot

    @property
    def motion(self):
        return services_of(self.ctx, self.name).motion

    @property
    def perception(self):
        return services_of(self.ctx, self.name).perception

    @property
    def timeline(self) -> Timeline:
        return services_of(self.ctx, self.name).timeline

    @property
    def tick_period(self) -> float:
        return services_of(self.ctx, self.name).tick_period

    # -- lifecycle -----------------------------------------------------------------------------
    def initialise(self) -> None:
        self._active = True
        self.start()

    def terminate(self, new_status: Status) -> None:
        # py_trees may call terminate twice (nested parallels): act once per activation.
        if not self._active:
            return
        self._active = False
        self.finish(new_status)

    def start(self) -> None:
        """Called when the behaviour starts running (override)."""

    def finish(self, new_status: Status) -> None:
        """Called once when it stops: success, failure or interruption (override)."""

    # -- helpers -------------------------------------------------------------------------------
    def read(self, declared: str, default: Any = None) -> Any:
        value = super().read(declared, default)
        return default if value is None else value

    def state(self):
        """This tick's robot state (from the gatherer); a fresh one if none was gathered."""
        state = self.read(keys.ROBOT_STATE) if keys.ROBOT_STATE in self._readable else None
        return state if state is not None else self.robot.state()

    def say(self, text: str) -> Status:
        """Set the node's feedback message (tick log, `h2r show`) and return RUNNING."""
        self.feedback_message = text
        return Status.RUNNING


class OutcomeMixin:
    """Writers of the session outcome and of aborts (declare the keys in WRITES)."""

    def set_outcome(self, outcome: str, reason: str) -> None:
        assert outcome in keys.OUTCOMES, outcome
        self.write(keys.OUTCOME, outcome)
        reasons = list(self.read(keys.REASONS, []))
        reasons.append(reason)
        self.write(keys.REASONS, reasons)
        self.timeline.add(self.now(), "outcome", outcome=outcome, reason=reason, by=self.name)
        self.feedback_message = f"{outcome}: {reason}"

    def abort(self, reason: str) -> Status:
        """Stop the arm, record why the current attempt ends, and fail."""
        self.robot.stop()
        self.write(keys.ABORT, {"reason": reason, "by": self.name, "t": self.now()})
        self.timeline.add(self.now(), "abort", reason=reason, by=self.name)
        self.feedback_message = f"abort: {reason}"
        return Status.FAILURE
