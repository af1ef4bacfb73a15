# Avatar -> operator, 1 kHz, per arm, everything in the common hand frame.
Header header
uint64 session                             # drawn at the avatar arm station's start (nonzero)
geometry_msgs/Wrench wrench_sensor_hand    # F/T sensor, bias- and load-corrected [N, Nm]
geometry_msgs/Wrench wrench_estimate_hand  # the arm's own external-wrench estimate [N, Nm]
bool sensor_stale                          # the F/T sample is too old or invalid: feel nothing
float64 sensor_age                         # [s] age of the F/T sample behind wrench_sensor_hand
float64[7] q                               # avatar joint positions [rad]
uint8 state                                # STATE_*
uint8 stop_reason                          # ArmState.REFLEX_* of the last safety stop
time last_command_stamp                    # stamp of the last applied HandPoseCommand
uint64 last_command_seq
uint8 STATE_HOLDING = 0
uint8 STATE_FADING_IN = 1
uint8 STATE_FOLLOWING = 2
uint8 STATE_STOPPED = 3
