# Simulation (sim/): physics, the simulated Panda's drives and reflexes, camera effects, the
# human model and the scene. Scenario files (sim/scenarios/*.yaml) choose what happens; this file
# says how the world is built. Robot kinematics/camera mount/gripper opening: robot.yaml.
# Camera resolution/intrinsics/fps/blind zone: camera.yaml.

physics:
  timestep: 0.002                 # s (500 Hz)
  integrator: implicitfast        # handles the stiff velocity servos implicitly
  solver_iterations: 50
  gravity: [0.0, 0.0, -9.81]
  # Frictional / normal constraint impedance (elliptic cones; MuJoCo's advice for grasping: ~10).
  # At 1 a round fruit squeezed between the finger pads crept out of them under the small push
  # of the fingers' second contact (plum: 11 mm in 0.5 s, "closed on nothing").
  impratio: 10.0

robot:
  # Start configuration: initial_q (7 joint angles, rad) or, when null, robot.yaml
  # named_poses[initial_pose] (control/ owns the named poses; home looks at the handover area).
  initial_q: null
  initial_pose: home
  initial_gripper_width: 0.07     # m
  # Joint-velocity interface (torque limited by the URDF's effort, gravity compensated like
  # the Panda's own controller). drive: intvelocity = the velocity command is integrated into
  # a setpoint held by a stiff servo (holds position against a push, like the Panda);
  # velocity = a pure velocity servo of gain velocity_gain (yields to a push).
  drive: intvelocity
  position_gain: 40000.0          # N m/rad, setpoint stiffness (intvelocity)
  velocity_gain: 400.0            # N m s/rad, damping (intvelocity) or gain (velocity)
  joint_armature: 0.1             # kg m^2, reflected rotor inertia (does not change kinematics)
  joint_damping: 0.0
  # Reflexes (franka: joint limits, velocity limits, collision thresholds).
  velocity_limit_margin: 0.0      # rad/s accepted above the URDF velocity limit before the error
  position_limit_margin: 0.005    # rad from a URDF limit at which a motion toward it errors
  contact_force_threshold: 25.0   # N, net external contact force on one link (hand+fingers = 1)
  collide_with_desk: true
  # Gripper: each finger a position servo whose force is limited to the commanded grasp force.
  gripper_kp: 3000.0              # N/m per finger (stiff: the force limit, not the gain, sets the grip)
  finger_armature: 0.1            # kg, numerical stability of the stiff finger servo
  gripper_max_force: 70.0         # N, Franka hand continuous force
  gripper_move_force: 20.0        # N, force used for moves commanded with force = 0
  gripper_max_speed: 0.1          # m/s, opening speed limit (both fingers together)
  finger_friction: [1.2, 0.02, 0.001]
  color: [0.92, 0.92, 0.95, 1.0]
  hand_color: [0.25, 0.25, 0.28, 1.0]

camera:
  # Depth effects (switch off for exact geometry tests: scenario noise.depth: false).
  depth_noise_std_at_1m: 0.002    # m, grows with depth squared (D435 RMS ~0.2 % at 1 m)
  edge_dropout_gradient: 0.03     # m/pixel depth jump treated as an edge
  edge_dropout_prob: 0.5          # chance an edge pixel has no depth
  rgb_noise_std: 2.0              # intensity units (0-255)
  znear: 0.01                     # m, OpenGL near plane (below the 0.105 m blind zone)
  zfar: 6.0                       # m
  truth: true                     # render the TruthLabel image into Frame.truth
  msaa_samples: 0                 # offscreen multisampling (costly on a CPU renderer)
  geom_slices: 16                 # tessellation of rendered spheres/capsules/cylinders (the
  geom_stacks: 8                  #   render cost on a CPU; chord error ~2 % of the radius)
  low_resolution: [160, 120]      # for sweeps: camera.resolution=low in a scenario

