# Placing the vase on the table (Fig. 6, 10): the right hand grasps the metal vase from the
# side, lifts it, carries it 0.19 m across, brings it down fast (0.105 m in 0.5 s) to 5 cm above
# the table and sets it down over 1 s. Put down fast all the way (0.165 m in 0.5 s), the vase,
# tilted 8-10 deg in the hand by the person's compliant wrist, struck the table with its foot's
# edge at about 0.5 m/s (120-300 N) and the avatar's wrist torque reflex stopped the arm at every
# landing (12 Nm, the joint's own limit); coming down fast to 3 cm above, it struck the table
# all the same. Lifting it is what rings (test_teleop_observer).
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: vase_place_harsh
description: "Placing the vase on the table (Fig. 6, 10): the right hand grasps it, lifts, carries and sets it down"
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
      - {t: 9.0000, position: [0.5500, -0.1500, -0.2050], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 10.0000, position: [0.5500, -0.1500, -0.2550], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 11.0000, position: [0.5500, -0.1500, -0.2550], rpy: [-1.5708, 0.0, 0.0], fingers: 0.8000}
      - {t: 12.0000, position: [0.5500, -0.1500, -0.2550], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 13.5000, position: [0.5500, -0.2000, -0.1500], rpy: [-1.5708, 0.0, 0.0], fingers: 0.0}
      - {t: 14.7500, position: [0.4000, -0.2600, -0.0800], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  vase: {position: [0.5800, -0.2700, -0.3500], rpy: [0.0, 0.0, 0.0]}
