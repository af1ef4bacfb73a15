# What is mounted on the Panda's flange (link8): the wrist F/T sensor, and on it one
# end-effector per arm. scripts/make_urdf.py turns this into URDF links below link8.
#
# Units: m, kg, rad. Masses and sizes are datasheet-like plausible values (no CAD data):
# the inertia of each body is computed by the generator from its shapes below (solids of
# uniform density: box, cylinder, sphere), so every inertia is physical (positive definite,
# triangle inequality).
#
# Shapes, in the frame of their link:
#   {box: {size: [x, y, z]}, xyz, rpy}
#   {cylinder: {radius, length}, xyz, rpy}     (a URDF cylinder lies along its own z)
#   {sphere: {radius}, xyz}
#   {phalanx: {radius, length}}                (a cylinder along the link's x from 0 to length)
#   visual_only: true   drawn, but neither collision geometry nor mass (e.g. the human hand).
#
# THE COMMON HAND FRAME `hand` (the same convention on every end-effector, both stations):
# origin at the centre of the palm (mid-thickness), x along the middle finger from the wrist
# toward the finger tips, z the palm normal pointing out of the palm (the grasp direction),
# y = z cross x. For a right hand the thumb is then on the -y side, for a left hand on +y.

ft_sensor:
  model: OnRobot HEX-E
  mass: 0.347  # [kg], datasheet
  # The sensor stack (robot adapter, sensing body, tool adapter) is a cylinder of 71 mm
  # diameter and 50 mm height on the flange, on the flange axis. The sensing origin (the frame
  # `ft_sensor`, in which the sensor reports wrenches) is on that axis 40 mm above the flange
  # face, its axes those of link8 (assumed: no published drawing of the sensing origin).
  # The tool-side mounting face is 10 mm further.
  sensing_origin: {xyz: [0.0, 0.0, 0.040], rpy: [0.0, 0.0, 0.0]}  # ft_sensor in link8
  tool_face: {xyz: [0.0, 0.0, 0.010], rpy: [0.0, 0.0, 0.0]}  # tool mounting face in ft_sensor
  # The whole sensor's mass is modelled on the `ft_sensor` link. The sensor measures the
  # wrench that everything beyond the tool face (the end-effector subtree) exerts on it.
  shapes:  # in the ft_sensor frame: from the flange (z = -0.040) to the tool face (z = +0.010)
    - {cylinder: {radius: 0.0355, length: 0.050}, xyz: [0.0, 0.0, -0.015]}
  color: [0.15, 0.15, 0.15, 1.0]

