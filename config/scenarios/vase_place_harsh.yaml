# Placing the vase harshly on the table (Fig. 6, 10): the right hand grasps
# the metal vase from the side, lifts it, and puts it down fast (0.19 m in 0.5 s).
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: vase_place_harsh
description: "Placing the vase harshly on the table (Fig. 6, 10): the right hand grasps"
duration_s: 16.5000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 1.2500, position: [0.4000, -0.2600, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5000, position: [0.5400, -0.3600, -0.2000], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 4.0000, position: [0.5400, -0.3400, -0.2700], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0000, position: [0.5400, -0.3400, -0.2700], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 6.5000, position: [0.5400, -0.3400, -0.1000], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 8.5000, position: [0.5500, -0.1500, -0.1000], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 9.0000, position: [0.5500, -0.1500, -0.2650], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 11.0000, position: [0.5500, -0.1500, -0.2650], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 12.0000, position: [0.5500, -0.1500, -0.2650], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 13.5000, position: [0.5500, -0.2000, -0.1500], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 14.7500, position: [0.4000, -0.2600, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  vase: {position: [0.5800, -0.2700, -0.3500], rpy: [0.0, 0.0, 0.0]}
