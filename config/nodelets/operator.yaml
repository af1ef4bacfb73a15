# Nodelet parameters of the operator station (private namespaces under /operator). The
# controllers' own parameters default to the paper's values in control/; tuning is
# dynamic_reconfigure (cfg/OperatorArm.cfg), whose start values can be set here under each arm.
# The station's 1 kHz threads (the plant's loop, each controller's robot-state and input thread,
# the publishing threads) set their own scheduling at start (nodelets/real_time_thread.h); roscpp's
# threads stay at SCHED_OTHER. Where the process may not (no CAP_SYS_NICE, no rtprio limit), they
# run at SCHED_OTHER and the log and diagnostics say what would permit it.
real_time:
  policy: fifo             # other | fifo | rr
  cpus: []                 # CPU affinity of those threads; empty: any CPU
  lock_memory: true        # mlockall once per process, where the lock is unlimited
  priority:                # 1..98, below the kernel's own threads at 99
    loop: 80               # the plant's loop (a hardware driver's control thread)
    # The threads that hand each message on share one priority below the loop's, so that none
    # preempts another mid-message (graded 79/78/77 they doubled the machine's context switches:
    # doc/performance.md, Context switches).
    transport: 79          # roscpp's poll thread: every TCP read and write of the process
    inputs: 79             # commands, F/T samples, feedback
    state: 79              # each controller's robot-state callback
    publisher: 79          # topics to the other station and telemetry
plant:
  station: operator
  sync: false              # the launch files set it from their sync arg (true: stepped over /clock)
  joint_state_rate: 100.0  # [Hz]
  overrun_resync: 0.01     # [s]
# The control law's keys (command_gain, the deadbands and bounds of Eq. (2) and (4),
# feedback_cutoff, diff_deadband_n, avatar_velocity_threshold, ...) come from the controller preset
# (config/controllers/*.yaml) and start the tuning (cfg/OperatorArm.cfg); a key set here for one arm
# wins over it.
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
