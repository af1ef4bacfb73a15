# Controller preset `tuned` (the default): the paper's laws with the additions that the simulated
# system needed to be stable and accurate, each named with its reason in
# config/controllers/additions.yaml and measured alone in the main job's ablation table
# (doc/results.md). Keys as in paper.yaml.
operator_arm:
  command_gain: 3.0
  command_force_deadband_n: 0.3
  command_torque_deadband_nm: 0.03
  max_command_force_n: 60.0
  max_command_torque_nm: 6.0
  avatar_alpha_scales_command: true
  feedback_gain: 1.0
  torque_feedback_scale: 0.3
  feedback_cutoff: 10.0
  max_feedback_force_n: 100.0
  max_feedback_torque_nm: 10.0
  diff_cutoff_hz: 2.0
  diff_deadband_n: 1.0
  avatar_velocity_threshold: 1.0
avatar_arm:
  velocity_feedforward: 1.0
  acceleration_feedforward: 1.0
  goal_extrapolation: true
  sensor_inertia_compensation: true
