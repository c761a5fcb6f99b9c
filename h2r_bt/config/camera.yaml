# Eye-in-hand RGB-D camera: Intel RealSense D435 as in the paper.
width: 640
height: 480
fps: 30
# D435 colour intrinsics at 640x480 (VFOV about 42.6 deg, square pixels).
intrinsics:
  fx: 615.0
  fy: 615.0
  cx: 320.0
  cy: 240.0
min_depth: 0.105                  # m, blind zone: no depth below this
max_depth: 10.0                   # m
