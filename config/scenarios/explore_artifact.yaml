# Exploring an artifact: both hands touch the vase from two sides, feel along it
# upward, the right with its fingers a third closed, the left, 4 cm higher, with its fingers
# closed round the vase's neck, and let go (no grasp). The vase stands 0.65 m in front, 0.18 m
# right: at 0.58 m and 0.27 m right the left hand reaching across put its wrist (link 6) on the
# table; with both hands at one height the two wrists (link 7) met on the way in.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: explore_artifact
description: "Exploring an artifact: both hands touch the vase from two sides, feel along it"
duration_s: 10.5000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 1.5000, position: [0.4200, -0.2600, -0.1200], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.6500, -0.2700, -0.2200], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 4.5000, position: [0.6500, -0.2400, -0.2200], rpy: [-1.5708, 0.0, 0.0], fingers: 0.3000}
      - {t: 6.0000, position: [0.6500, -0.2400, -0.1500], rpy: [-1.5708, 0.0, 0.0], fingers: 0.3000}
      - {t: 7.5000, position: [0.6500, -0.2700, -0.1500], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 8.7500, position: [0.4200, -0.2600, -0.1200], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 10.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.6500, -0.0900, -0.1800], rpy: [1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 4.5000, position: [0.6500, -0.1200, -0.1800], rpy: [1.5708, 0.0, 0.0], fingers: 0.8}
      - {t: 6.0000, position: [0.6500, -0.1200, -0.1100], rpy: [1.5708, 0.0, 0.0], fingers: 0.8}
      - {t: 7.5000, position: [0.6500, -0.0900, -0.1100], rpy: [1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 10.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  vase: {position: [0.6500, -0.1800, -0.3500], rpy: [0.0, 0.0, 0.0]}
