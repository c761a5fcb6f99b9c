"""Robot control: pinocchio kinematics, PBVS, joint moves, gripper (see control/README.md).

- ``control.kinematics.Kinematics.from_config(cfg)``: FK / Jacobians of "ee", "hand", "camera".
- ``control.pbvs.servo_step(kin, state, target, params, dt, prev) -> ServoCommand`` (pure).
- ``control.joint_move.plan_joint_move`` + ``joint_move_step``: moves to ``named_poses``.
- ``control.grasp.grasp_target``: grasp -> TCP grasp / pre-grasp poses and opening width.
- ``control.gripper``: open/close commands and ``grasp_status`` (HOLDING / EMPTY / PENDING).
- ``control.rollout``: ``run_servo`` on any Robot port, ``KinematicRobot`` for tests.
"""
