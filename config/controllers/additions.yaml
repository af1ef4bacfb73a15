# What the `tuned` preset adds to the `paper` preset, one entry per addition: the keys it sets
# (tuned.yaml's values instead of paper.yaml's), where in the paper's law it acts, and why it
# exists. The main job's ablation (scripts/ablation.py) runs `tuned` with each addition removed
# alone (its keys at the paper's values) and reports what changes.
- name: command_gain
  law: "Eq. (2)"
  operator_arm: [command_gain]
  why: "gain 1 only halves the force needed to accelerate the arm; 3 quarters it, so the arm feels weightless rather than light"
- name: command_deadband
  law: "Eq. (2)"
  operator_arm: [command_force_deadband_n, command_torque_deadband_nm]
  why: "a residual bias of the tared sensor is not amplified into a drift of an arm nobody pushes"
- name: command_bounds
  law: "Eq. (2)"
  operator_arm: [max_command_force_n, max_command_torque_nm]
  why: "a blow on the handle or a sensor fault cannot command more than a firm push"
- name: avatar_alpha_on_command
  law: "Eq. (1), (8)"
  operator_arm: [avatar_alpha_scales_command]
  why: "near an avatar limit the assistance fades too; without it command_gain times the push outran tau_la (waving)"
- name: torque_feedback_scale
  law: "Eq. (4)"
  operator_arm: [torque_feedback_scale]
  why: "the displayed torque set the operator's wrist ringing at 25-28 Hz; at 1.0 the avatar's wrist met its velocity limit in the puzzle and the handshake"
- name: feedback_filter
  law: "Eq. (4)"
  operator_arm: [feedback_cutoff]
  why: "what the avatar hand holds swings with it; fed back unfiltered it rang the operator's wrist at 17.6 Hz while the vase was lifted"
- name: feedback_bounds
  law: "Eq. (4)"
  operator_arm: [max_feedback_force_n]
  why: "an impact on the avatar hand is displayed as a firm push, not as the blow"
- name: diff_deadband
  law: "Eq. (3)"
  operator_arm: [diff_deadband_n]
  why: "the arm's torque-based force estimate carries model errors of a few newtons, felt as a pull in free motion"
- name: avatar_velocity_threshold
  law: "Eq. (8)"
  operator_arm: [avatar_velocity_threshold]
  why: "the predicted avatar's velocity term brakes the operator earlier than the avatar needs"
- name: velocity_feedforward
  law: "Eq. (10)"
  avatar_arm: [velocity_feedforward]
  why: "the goal's twist fed forward removes the lag of a pure spring-damper behind a moving goal"
- name: acceleration_feedforward
  law: "Eq. (10)"
  avatar_arm: [acceleration_feedforward]
  why: "Lambda a_goal fed forward removes the remaining lag when the hand speeds up or slows down"
- name: goal_extrapolation
  law: "Eq. (10)"
  avatar_arm: [goal_extrapolation]
  why: "a late or lost command leaves the goal moving on and braking, not stopped dead"
- name: sensor_inertia_compensation
  law: "Eq. (4)"
  avatar_arm: [sensor_inertia_compensation]
  why: "the avatar hand's own inertial force, fed back, drove a 40 Hz oscillation of both arms with feed-forward on"
