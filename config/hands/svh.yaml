# Schunk SVH (five-finger hand, right avatar hand): 20 joints, 9 actuated channels.
#
# The one source of the hand's joint couplings: scripts/make_urdf.py writes the URDF <mimic>
# joints from this file, and the hand controllers and the simulator read the channels from it.
#
# Per actuated channel:
#   joint:    URDF joint name relative to the arm prefix; the full name is
#             <station>/<side>/<joint>, e.g. avatar/right/svh/thumb_flexion.
#   limits:   [min, max] of the actuated joint [rad]; 0 is the open hand.
#   velocity: maximum joint velocity [rad/s]; effort: maximum joint torque [Nm] (URDF <limit>).
#   fingers:  the finger it belongs to (thumb, index, middle, ring, pinky): the motor current of
#             this channel switches that finger's glove brake, unless brake_fingers says otherwise.
#   brake_fingers: (optional) the fingers whose glove brake this channel's current switches, when
#             not those of `fingers`; [] for none.
#   coupled:  the joints that follow it (URDF <mimic>): q = multiplier * q_channel + offset
#             [rad]. Their limits are the channel's limits mapped through that line.
#   glove:    the operator's glove readings the channel follows (control::HandMapping):
#             readings: <finger>/<joint> (joint 0 abduction, thumb: opposition; 1..3 flexion from
#             proximal to distal), summed into u; range: u's nominal span [rad] between the
#             calibration poses lower_pose (default open) and upper_pose (default fist), which map
#             to the lower and upper limit; the uncalibrated gain is (upper - lower) / range.
#             Nominal spans of the operator's joints: MCP flexion 1.40 (80 deg), PIP + DIP 2.80,
#             thumb MCP + IP 2.20, thumb opposition 1.00, pinky abduction 0.35.
# Each actuated URDF joint is named after its channel. Finger joints: <finger>_spread
# (abduction), <finger>_proximal or the channel name (base joint, MCP), <finger>_distal (middle
# joint, PIP), <finger>_tip (outer joint, DIP); the thumb has thumb_opposition, thumb_flexion,
# thumb_middle and thumb_distal; palm_cup curls the ring/pinky side of the palm.
# The multipliers are those of the real hand's mechanical couplings. finger_spread drives the
# pinky's abduction directly and the index and ring finger at half the angle (the middle
# finger does not spread); the palm joint that cups the ring/pinky side of the palm follows the
# thumb opposition 1:1.

hand: svh
actuated_dof: 9
total_joints: 20

channels:
  thumb_flexion:
    joint: svh/thumb_flexion
    limits: [0.0, 0.9704]
    velocity: 1.0
    effort: 1.0
    fingers: [thumb]
    coupled:
      - {joint: svh/thumb_middle, multiplier: 1.01511, offset: 0.0}
      - {joint: svh/thumb_distal, multiplier: 1.44889, offset: 0.0}
    glove: {readings: [thumb/2, thumb/3], range: 2.20}
  thumb_opposition:
    joint: svh/thumb_opposition
    limits: [0.0, 0.9879]
    velocity: 1.0
    effort: 1.0
    fingers: [thumb]
    coupled:
      - {joint: svh/palm_cup, multiplier: 1.0, offset: 0.0}
    glove: {readings: [thumb/0], range: 1.00, upper_pose: thumb_opposed}
  index_distal:
    joint: svh/index_distal
    limits: [0.0, 1.334]
    velocity: 1.0
    effort: 0.5
    fingers: [index]
    coupled:
      - {joint: svh/index_tip, multiplier: 1.045, offset: 0.0}
    glove: {readings: [index/2, index/3], range: 2.80}
  index_proximal:
    joint: svh/index_proximal
    limits: [0.0, 0.798]
    velocity: 1.0
    effort: 0.5
    fingers: [index]
    coupled: []
    glove: {readings: [index/1], range: 1.40}
  middle_distal:
    joint: svh/middle_distal
    limits: [0.0, 1.334]
    velocity: 1.0
    effort: 0.5
    fingers: [middle]
    coupled:
      - {joint: svh/middle_tip, multiplier: 1.0454, offset: 0.0}
    glove: {readings: [middle/2, middle/3], range: 2.80}
  middle_proximal:
    joint: svh/middle_proximal
    limits: [0.0, 0.798]
    velocity: 1.0
    effort: 0.5
    fingers: [middle]
    coupled: []
    glove: {readings: [middle/1], range: 1.40}
  ring:
    joint: svh/ring
    limits: [0.0, 0.98]
    velocity: 1.0
    effort: 0.5
    fingers: [ring]
    coupled:
      - {joint: svh/ring_distal, multiplier: 1.3588, offset: 0.0}
      - {joint: svh/ring_tip, multiplier: 1.42093, offset: 0.0}
    glove: {readings: [ring/1, ring/2, ring/3], range: 4.20}
  pinky:
    joint: svh/pinky
    limits: [0.0, 0.98]
    velocity: 1.0
    effort: 0.5
    fingers: [pinky]
    coupled:
      - {joint: svh/pinky_distal, multiplier: 1.3588, offset: 0.0}
      - {joint: svh/pinky_tip, multiplier: 1.42307, offset: 0.0}
    glove: {readings: [pinky/1, pinky/2, pinky/3], range: 4.20}
  finger_spread:
    joint: svh/finger_spread
    limits: [0.0, 0.5829]
    velocity: 1.0
    effort: 0.5
    fingers: [pinky]
    # The glove's brakes resist flexion; the spread motor's current rises when the fingers are
    # pushed sideways (or touch each other in a fist), which says nothing about a finger
    # closing on an object: it switches no brake.
    brake_fingers: []
    coupled:
      - {joint: svh/index_spread, multiplier: 0.5, offset: 0.0}
      - {joint: svh/ring_spread, multiplier: 0.5, offset: 0.0}
    glove: {readings: [pinky/0], range: 0.35, lower_pose: fist, upper_pose: open}
