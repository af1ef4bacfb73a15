# Nodelet parameters of the avatar station (private namespaces under /avatar). The controllers'
# own parameters default to the paper's values in control/; tuning is dynamic_reconfigure
# (cfg/AvatarArm.cfg), whose start values can be set here under each arm.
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
  station: avatar
  sync: false              # the launch files set it from their sync arg (true: stepped over /clock)
  joint_state_rate: 100.0  # [Hz] joint_states for robot_state_publisher and rviz
  overrun_resync: 0.01     # [s] a loop further behind than this drops the backlog
# The control law's keys (velocity_feedforward, acceleration_feedforward, goal_extrapolation,
# sensor_inertia_compensation) come from the controller preset (config/controllers/*.yaml); a key
# set here for one arm wins over it.
left_arm:
  side: left
  ft_tare_samples: 100     # [samples] at 500 Hz: 0.2 s of standing still at start-up
  # [s] a hand pose command stamped longer ago than this is refused: after a link outage the
  # link delivers what it buffered, where the operator's hand was (the fade-in starts from the
  # first fresh command instead)
  max_command_age_s: 0.25
right_arm:
  side: right
  ft_tare_samples: 100
  max_command_age_s: 0.25
# Hand controllers (control::AvatarHandController); the hand (svh | sih) is the station file's
# arms/<side>/end_effector.
left_hand:
  side: left
  comm_timeout_s: 0.1            # [s] no fresh glove sample -> hold where the hand is, brakes off
  max_sample_age_s: 0.05         # [s] older glove samples are rejected as stale
  future_stamp_tolerance_s: 0.01  # [s] clock offset accepted between the stations
  # Per finger (thumb, index, middle, ring, pinky): glove brake on above, off below [A].
  brake_on_current_a: [0.3, 0.3, 0.3, 0.3, 0.3]
  brake_off_current_a: [0.15, 0.15, 0.15, 0.15, 0.15]
right_hand:
  side: right
  comm_timeout_s: 0.1
  max_sample_age_s: 0.05
  future_stamp_tolerance_s: 0.01
  brake_on_current_a: [0.3, 0.3, 0.3, 0.3, 0.3]
  brake_off_current_a: [0.15, 0.15, 0.15, 0.15, 0.15]
