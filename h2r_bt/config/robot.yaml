# The robot: one source of truth for sim/ (MuJoCo) and control/ (pinocchio).
# Sections below are owned by the part that reads them; keep every tunable here.

model:
  # Resolved inside example-robot-data's share folder (site-packages/cmeel.prefix/share/
  # example-robot-data/robots/). The same file feeds pinocchio and MuJoCo.
  urdf: panda_description/urdf/panda.urdf
  arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4,
               panda_joint5, panda_joint6, panda_joint7]
  finger_joints: [panda_finger_joint1, panda_finger_joint2]
  hand_frame: panda_hand
  ee_frame: panda_hand_tcp        # TCP: between the fingertips, 0.1034 m along the hand's z
  # Desk mount: robot base in the world frame (x forward toward the person, z up).
  base_in_world:
    xyz: [0.0, 0.0, 0.0]
    rpy: [0.0, 0.0, 0.0]

camera_mount:
  # Eye-in-hand RealSense D435: the optical frame (x right, y down, z forward) in the hand frame.
  # Looks along the approach axis (hand z), offset so the fingers stay mostly out of view.
  T_hand_camera:
    xyz: [0.065, 0.0, 0.045]
    rpy: [0.0, 0.0, 0.0]

gripper:
  stock_max_width: 0.08           # m, Franka hand
  max_width: 0.07                 # m, the paper's custom silicone jaws
