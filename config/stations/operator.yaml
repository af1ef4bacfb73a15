# The operator station: two Panda arms around a seated operator, each holding a glove adapter
# on the back of the operator's hand. Read by scripts/make_urdf.py (-> operator*.urdf), the
# simulator and the operator controllers; the workspace-analysis tool writes the `optimised`
# preset.
#
# Frames (tf, z up): operator/world on the floor below the operator's shoulders, x forward (the
# direction the operator faces), y to the operator's left. operator/torso at the operator's
# shoulder midpoint (seated), axes as operator/world. Each arm's base operator/<side>/link0 is
# placed in operator/torso by the mount pose of the selected preset (xyz [m], rpy [rad], URDF
# fixed-axis roll-pitch-yaw). The right arm is the mirror image of the left one in the torso's
# x-z plane (y -> -y, roll -> -roll, yaw -> -yaw); joints mirror as (-q1, q2, -q3, q4, -q5, q6,
# -q7). --mount-override x,y,z,roll,pitch,yaw of make_urdf.py sets the left mount and mirrors it.

station: operator

# The arm controllers' preset (config/controllers/<name>.yaml): tuned (the paper's laws with the
# package's additions) or paper (as published); the launch argument controller:= overrides it.
controller: tuned

# The simulator's integrator (plant/station_simulator.h): semi_explicit_euler2 (error-controlled)
# or semi_explicit_euler (fixed 1 ms step, one dynamics evaluation per tick: the station step
# drops from about 217 to 99 us, but the human's coupling to the gloves then integrates
# differently enough to move the tasks' contact forces by several newtons; the evaluations are
# tuned with the error-controlled one).
integrator: semi_explicit_euler2

# Collision thresholds of both operator arms (FCI setCollisionBehavior) on the estimated external
# joint torques [Nm] and the external wrench per base axis [N], [Nm]. A person moves these arms by
# pushing them (weightless motion is driven by the person's force) and holds against the
# displayed force, so the nominal thresholds (20 N) would stop the arm in ordinary use; these
# stay above a firm push (the simulated human holds up to about 60 N) and below the robot's
# torque limits. Joint position and velocity reflexes stay as on the avatar.
reflex:
  external_torque_threshold_nm: [60, 60, 50, 50, 12, 12, 12]
  external_force_threshold_n: [80, 80, 80]
  external_moment_threshold_nm: [30, 30, 30]

torso:
  xyz: [0.0, 0.0, 1.05]  # seated shoulder height [m]: seat 0.46 m + seated shoulder 0.59 m
  rpy: [0.0, 0.0, 0.0]
  shapes: []

default_mount: initial

# The home hand pose of each side, in operator/torso: the operator's hand 0.40 m in front of the
# shoulders, 0.20 m to its side and 0.27 m below, palm down, fingers forward (xyz [m], rpy
# [rad]). The home joints of each preset put the hand frame there (checked by the test): a tool
# that rewrites a preset's mount must solve them again.
home_hand:
  left: {xyz: [0.40, 0.20, -0.27], rpy: [3.141592653589793, 0.0, 0.0]}
  right: {xyz: [0.40, -0.20, -0.27], rpy: [-3.141592653589793, 0.0, 0.0]}

# Mount presets: per side the pose of link0 in operator/torso (xyz, rpy; the `<side>:` line
# holds both, read and rewritten in place by the workspace-analysis tool) and the home joints
# (joint1..joint7 [rad]) for that mount.
mounts:
  # Like the avatar's mount: the arm bases where the avatar's are relative to its torso
  # (see config/stations/avatar.yaml: 0.10 m either side, joint1 axis outward, tilted 15 deg
  # forward and 15 deg up). Kinematically the reference; physically the operator sits there.
  # At home every joint is at least 0.30 of its half-range from its limits.
  initial:
    left: {xyz: [0.0, 0.10, 0.0], rpy: [0.0, 1.3089969389957472, 1.3089969389957472],
           home: [-0.7796, 0.3135, -0.4368, -2.6226, 1.8945, 1.7895, -1.5613]}
    right: {xyz: [0.0, -0.10, 0.0], rpy: [0.0, 1.3089969389957472, -1.3089969389957472],
            home: [0.7796, 0.3135, 0.4368, -2.6226, -1.8945, 1.7895, 1.5613]}
  # Written by the workspace-analysis tool (`bash scripts/workspace.sh --write-preset`): the
  # mount that reaches the most of the 2,959 recorded hand poses of config/workspace/ (2,918,
  # 98.6 %, against 2,727 for the initial mount; doc/evaluation.md, Workspace). The base sits
  # behind, outside and above the operator's shoulder, so the arm reaches the wrist from
  # outside.
  optimised:
    left: {xyz: [-0.1402, 0.3883, 0.2097], rpy: [-2.6155, -0.5385, -1.0617],
           home: [0.5232, -1.3429, -0.7667, -2.8097, 1.7552, 1.2089, -1.3257]}
    right: {xyz: [-0.1402, -0.3883, 0.2097], rpy: [2.6155, -0.5385, 1.0617],
            home: [-0.5232, -1.3429, 0.7667, -2.8097, -1.7552, 1.2089, 1.3257]}

# home: the home joints of the default mount preset (a copy of mounts.<default_mount>.<side>.home
# for readers that take the home from the arm; make_urdf.py refuses a copy that differs).
arms:
  left:
    end_effector: glove
    home: [-0.7796, 0.3135, -0.4368, -2.6226, 1.8945, 1.7895, -1.5613]  # [rad], joint1..joint7
  right:
    end_effector: glove
    home: [0.7796, 0.3135, 0.4368, -2.6226, -1.8945, 1.7895, 1.5613]
