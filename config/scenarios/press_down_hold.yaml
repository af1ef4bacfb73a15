# The contact loop's ring: the right palm, facing down, presses from above on a fixed palm-sized
# object (the partner's hand held still, standing in for any stiff object under the hand); the
# intended hand goes 3 cm into it over 3 s and is held there 5 s, then lifts and returns. With
# the paper's controller preset and a firm hand (600 N/m, the grip co-contraction range
# 500-800 N/m) the blocked avatar is a 2000 N/m spring on the operator's hand and arm, and the
# force-feedback loop rings at about 2.9 Hz (test_teleop_observer, doc/deviations.md).
# Poses of the operator's intended hand frame in operator/torso [m, rad]; contact at z -0.162.
name: press_down_hold
description: "The palm pressing down on a fixed object, held: the contact loop's ring"
duration_s: 16.0
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 1.5, position: [0.4000, -0.2500, -0.0500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0, position: [0.6000, -0.2500, -0.0500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 6.0, position: [0.6000, -0.2500, -0.1900], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 11.0, position: [0.6000, -0.2500, -0.1900], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 12.0, position: [0.6000, -0.2500, -0.0500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 13.5, position: [0.4000, -0.2500, -0.0500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 15.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  partner_hand: {position: [0.6000, -0.2500, -0.2200], rpy: [0.0, 0.0, 0.0]}
