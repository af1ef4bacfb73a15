# A high five (Table 3: a torque-limit stop at a high five): the raised right palm, facing
# forward, is pushed fast (0.27 m in 0.6 s) against the partner's hand in front of the avatar.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: high_five
description: "A high five (Table 3: a torque-limit stop at a high five): the raised right"
duration_s: 8.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5000, position: [0.3500, -0.2500, 0.1000], rpy: [0.0, -1.5708, 3.1416], fingers: 0.0}
      - {t: 3.5000, position: [0.3500, -0.2500, 0.1000], rpy: [0.0, -1.5708, 3.1416], fingers: 0.0}
      - {t: 4.1000, position: [0.6200, -0.2500, 0.1000], rpy: [0.0, -1.5708, 3.1416], fingers: 0.0}
      - {t: 4.5000, position: [0.6200, -0.2500, 0.1000], rpy: [0.0, -1.5708, 3.1416], fingers: 0.0}
      - {t: 5.5000, position: [0.4000, -0.2500, 0.0500], rpy: [0.0, -1.5708, 3.1416], fingers: 0.0}
      - {t: 7.5000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 8.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  partner_hand: {position: [0.6800, -0.2500, 0.1600], rpy: [0.0, 0.0, 0.0]}
