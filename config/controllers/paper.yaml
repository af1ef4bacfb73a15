# Controller preset `paper`: the arm controllers' laws with the paper's equations and constants,
# nothing added (config/controllers/additions.yaml lists what `tuned` adds). Where the paper gives
# no value, the value taken and why is said at the key. Both presets share everything that is
# not a term of the law: the oscillation observer at the paper's settings (bin 3, clamps
# 163 / 500, 0.8 s / 1.7 s), the limit thresholds t_p 10 deg and t_v 40 deg/s of the operator's
# joints, the avatar's stiffness, the command timeout and fade, and the safety layers at the
# station boundary (command validation, goal limits, torque bounds, reflex recovery).
# Read by station::loadOperatorArmLawParameters and station::loadAvatarArmStationParameters.
operator_arm:
  # Eq. (2): tau_cmd = J^T F.
  command_gain: 1.0
  command_force_deadband_n: 0.0
  command_torque_deadband_nm: 0.0
  # No bound in the paper: the HEX-E sensor's range (200 N, 10 Nm) is the wrench there can be.
  max_command_force_n: 200.0
  max_command_torque_nm: 10.0
  avatar_alpha_scales_command: false   # Eq. (1): alpha is the operator's own Eq. (7)
  # Eq. (3), (4): tau_f = J^T W_sensor + J^T [f_diff; 0], the wrench as measured (the sensor's
  # own 15 Hz low-pass is in the simulated sensor).
  feedback_gain: 1.0
  torque_feedback_scale: 1.0
  feedback_cutoff: 0.0                 # [Hz] 0: displayed unfiltered
  max_feedback_force_n: 200.0          # the sensor's range, as above
  max_feedback_torque_nm: 10.0
  # f_diff = lowpass(f_panda) - lowpass(f_sensor): the paper gives no cut-off; 2 Hz, the one of
  # `tuned`, so that only its deadband differs.
  diff_cutoff_hz: 2.0
  diff_deadband_n: 0.0
  # Eq. (8): the predicted avatar's t_v is the paper's 40 deg/s, as for every joint.
  avatar_velocity_threshold: 0.6981317007977318
avatar_arm:
  # Eq. (10): tau_cmd = J^T (-S dp - D J qd), the goal held at the last command between commands.
  velocity_feedforward: 0.0
  acceleration_feedforward: 0.0
  goal_extrapolation: false
  # The fed-back sensor wrench is corrected for bias and the mounted load's weight only.
  sensor_inertia_compensation: false
