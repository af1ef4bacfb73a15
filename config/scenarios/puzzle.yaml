# Puzzle: the right hand picks two puzzle pieces from the table one after the
# other and puts them down side by side.
# Poses of the operator's intended hand frame in operator/torso [m, rad]; the avatar
# follows the same poses in avatar/torso. Generated keyframes, edited by hand.
name: puzzle
description: "Puzzle: the right hand picks two puzzle pieces from the table one after the"
duration_s: 24.0000
interpolation: smooth
hands:
  right:
      - {t: 0.0, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 3.0000, position: [0.6000, -0.0500, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 4.0000, position: [0.6000, -0.0500, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 5.0000, position: [0.6000, -0.0500, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 6.0000, position: [0.6000, -0.0500, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 8.0000, position: [0.5000, -0.2000, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 9.0000, position: [0.5000, -0.2000, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 10.0000, position: [0.5000, -0.2000, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 11.0000, position: [0.5000, -0.2000, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 14.0000, position: [0.6000, 0.0400, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 15.0000, position: [0.6000, 0.0400, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 16.0000, position: [0.6000, 0.0400, -0.3000], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 17.0000, position: [0.6000, 0.0400, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 19.0000, position: [0.5000, -0.1200, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 20.0000, position: [0.5000, -0.1200, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.7000}
      - {t: 21.0000, position: [0.5000, -0.1200, -0.2900], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 22.0000, position: [0.5000, -0.1200, -0.2600], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 24.0000, position: [0.4000, -0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
      - {t: 0.0, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
      - {t: 24.0000, position: [0.4000, 0.2000, -0.2700], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
objects:  # avatar world, in avatar/torso (table top at z = -0.35)
  puzzle_0: {position: [0.6000, -0.0500, -0.3500], rpy: [0.0, 0.0, 0.0]}
  puzzle_1: {position: [0.6000, 0.0400, -0.3500], rpy: [0.0, 0.0, 0.5000]}
  puzzle_2: {position: [0.6200, 0.1400, -0.3500], rpy: [0.0, 0.0, 1.0000]}
