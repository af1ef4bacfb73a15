# A handshake: the right hand reaches forward with the palm facing left, closes
# half, shakes up and down three times at 2 Hz, opens and returns.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: handshake
description: "A handshake: the right hand reaches forward with the palm facing left, closes"
duration_s: 8.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5000, position: [0.5500, -0.1200, -0.0800], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 3.5000, position: [0.5800, -0.1200, -0.0800], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 3.7500, position: [0.5800, -0.1200, -0.0760], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 4.0000, position: [0.5800, -0.1200, -0.0840], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 4.2500, position: [0.5800, -0.1200, -0.0760], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 4.5000, position: [0.5800, -0.1200, -0.0840], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 4.7500, position: [0.5800, -0.1200, -0.0760], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 5.0000, position: [0.5800, -0.1200, -0.0840], rpy: [-1.5708, 0.0, 0.0], fingers: 0.6000}
      - {t: 5.5000, position: [0.5800, -0.1200, -0.0800], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 7.5000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 7.5000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  partner_hand: {position: [0.6600, -0.0800, -0.0800], rpy: [0.0, 0.0, 0.0]}
