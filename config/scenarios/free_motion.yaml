# Free motion for the effort experiment (Fig. 9): both hands repeat the same
# slow loop through the workspace, fingers open; nothing is touched.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: free_motion
description: "Free motion for the effort experiment (Fig. 9): both hands repeat the same"
duration_s: 20.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5000, position: [0.5000, -0.2000, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0000, position: [0.3500, -0.3200, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 7.5000, position: [0.4800, -0.2000, -0.2400], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 10.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 12.5000, position: [0.5000, -0.2000, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 15.0000, position: [0.3500, -0.3200, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 17.5000, position: [0.4800, -0.2000, -0.2400], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 20.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5000, position: [0.5000, 0.2000, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0000, position: [0.3500, 0.3200, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 7.5000, position: [0.4800, 0.2000, -0.2400], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 10.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 12.5000, position: [0.5000, 0.2000, -0.1500], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 15.0000, position: [0.3500, 0.3200, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 17.5000, position: [0.4800, 0.2000, -0.2400], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 20.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
