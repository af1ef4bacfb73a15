# Nodelet parameters of the operator station (private namespaces under /operator). The
# controllers' own parameters default to the paper's values in control/; tuning is
# dynamic_reconfigure (cfg/OperatorArm.cfg), whose start values can be set here under each arm.
plant:
  station: operator
  sync: false              # the launch files set it from their sync arg (true: stepped over /clock)
  joint_state_rate: 100.0  # [Hz]
  overrun_resync: 0.01     # [s]
left_arm:
  side: left
  avatar_ns: /avatar       # where the avatar station's topics are
  ft_tare_samples: 100     # [samples] at 500 Hz: 0.2 s
  telemetry_rate: 100.0    # [Hz] beta, v, bin amplitudes
right_arm:
  side: right
  avatar_ns: /avatar
  ft_tare_samples: 100
  telemetry_rate: 100.0
# Hand (glove) side: readings to the avatar, its brake states to the glove.
left_hand:
  side: left
  avatar_ns: /avatar
  brake_timeout_s: 0.1   # [s] no fresh brake state -> all glove brakes released
  brake_max_age_s: 0.1   # [s] older brake states are ignored
right_hand:
  side: right
  avatar_ns: /avatar
  brake_timeout_s: 0.1
  brake_max_age_s: 0.1