end_effectors:
  # --------------------------------------------------------------------- bare arm (tests)
  plain:
    description: no end-effector; a hand frame 0.10 m beyond the sensor's tool face
    # base frame of the end-effector in the tool-face frame, given by its x and z axes
    mount: {xyz: [0.0, 0.0, 0.0], x_axis: [1.0, 0.0, 0.0], z_axis: [0.0, 0.0, 1.0]}
    hand: {parent: null, xyz: [0.0, 0.0, 0.10]}  # parent null: on the tool face, mount axes
    links: {}

  # --------------------------------------------------------------- operator: glove adapter
  glove:
    description: >
      3D-printed adapter holding the SenseGlove on the back of the operator's hand. The Panda
      attaches from outside: the sensor's z axis points from the back of the hand through the
      palm, so the hand frame's z (out of the palm) is the sensor's z and its x (toward the
      fingers) the sensor's x. The hand frame is the centre of the human palm inside the glove:
      20 mm toward the fingers from the sensor axis and 70 mm from the tool face (adapter
      40 mm, glove back plate 15 mm, half a hand's thickness 15 mm).
    mount: {xyz: [0.0, 0.0, 0.0], x_axis: [1.0, 0.0, 0.0], z_axis: [0.0, 0.0, 1.0]}
    hand: {parent: base, xyz: [0.02, 0.0, 0.07]}  # in the base frame, base axes
    links:
      base:
        mass: 0.30  # adapter and the glove's back plate [kg]
        color: [0.2, 0.35, 0.8, 1.0]
        shapes:
          - {box: {size: [0.07, 0.07, 0.04]}, xyz: [0.0, 0.0, 0.02]}
          - {box: {size: [0.10, 0.08, 0.015]}, xyz: [0.02, 0.0, 0.0475]}
          # the operator's hand (not part of the robot): palm and fingers, drawn only
          - {box: {size: [0.09, 0.085, 0.03]}, xyz: [0.02, 0.0, 0.07], visual_only: true}
          - {box: {size: [0.085, 0.08, 0.02]}, xyz: [0.1075, 0.0, 0.075], visual_only: true}

  # -------------------------------------------------------- avatar right hand: Schunk SVH
  svh:
    description: >
      Schunk SVH five-finger hand (right hand), about 1.3 kg, 20 joints of which 9 actuated
      (config/hands/svh.yaml). The wrist sits on the tool face with the hand's long axis along
      the sensor's z; the palm faces the sensor's +x. The base frame has the axes of the hand
      frame (x toward the finger tips, z out of the palm) with its origin at the wrist face.
    side: right
    hand_config: config/hands/svh.yaml
    mount: {xyz: [0.0, 0.0, 0.0], x_axis: [0.0, 0.0, 1.0], z_axis: [1.0, 0.0, 0.0]}
    hand: {parent: base, xyz: [0.085, 0.0, 0.0]}
    color: [0.3, 0.3, 0.32, 1.0]
    links:
      base:  # wrist, palm with the drives
        mass: 0.892
        shapes:
          - {cylinder: {radius: 0.035, length: 0.03}, xyz: [0.015, 0.0, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
          - {box: {size: [0.095, 0.085, 0.034]}, xyz: [0.0775, 0.0, 0.0]}
          - {box: {size: [0.015, 0.0475, 0.034]}, xyz: [0.1325, -0.01875, 0.0]}
      palm_outer:  # ring/pinky side of the palm, cups with the thumb opposition
        parent: base
        joint: {name: palm_cup, xyz: [0.125, 0.005, 0.0], axis: [1.0, 0.0, 0.0]}
        mass: 0.04
        shapes:
          - {box: {size: [0.02, 0.0375, 0.03]}, xyz: [0.01, 0.01875, 0.0]}
      # thumb (on -y for the right hand). Its base sits 60 mm behind the index knuckle; the
      # opposition axis points back toward the wrist, across the palm and slightly out of it
      # (0.8 rad from the hand's long axis in the palm plane, tilted 0.2 rad toward the palm
      # normal), so opposition swings the thumb out of the palm plane and toward the fingers
      # together. At 0.8 of full closure (the scenarios' grip) the thumb tip then meets the index
      # tip at its height, 33-34 mm apart centre to centre, which pinches a 20 mm bar (tips 9.5
      # and 8.5 mm): beside the index with the finger channels rigid, in front of it along the
      # palm with the coupled joints (finger_couplings). About the palm's long axis alone the
      # thumb curled back over the wrist and its tip stayed 97-110 mm from the index tip.
      thumb_base:
        parent: base
        joint: {name: thumb_opposition, xyz: [0.08, -0.03, 0.0], axis: [-0.6828189603889091, 0.7030567291014661, 0.19866933079506124]}
        mass: 0.04
        shapes:
          - {box: {size: [0.03, 0.02, 0.025]}, xyz: [0.0, -0.01, 0.0]}
      thumb_phalanx1:
        parent: thumb_base
        joint: {name: thumb_flexion, xyz: [0.0, -0.02, 0.0], rpy: [0.0, 0.0, -1.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.03
        shapes: [{phalanx: {radius: 0.011, length: 0.045}}]
      thumb_phalanx2:
        parent: thumb_phalanx1
        joint: {name: thumb_middle, xyz: [0.045, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.02
        shapes: [{phalanx: {radius: 0.010, length: 0.035}}]
      thumb_phalanx3:
        parent: thumb_phalanx2
        joint: {name: thumb_distal, xyz: [0.035, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.015
        shapes: [{phalanx: {radius: 0.0095, length: 0.028}}]
      # index finger (next to the thumb)
      index_knuckle:
        parent: base
        joint: {name: index_spread, xyz: [0.14, -0.03, 0.0], axis: [0.0, 0.0, -1.0]}
        mass: 0.008
        shapes: [{sphere: {radius: 0.0095}}]
      index_phalanx1:
        parent: index_knuckle
        joint: {name: index_proximal, xyz: [0.0, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.03
        shapes: [{phalanx: {radius: 0.0095, length: 0.048}}]
      index_phalanx2:
        parent: index_phalanx1
        joint: {name: index_distal, xyz: [0.048, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.02
        shapes: [{phalanx: {radius: 0.009, length: 0.028}}]
      index_phalanx3:
        parent: index_phalanx2
        joint: {name: index_tip, xyz: [0.028, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.012
        shapes: [{phalanx: {radius: 0.0085, length: 0.022}}]
      # middle finger (no spread)
      middle_phalanx1:
        parent: base
        joint: {name: middle_proximal, xyz: [0.14, -0.009, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.032
        shapes: [{phalanx: {radius: 0.0095, length: 0.050}}]
      middle_phalanx2:
        parent: middle_phalanx1
        joint: {name: middle_distal, xyz: [0.050, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.02
        shapes: [{phalanx: {radius: 0.009, length: 0.030}}]
      middle_phalanx3:
        parent: middle_phalanx2
        joint: {name: middle_tip, xyz: [0.030, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.012
        shapes: [{phalanx: {radius: 0.0085, length: 0.023}}]
      # ring finger (on the cupping part of the palm)
      ring_knuckle:
        parent: palm_outer
        joint: {name: ring_spread, xyz: [0.02, 0.007, 0.0], axis: [0.0, 0.0, 1.0]}
        mass: 0.008
        shapes: [{sphere: {radius: 0.0095}}]
      ring_phalanx1:
        parent: ring_knuckle
        joint: {name: ring, xyz: [0.0, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.03
        shapes: [{phalanx: {radius: 0.0095, length: 0.048}}]
      ring_phalanx2:
        parent: ring_phalanx1
        joint: {name: ring_distal, xyz: [0.048, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.02
        shapes: [{phalanx: {radius: 0.009, length: 0.028}}]
      ring_phalanx3:
        parent: ring_phalanx2
        joint: {name: ring_tip, xyz: [0.028, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.012
        shapes: [{phalanx: {radius: 0.0085, length: 0.022}}]
      # little finger
      pinky_knuckle:
        parent: palm_outer
        joint: {name: finger_spread, xyz: [0.015, 0.027, 0.0], axis: [0.0, 0.0, 1.0]}
        mass: 0.008
        shapes: [{sphere: {radius: 0.0085}}]
      pinky_phalanx1:
        parent: pinky_knuckle
        joint: {name: pinky, xyz: [0.0, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.025
        shapes: [{phalanx: {radius: 0.0085, length: 0.038}}]
      pinky_phalanx2:
        parent: pinky_phalanx1
        joint: {name: pinky_distal, xyz: [0.038, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.016
        shapes: [{phalanx: {radius: 0.008, length: 0.024}}]
      pinky_phalanx3:
        parent: pinky_phalanx2
        joint: {name: pinky_tip, xyz: [0.024, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.01
        shapes: [{phalanx: {radius: 0.0075, length: 0.019}}]

  # --------------------------------------------------------- avatar left hand: Schunk SIH
  sih:
    description: >
      Schunk SIH five-finger hand (left hand), about 1.0 kg, 11 joints of which 5 actuated
      (config/hands/sih.yaml). Mounted like the SVH: long axis along the sensor's z, palm
      facing the sensor's +x; base frame with the hand frame's axes, origin at the wrist face.
      Its palm centre is 85 mm from the wrist face as on the SVH, so both avatar hand frames
      sit at the same place on their sensors (mirrored arms give mirrored hand frames).
    side: left
    hand_config: config/hands/sih.yaml
    mount: {xyz: [0.0, 0.0, 0.0], x_axis: [0.0, 0.0, 1.0], z_axis: [1.0, 0.0, 0.0]}
    hand: {parent: base, xyz: [0.085, 0.0, 0.0]}
    color: [0.55, 0.55, 0.6, 1.0]
    links:
      base:
        mass: 0.697
        shapes:
          - {cylinder: {radius: 0.033, length: 0.035}, xyz: [0.0175, 0.0, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
          - {box: {size: [0.10, 0.082, 0.032]}, xyz: [0.085, 0.0, 0.0]}
      # thumb (on +y for the left hand)
      thumb_base:
        parent: base
        joint: {name: thumb_opposition, xyz: [0.045, 0.03, 0.0], axis: [1.0, 0.0, 0.0]}
        mass: 0.03
        shapes:
          - {box: {size: [0.03, 0.02, 0.024]}, xyz: [0.0, 0.01, 0.0]}
      thumb_phalanx1:
        parent: thumb_base
        joint: {name: thumb_flexion, xyz: [0.0, 0.02, 0.0], rpy: [0.0, 0.0, 1.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.03
        shapes: [{phalanx: {radius: 0.011, length: 0.048}}]
      thumb_phalanx2:
        parent: thumb_phalanx1
        joint: {name: thumb_distal, xyz: [0.048, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.02
        shapes: [{phalanx: {radius: 0.010, length: 0.038}}]
      index_phalanx1:
        parent: base
        joint: {name: index, xyz: [0.135, 0.028, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.035
        shapes: [{phalanx: {radius: 0.009, length: 0.050}}]
      index_phalanx2:
        parent: index_phalanx1
        joint: {name: index_distal, xyz: [0.050, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.025
        shapes: [{phalanx: {radius: 0.0085, length: 0.042}}]
      middle_phalanx1:
        parent: base
        joint: {name: middle, xyz: [0.135, 0.009, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.035
        shapes: [{phalanx: {radius: 0.009, length: 0.053}}]
      middle_phalanx2:
        parent: middle_phalanx1
        joint: {name: middle_distal, xyz: [0.053, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.025
        shapes: [{phalanx: {radius: 0.0085, length: 0.044}}]
      ring_phalanx1:
        parent: base
        joint: {name: ring_pinky, xyz: [0.135, -0.010, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.035
        shapes: [{phalanx: {radius: 0.009, length: 0.050}}]
      ring_phalanx2:
        parent: ring_phalanx1
        joint: {name: ring_distal, xyz: [0.050, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.025
        shapes: [{phalanx: {radius: 0.0085, length: 0.042}}]
      pinky_phalanx1:
        parent: base
        joint: {name: pinky_proximal, xyz: [0.13, -0.028, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.025
        shapes: [{phalanx: {radius: 0.008, length: 0.042}}]
      pinky_phalanx2:
        parent: pinky_phalanx1
        joint: {name: pinky_distal, xyz: [0.042, 0.0, 0.0], axis: [0.0, -1.0, 0.0]}
        mass: 0.018
        shapes: [{phalanx: {radius: 0.0075, length: 0.035}}]
