# The paper's 13 YCB food items (RA-L 2021, Fig. 5) as primitives with real sizes and masses.
# size: full extents in metres, in the object's frame as it is presented: x along the robot's
# line of sight, y across it, z up; the thinnest side across (y), so a 7 cm gripper closing
# across the camera's view fits. rpy (optional) turns the shape within that frame.
#   box [x, y, z]; cylinder [diameter, diameter, height]; sphere [d, d, d];
#   ellipsoid [dx, dy, dz]; capsule [diameter, diameter, total length] (axis along z).
# Fruits are the plastic YCB replicas. Colours: sRGB 0-1. Masses from the YCB object list.
objects:
  spam:       {ycb: "010_potted_meat_can", shape: box,       size: [0.097, 0.050, 0.082], mass: 0.370, rgba: [0.15, 0.30, 0.70, 1]}
  banana:     {ycb: "011_banana",          shape: capsule,   size: [0.036, 0.036, 0.190], mass: 0.066, rgba: [0.95, 0.85, 0.20, 1]}
  lemon:      {ycb: "014_lemon",           shape: ellipsoid, size: [0.054, 0.054, 0.068], mass: 0.029, rgba: [0.98, 0.92, 0.25, 1]}
  strawberry: {ycb: "012_strawberry",      shape: ellipsoid, size: [0.044, 0.044, 0.050], mass: 0.018, rgba: [0.85, 0.10, 0.12, 1]}
  peach:      {ycb: "015_peach",           shape: sphere,    size: [0.059, 0.059, 0.059], mass: 0.033, rgba: [0.98, 0.60, 0.35, 1]}
  pear:       {ycb: "016_pear",            shape: ellipsoid, size: [0.066, 0.066, 0.100], mass: 0.049, rgba: [0.65, 0.80, 0.25, 1]}
  plum:       {ycb: "018_plum",            shape: sphere,    size: [0.052, 0.052, 0.052], mass: 0.025, rgba: [0.45, 0.10, 0.35, 1]}
  mustard:    {ycb: "006_mustard_bottle",  shape: box,       size: [0.095, 0.058, 0.190], mass: 0.603, rgba: [0.98, 0.82, 0.05, 1]}
  tuna:       {ycb: "007_tuna_fish_can",   shape: cylinder,  size: [0.085, 0.085, 0.034], mass: 0.171, rgba: [0.75, 0.78, 0.80, 1], rpy: [1.5708, 0, 0]}
  sugar:      {ycb: "004_sugar_box",       shape: box,       size: [0.089, 0.038, 0.175], mass: 0.514, rgba: [0.92, 0.90, 0.85, 1]}
  biscuits:   {ycb: "003_cracker_box",     shape: box,       size: [0.158, 0.060, 0.210], mass: 0.411, rgba: [0.80, 0.15, 0.12, 1]}
  custard:    {ycb: "008_pudding_box",     shape: box,       size: [0.110, 0.035, 0.089], mass: 0.187, rgba: [0.55, 0.35, 0.20, 1]}
  jelly:      {ycb: "009_gelatin_box",     shape: box,       size: [0.085, 0.028, 0.073], mass: 0.097, rgba: [0.85, 0.20, 0.35, 1]}
# Contact parameters of every object (cardboard / plastic on rubber finger pads).
contact:
  friction: [1.0, 0.01, 0.001]
  condim: 4
