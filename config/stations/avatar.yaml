# The avatar station: two Panda arms on an anthropomorphic upper body, a table in front.
# Read by scripts/make_urdf.py (-> avatar.urdf), the simulator and the avatar controllers.
#
# Frames (tf, z up): avatar/world on the floor below the torso, x forward (the direction the
# robot faces), y to its left. avatar/torso at shoulder height midway between the shoulders,
# axes as avatar/world. Each arm's base avatar/<side>/link0 is placed in avatar/torso by its
# mount pose (xyz [m], rpy [rad], URDF fixed-axis roll-pitch-yaw). The right arm is the mirror
# image of the left one in the torso's x-z plane (y -> -y, roll -> -roll, yaw -> -yaw), and its
# joint configuration mirrors as (-q1, q2, -q3, q4, -q5, q6, -q7) (checked by the test).

station: avatar

# The arm controllers' preset (config/controllers/<name>.yaml): tuned (the paper's laws with the
# package's additions) or paper (as published); the launch argument controller:= overrides it.
controller: tuned

# The simulator's integrator (plant/station_simulator.h): the fixed-step semi_explicit_euler
# (one dynamics evaluation per 1 ms tick) or the error-controlled semi_explicit_euler2 (two per
# tick, about 2.1 x the cost). Every task and test of the package runs with the fixed step,
# contacts of the fingers, light objects and forearms with the table included. A world that
# starts with bodies deep inside one another is its limit: with links 3-13 cm inside the table,
# Simbody's contact forces came out non-finite on the 33rd tick (semi_explicit_euler2 went on).
integrator: semi_explicit_euler

# Collision thresholds of both avatar arms (FCI setCollisionBehavior) on the estimated external
# joint torques [Nm] and the external wrench per base axis [N], [Nm]. The avatar holds objects
# and people's hands: with the nominal thresholds (20 N per axis) the arm's own estimate stopped
# it while it held the 1 kg vase (the vase's weight and its acceleration: 24-27 N), at a firm
# handshake (25 N) and with a forearm resting on a puzzle piece's table (26 N), all
# (tools/teleop_sim, the main job's tasks). These are the operator arms' thresholds: above those
# contacts, below the robot's torque limits, and well below the blow of a high five (150 N at
# the hand, test_avatar_arm_controller_safety). Joint position and velocity reflexes as the Panda.
reflex:
  external_torque_threshold_nm: [60, 60, 50, 50, 12, 12, 12]
  external_force_threshold_n: [80, 80, 80]
  external_moment_threshold_nm: [30, 30, 30]

torso:
  xyz: [0.0, 0.0, 1.10]  # in avatar/world [m]: shoulder height 1.10 m
  rpy: [0.0, 0.0, 0.0]
  # upper-body structure between and below the arm bases, in avatar/torso [m] (drawn and used
  # for collision)
  shapes:
    - {box: {size: [0.22, 0.16, 0.60]}, xyz: [-0.03, 0.0, -0.25]}

# The V: each arm's joint1 axis (link0's z) points outward, tilted 15 deg forward and 15 deg up
# (seen from the front and from above the two arms open like a V). link0's x axis is the
# downward direction perpendicular to that axis. In rpy: left (0, 75 deg, 75 deg), right
# (0, 75 deg, -75 deg). The bases sit 0.10 m either side of the torso centre (link0 spacing
# 0.20 m); the Panda's own shoulders (the joint2 axes, 0.333 m out along joint1) are then
# 0.82 m apart, 0.086 m above the torso frame.
# Chosen by a sweep of the tilt (forward -45..45 deg, up/down -60..60 deg) and the base spacing
# (0.10-0.30 m): for 81 hand poses in front of the chest (0.3-0.5 m forward, 0.05-0.25 m to the
# hand's side of the midline, 0-0.4 m below the shoulders; palm down, palm facing the midline,
# and 45 deg between), inverse kinematics with restarts reaches 76 of 81; the mean distance of
# the worst of joints 2-7 to its nearest limit is 0.26 of the joint's half-range (horizontal
# untilted bases: 0.25 with 0.97 m between the Panda shoulders; bases tilted down 30 deg: 0.20).
#
# home: the hand where the operator's home puts it (0.40 m in front of the torso, 0.20 m to its
# side, 0.27 m below the shoulders), the palm facing down and toward the midline at 45 deg,
# elbow out and down (the link4 origin 0.63 m from the midline, 0.14 m below the shoulders; with
# the Panda's long wrist the elbow cannot hang lower for this hand pose); every joint at least
# 0.36 of its half-range from its limits. The wrist (link7) is 3 cm above the table top; with the
# hand 0.30 m below the shoulders it was 5 mm, and a few degrees of pitch put it on the table. At
# 0.45 m in front the fingers of the right hand reached into the vase where the vase tasks place
# it (0.58 m, 0.27 m right). The joints are the inverse-kinematics solution farthest from the
# limits for the hand 0.45 m in front and 0.30 m below, moved with it by warm-started solves.
#
# workspace: the box the arm's hand commands are clamped to, in avatar/torso [m] (the avatar
# controllers; a command outside is clamped onto it and counted in diagnostics). It holds every
# hand pose of the recorded operator workspace (config/workspace/: x 0.07-0.65, y -0.26-0.83 for
# the left hand, z -0.60-0.52) with 5-15 cm to spare, and keeps the hand out of the space behind
# the shoulders and across the other arm's side.
arms:
  left:
    end_effector: sih
    mount: {xyz: [0.0, 0.10, 0.0], rpy: [0.0, 1.3089969389957472, 1.3089969389957472]}
    home: [0.6369, 0.9776, -0.8024, -2.5228, -1.5997, 1.9579, 0.6833]  # [rad], joint1..joint7
    workspace: {min: [-0.05, -0.35, -0.65], max: [0.80, 0.90, 0.60]}
  right:
    end_effector: svh
    mount: {xyz: [0.0, -0.10, 0.0], rpy: [0.0, 1.3089969389957472, -1.3089969389957472]}
    home: [-0.6369, 0.9776, 0.8024, -2.5228, 1.5997, 1.9579, -0.6833]
    workspace: {min: [-0.05, -0.90, -0.65], max: [0.80, 0.35, 0.60]}

table:
  # A table in front of the robot, in avatar/world [m]: the top's centre and its size. The top
  # is 0.75 m above the floor (0.35 m below the shoulders); its front edge 0.30 m in front of
  # the torso, so the forearms can touch it as in the paper's Fig. 4.
  height: 0.75  # [m], top surface above the floor (= top_centre z)
  top_centre: [0.65, 0.0, 0.75]
  size: [0.70, 1.20, 0.04]  # x (depth), y (width), z (thickness of the top)
