"""Blackboard keys of the handover trees (one place, so trees, tests and the runner agree).

Written every tick by :class:`~.perception.GatherPerception`:
  ``perception``   :class:`~.view.PerceptionView` -- this tick's consistent perception snapshot
  ``robot_state``  :class:`~h2r_bt.ports.RobotState` -- this tick's robot state
Written by the behaviours:
  ``grasp``        :class:`~.grasp_window.Grasp` -- the selected grasp (the servo target)
  ``grasp_frozen`` bool -- the closed-loop tracker stopped updating ``grasp``
  ``approach``     dict -- the servo's progress: ``distance``, ``angle``, ``T_target``
  ``perception_hold`` bool -- perception's results are too old to move on: the servo holds still
  ``abort``        dict or None -- why the current attempt was aborted (``reason``, ``by``, ``t``)
  ``aborts``       list of dict -- every abort of this session
  ``fault``        dict or None -- the robot fault that started a recovery
  ``recoveries``   int -- recoveries run so far
  ``outcome``      str or None -- success | safety_stop | grasp_fail | detection_fail
  ``reasons``      list of str -- why the outcome is what it is
"""

PERCEPTION = "perception"
ROBOT_STATE = "robot_state"
GRASP = "grasp"
GRASP_FROZEN = "grasp_frozen"
APPROACH = "approach"
PERCEPTION_HOLD = "perception_hold"
ABORT = "abort"
ABORTS = "aborts"
FAULT = "fault"
RECOVERIES = "recoveries"
OUTCOME = "outcome"
REASONS = "reasons"

OUTCOMES = ("success", "safety_stop", "grasp_fail", "detection_fail")
