# Bimanual peg-in-hole (the user study, Fig. 11): both objects are grasped and the bar is
# inserted into the part's hole.
#  - Left hand (SIH): picks the printed part (96 mm across) between thumb and fingers at 0.8
#    closure, palm down, holds the grip 0.8 s before lifting, sets the part down in front of the
#    avatar, lets go and goes home (t 0-13 s).
#  - Right hand (SVH): picks the aluminium bar upright from its stand, palm down, pinched 40 mm
#    below its top between the fully flexed thumb and the index finger (fingers [1.0, 0.8, 0.6,
#    0.4, 0.4]); waits beside the part until the left hand is away, lowers the bar into the hole
#    to the table (t 13-14.5 s), opens (15.5-16.5 s) and goes home.
# The insertion point is where the part comes to rest after the left hand lets go (it settles
# 15 mm to the left of the point the left hand aims at, within 3 mm in all three operator
# modes), as an operator places the bar where they see the part.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso.
name: peg_in_hole
description: "Bimanual peg-in-hole (the user study, Fig. 11): place the part, insert the bar"
duration_s: 21.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.5, position: [0.5780, -0.2460, -0.1000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 4.0, position: [0.5780, -0.2460, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0, position: [0.5780, -0.2460, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 5.8, position: [0.5780, -0.2460, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 7.0, position: [0.5780, -0.2460, -0.0600], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 9.0, position: [0.4890, -0.1310, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 11.5, position: [0.4890, -0.1310, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 13.0, position: [0.4890, -0.0310, -0.1100], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 14.5, position: [0.4890, -0.0310, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 15.5, position: [0.4890, -0.0310, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: [1.00, 0.80, 0.60, 0.40, 0.40]}
      - {t: 16.5, position: [0.4890, -0.0310, -0.1600], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 17.5, position: [0.4890, -0.0310, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 20.5, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 2.0, position: [0.4760, 0.1600, -0.1980], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0, position: [0.4760, 0.1600, -0.2480], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 4.0, position: [0.4760, 0.1600, -0.2480], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 4.8, position: [0.4760, 0.1600, -0.2480], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 5.6, position: [0.4760, 0.1600, -0.1980], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 7.4, position: [0.5560, 0.0000, -0.1980], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 8.0, position: [0.5560, 0.0000, -0.2450], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 8.5, position: [0.5560, 0.0000, -0.2450], rpy: [3.1416, 0.0, 0.0], fingers: 0.8}
      - {t: 9.5, position: [0.5560, 0.0000, -0.2450], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 10.5, position: [0.5560, 0.0500, -0.1680], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 13.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 20.5, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  bar_stand: {position: [0.6600, -0.2000, -0.3500], rpy: [0.0, 0.0, 0.0]}
  peg: {position: [0.6600, -0.2000, -0.2745], rpy: [0.0, -1.5708, 0.0]}
  hole_part: {position: [0.5000, 0.1600, -0.3500], rpy: [0.0, 0.0, 0.0]}