scene:
  desk_color: [0.55, 0.42, 0.30, 1.0]   # geometry: robot.yaml workspace.desk
  floor_color: [0.35, 0.36, 0.38, 1.0]
  wall_x: 2.6                     # m, back wall behind the person (textured background)
  wall_color: [0.78, 0.80, 0.82, 1.0]
  bin:
    center: [0.0, -0.45]          # m, on the desk, to the robot's right
    inner_size: [0.24, 0.30, 0.15]  # m, inside length/width/height
    wall: 0.01
    color: [0.15, 0.35, 0.65, 1.0]
  clutter_area: [[0.40, 0.75], [0.14, 0.40]]   # x range, y range on the desk (robot's left, in view)
  clutter_objects: [tuna, lemon, jelly, plum, custard]
  light_pos: [0.6, 0.0, 2.0]

human:
  # Anthropometry (adult, ~50th percentile): lengths in m.
  height: 1.75
  shoulder_height: 1.44           # above the floor
  shoulder_breadth: 0.40
  torso_depth: 0.22
  hip_height: 0.95
  head_radius: 0.095
  neck_length: 0.08
  upper_arm_length: 0.30
  upper_arm_radius: 0.045
  forearm_length: 0.285
  forearm_radius: 0.035
  # hand length (anthropometry ~0.189 m) = palm_length + the middle finger (0.105 + 0.082)
  hand_breadth: 0.085
  palm_length: 0.105
  palm_thickness: 0.028
  # Fingers: [length, radius, base offset across the palm (fraction of breadth/2)].
  fingers:
    thumb: [0.065, 0.011, 1.0]
    index: [0.075, 0.0095, 0.72]
    middle: [0.082, 0.0095, 0.24]
    ring: [0.077, 0.009, -0.24]
    little: [0.062, 0.008, -0.72]
  finger_kp: 2.0                  # N m/rad, finger posture servos
  skin_color: [0.87, 0.67, 0.54, 1.0]
  shirt_color: [0.20, 0.45, 0.30, 1.0]
  trousers_color: [0.18, 0.20, 0.30, 1.0]
  hair_color: [0.20, 0.14, 0.10, 1.0]
  # Where the person stands (torso centre on the floor plane) and presents, per side.
  # front: facing -x; left/right: beside the desk, facing the robot's workspace.
  stand:
    front: {xy: [0.98, 0.0], yaw_deg: 180.0}
    left: {xy: [0.50, 0.72], yaw_deg: -90.0}
    right: {xy: [0.50, -0.72], yaw_deg: 90.0}
  present:
    front: [0.55, 0.0, 0.30]
    left: [0.55, 0.11, 0.30]
    right: [0.55, -0.11, 0.30]
  rest_offset: [0.05, 0.0, -0.60]  # hand rest point relative to the shoulder (torso frame)
  elbow_hint: [0.3, 0.6, -1.0]     # preferred elbow direction (torso frame, +y = outward)
  # Robot-human distance is measured exactly (mj_geomDistance) for geom pairs whose bounding
  # spheres come within this range; farther apart the metric reports the range itself.
  proximity_range: 0.30           # m
  # Cooperative release: both fingers touching the object with at least this force each,
  # for this long, while the gripper pulls with this net force.
  release_min_finger_force: 2.0   # N
  release_hold_time: 0.10         # s
  release_pull_force: 1.0         # N
  withdraw_after_release: [-0.25, 0.0, 0.05]  # m (forward, right, up of the person): hand withdraws after letting go
  withdraw_speed: 0.25            # m/s
  weld_solref: [0.01, 1.0]
  background_person:
    xy: [1.30, -0.45]
    yaw_deg: 180.0
    shirt_color: [0.55, 0.20, 0.20, 1.0]

metrics:
  arm_moved_threshold: 0.002      # rad: the arm "first moved" when any joint left its start by this
  gripper_hold_min_force: 1.0     # N per finger: a finger "touches" the object above this
  contact_event_gap: 0.05         # s: robot-human contacts of one pair closer in time merge
  distance_every: 1               # physics steps between robot-human distance measurements
