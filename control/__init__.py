"""Robot control: pinocchio kinematics, PBVS, joint moves, gripper."""
