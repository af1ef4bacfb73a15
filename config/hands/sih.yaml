# Schunk SIH (five-finger hand, left avatar hand): 11 joints, 5 actuated channels.
#
# The one source of the hand's joint couplings: scripts/make_urdf.py writes the URDF <mimic>
# joints from this file, and the hand controllers and the simulator read the channels from it.
# Keys as in svh.yaml:
#   joint:    URDF joint name relative to the arm prefix (avatar/left/sih/thumb_flexion, ...).
#   limits:   [min, max] of the actuated joint [rad]; 0 is the open hand.
#   velocity: [rad/s]; effort: [Nm] (URDF <limit>).
#   fingers:  the finger(s) whose glove brake this channel's motor current switches; ring_pinky
#             drives two fingers and lists both.
#   coupled:  joints that follow it (URDF <mimic>): q = multiplier * q_channel + offset [rad].
#   glove:    the glove readings it follows and their nominal span, as in svh.yaml; ring_pinky
#             sums both fingers' flexion (each contributes half of its span).
# Each actuated URDF joint is named after its channel (sih/index is the index finger's base
# joint, sih/ring_pinky the ring finger's; the little finger's joints follow it).
# Each finger of the SIH has two phalanges; one tendon/linkage drive closes both, so the distal
# joint follows the proximal one. No ratio is published: we take 1:1 (both close over
# 0..90 degrees), and the little finger follows the ring finger's drive 1:1.

hand: sih
actuated_dof: 5
total_joints: 11

channels:
  thumb_flexion:
    joint: sih/thumb_flexion
    limits: [0.0, 1.5708]
    velocity: 1.5
    effort: 1.5
    fingers: [thumb]
    coupled:
      - {joint: sih/thumb_distal, multiplier: 1.0, offset: 0.0}
    glove: {readings: [thumb/2, thumb/3], range: 2.20}
  thumb_opposition:
    joint: sih/thumb_opposition
    limits: [0.0, 1.5708]
    velocity: 1.5
    effort: 1.5
    fingers: [thumb]
    coupled: []
    glove: {readings: [thumb/0], range: 1.00, upper_pose: thumb_opposed}
  index:
    joint: sih/index
    limits: [0.0, 1.5708]
    velocity: 1.5
    effort: 1.5
    fingers: [index]
    coupled:
      - {joint: sih/index_distal, multiplier: 1.0, offset: 0.0}
    glove: {readings: [index/1, index/2, index/3], range: 4.20}
  middle:
    joint: sih/middle
    limits: [0.0, 1.5708]
    velocity: 1.5
    effort: 1.5
    fingers: [middle]
    coupled:
      - {joint: sih/middle_distal, multiplier: 1.0, offset: 0.0}
    glove: {readings: [middle/1, middle/2, middle/3], range: 4.20}
  ring_pinky:
    joint: sih/ring_pinky
    limits: [0.0, 1.5708]
    velocity: 1.5
    effort: 1.5
    fingers: [ring, pinky]
    coupled:
      - {joint: sih/ring_distal, multiplier: 1.0, offset: 0.0}
      - {joint: sih/pinky_proximal, multiplier: 1.0, offset: 0.0}
      - {joint: sih/pinky_distal, multiplier: 1.0, offset: 0.0}
    glove: {readings: [ring/1, ring/2, ring/3, pinky/1, pinky/2, pinky/3], range: 8.40}
