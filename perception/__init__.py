"""Perception: concurrent workers for detection, body/hand segmentation and GG-CNN grasps."""
