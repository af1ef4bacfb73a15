# Bimanual peg-in-hole (the user study, Fig. 11): the right hand picks the
# aluminium bar, the left the printed part; the bar is pushed into the hole.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: peg_in_hole
description: "Bimanual peg-in-hole (the user study, Fig. 11): the right hand picks the"
duration_s: 18.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.4500, -0.1000, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 4.5000, position: [0.4500, -0.1000, -0.3100], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.5000, position: [0.4500, -0.1000, -0.3100], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 7.5000, position: [0.4500, -0.1000, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 10.0000, position: [0.4800, -0.0200, -0.1000], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 13.0000, position: [0.4800, 0.0200, -0.1000], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 15.0000, position: [0.4800, 0.0200, -0.1000], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 16.0000, position: [0.4800, 0.0200, -0.1000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 18.0000, position: [0.4000, -0.2000, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.4500, 0.1500, -0.2400], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 4.5000, position: [0.4500, 0.1500, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.5000, position: [0.4500, 0.1500, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 7.5000, position: [0.4500, 0.1500, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.8000}
      - {t: 10.0000, position: [0.5000, 0.1200, -0.1200], rpy: [1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 15.0000, position: [0.5000, 0.1200, -0.1200], rpy: [1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 16.0000, position: [0.5000, 0.1200, -0.1200], rpy: [1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 18.0000, position: [0.4000, 0.2000, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  peg: {position: [0.4500, -0.1000, -0.3400], rpy: [0.0, 0.0, 1.5708]}
  hole_part: {position: [0.4500, 0.1500, -0.3500], rpy: [0.0, 0.0, 0.0]}
