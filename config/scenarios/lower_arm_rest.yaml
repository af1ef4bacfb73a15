# Resting the lower arm on the table (Fig. 4): the right hand goes low and close
# to the table edge so that the forearm, not the hand, touches the table top.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: lower_arm_rest
description: "Resting the lower arm on the table (Fig. 4): the right hand goes low and close"
duration_s: 12.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.4200, -0.2400, -0.3100], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0000, position: [0.4000, -0.2400, -0.3350], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 9.0000, position: [0.4000, -0.2400, -0.3350], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 11.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 12.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
