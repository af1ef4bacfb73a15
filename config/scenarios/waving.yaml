# Waving (Table 3: a velocity-limit stop while waving): the right hand is raised,
# palm forward, and swings side to side at 1.5 Hz, 0.2 m and +-26 deg.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: waving
description: "Waving (Table 3: a velocity-limit stop while waving): the right hand is raised,"
duration_s: 9.1000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.0000, position: [0.4000, -0.2800, 0.2000], rpy: [0.0, -1.5208, 3.1416], fingers: 0.0}
      - {t: 2.3333, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 2.6667, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 3.0000, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 3.3333, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 3.6667, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 4.0000, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 4.3333, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 4.6667, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 5.0000, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 5.3333, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 5.6667, position: [0.4000, -0.1800, 0.2000], rpy: [-1.5708, -1.1208, -1.5708], fingers: 0.0}
      - {t: 6.0000, position: [0.4000, -0.3800, 0.2000], rpy: [1.5708, -1.1208, 1.5708], fingers: 0.0}
      - {t: 6.6000, position: [0.4000, -0.2800, 0.2000], rpy: [0.0, -1.5208, 3.1416], fingers: 0.0}
      - {t: 8.6000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 8.6000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
