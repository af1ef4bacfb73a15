// Avatar arm controller, Eq. (9) (ROS-free):
//   tau_a = tau_cmd + tau_init + tau_na + tau_ca                                    Eq. (9)
//  - tau_cmd / tau_init: Cartesian impedance toward the 6-D goal (CartesianImpedance, Eq. (10)):
//    tau_cmd while following the operator's pose, tau_init while holding or fading in (the
//    paper's initialisation toward a pose derived from the current one). One of them is zero.
//  - tau_na: posture stiffness toward the elbow-out configuration (avatar.yaml home), projected
//    into the dynamically consistent null space of the hand.
//  - tau_ca: Coriolis and centrifugal torques C(q, qd) qd of the arm model.
// Gravity is not part of the output: the robot compensates it.
//
// States (AvatarArmState):
//  - kHolding: no fresh command (none accepted within command_timeout_s, or two publishers, or
//    the station stop is set, setStationStop()):
//    the goal is the hand pose captured when holding began.
//  - kFadingIn: a fresh command after holding: the goal moves from the held pose to the latest
//    command over fade_time_s (position linear, orientation slerp, PoseInterpolation); the
//    target of each tick is the latest command, so the operator may move during the fade. A
//    jump of the command (below) restarts the fade from the goal of the last tick.
//  - kFollowing: the goal is the latest command. A jump between consecutive commands above
//    jump_threshold_m or jump_threshold_rad starts a new fade from the current goal.
//  - kStopped: the robot reports a reflex. The output goes to zero (rate-limited), the stop is
//    counted by reason; after reflex_wait_s the output asks for recovery (request_recover, once
//    per recover_retry_s while the reflex lasts); when the robot runs again the controller holds
//    the pose it finds and fades in as after a command loss.
//
// Feed-forward: the commands' twist and acceleration, differentiated between consecutive
// commands over their stamps (the operator's sample times, so network jitter does not enter) and
// low-pass filtered, are fed forward with the hand's bias acceleration Jdot qd (from the
// Jacobians of two ticks), so the impedance does not lag a moving goal by D v / S. The filter's
// lag is compensated to first order (v_f + tau a_f, tau = 1 / (2 pi fc) of the twist's filter).
// While fading they are scaled by the fade's progress, while holding they are zero (but for what
// is left of a stopping goal's twist after a timeout, below). With
// velocity_feedforward and acceleration_feedforward at 0 the law is exactly Eq. (10).
//
// Between commands (network jitter, or a stream that stops) the goal goes on along the last
// command's twist: first coasting for extrapolation_coast_s (at the last acceleration, so a
// command that is merely late takes over without a change in the feed-forward), then
// brought to rest by a critically damped third-order system (a triple pole at -1 / T,
// T = extrapolation_time_constant_s, the jerk starting at zero): the goal's position, velocity
// and acceleration stay continuous and its jerk bounded, so a stream that stops brings the hand
// nearly to rest smoothly, about v0 (coast + 3 T) further, before the hold begins (what is left
// of its twist, 5 % with the defaults, then decays in the hold instead of vanishing). The next
// command replaces the extrapolation.
//
// Goal bounds (what a runaway goal meets; the operator's own motion passes them unaltered):
//  - a command outside the arm's workspace box (torso frame, from the station file) is clamped
//    onto the box, and counted;
//  - the goal of each tick while following passes the GoalLimiter (goal_limiter.h; the fade-in
//    is a bounded path of its own, and a jump restarts it): a goal that moves faster
//    than its speed bound (a step below the jump threshold, a stream of them, a re-targeting
//    publisher) is followed on a speed- and acceleration-bounded path, which is then what is fed
//    forward;
//  - the stiffness acts on a saturated pose error (max_position_error_m, max_orientation_error_rad).
//
// Output: clamped to the effort limits, changed by at most max_torque_step_nm per tick, never
// non-finite. A robot state that is not finite or not newer than the last one, a model refusal
// or a non-finite term holds the last output, decaying linearly to zero over
// fault_decay_time_s; it is counted, and the controller holds the pose it finds afterwards.
//
// Usage (the nodelet), threading:
//  - the robot's 1 kHz thread: out = update(state) once per robot state; send out.tau_nm; when
//    out.request_recover, have another thread call the robot's recover service; publish
//    feedback() (rate-gated, through a real-time publisher);
//  - the command subscriber thread (one producer): submitCommand() (wait-free hand-over into a
//    queue of kCommandQueue; update() takes every queued command at its start, in order, and
//    validates each, PoseCommandValidator: two commands that arrive within one robot tick, as
//    two free-running 1 kHz clocks make them, both enter the goal's derivative and jump check,
//    and the torque follows the newer; a full queue refuses the newest, counted);
//  - the F/T sensor subscriber thread (one producer): submitForceTorque() (wait-free);
//  - the reconfigure thread (one producer): setTuning() (validated there, applied smoothly with
//    tuning_time_constant_s in update());
//  - a diagnostics thread (one consumer): readDiagnostics() (wait-free).
// setForceTorqueCalibration(): before the first update(), or from the 1 kHz thread between two
// updates (it allocates nothing).
//
// Real time: update() allocates nothing, takes no lock, builds no string.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/cartesian_impedance.h"
#include "avatar_telemanip/control/feedback_validator.h"
#include "avatar_telemanip/control/fixed_name.h"
#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/control/goal_limiter.h"
#include "avatar_telemanip/control/local_clock.h"
#include "avatar_telemanip/control/low_pass_filter.h"
#include "avatar_telemanip/control/pose_command_validator.h"
#include "avatar_telemanip/control/pose_interpolation.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/control/reflex_recovery.h"
#include "avatar_telemanip/control/smooth_parameter.h"
#include "avatar_telemanip/control/spsc_queue.h"
#include "avatar_telemanip/control/torque_output_stage.h"
#include "avatar_telemanip/plant/arm_interface.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/butterworth_filter.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

// AvatarArmState (kHolding, kFadingIn, kFollowing, kStopped) is declared in feedback_validator.h,
// where the operator side reads it back.
const char* toString(AvatarArmState state);

// The robot's mode and the reason of a reflex stop are the robot contract's, as the simulated
// robot (plant::ArmInterface) reports them: plant::ArmMode, plant::ReflexReason.

/// Safety stops counted by kind, as the paper's Table 3: joint torque; joint velocity;
/// Cartesian force or torque; communication; anything else (joint position).
enum class SafetyStopKind : std::uint8_t { kTorque, kVelocity, kForce, kCommunication, kOther };
constexpr int kSafetyStopKindCount = 5;
SafetyStopKind safetyStopKind(plant::ReflexReason reason);
const char* toString(SafetyStopKind kind);

struct SafetyStopCounters {
  std::array<std::uint64_t, kSafetyStopKindCount> by_kind{};
  std::uint64_t count(SafetyStopKind kind) const { return by_kind[static_cast<std::size_t>(kind)]; }
  std::uint64_t total() const;
};

/// One raw sample of the wrist F/T sensor, in the sensor frame.
struct ForceTorqueSample {
  std::int64_t stamp_ns = 0;                     // [ns]
  Vector6d wrench_in_sensor = Vector6d::Zero();  // [N; Nm] raw: bias and mounted load included
};

/// What a person tunes while watching (dynamic_reconfigure). Applied smoothly.
///
/// The paper gives no gains ("empirically tuned to achieve some compliance while still closely
/// following"). These were chosen in the tests' plant with the Gaz et al. joint friction and a
/// 10 % inertia error, which the law does not compensate, on the acceptance motion (0.15 m,
/// up to 1 Hz, +-0.3 rad): the mean translation error falls as 1 / stiffness (500 N/m: 6.4 mm,
/// 1000: 3.2, 1500: 2.1, 2000: 1.5, 3000: 1.0); 2000 N/m is the most compliant stiffness (a
/// 10 N push moves the hand 5 mm) that keeps the error near half the 3 mm goal. The mean rotation
/// error with that friction is 32 mrad at 30 Nm/rad, 16 at 60, 9.6 at 100, 6.4 at 150, 4.7 at
/// 200: 150 Nm/rad (1 Nm turns the hand 7 mrad). A damping ratio of 1 (each axis critically
/// damped, no overshoot when the hand is let go) gave 1.53 mm, 0.7 gave 1.63 mm.
struct AvatarArmTuning {
  double translational_stiffness_n_per_m = 2000.0;  // [N/m]
  double rotational_stiffness_nm_per_rad = 150.0;   // [Nm/rad]
  double damping_ratio = 1.0;                       // [1]
  double nullspace_stiffness_nm_per_rad = 5.0;      // [Nm/rad]
  double command_timeout_s = 0.1;                   // [s] paper: 100 ms
  double fade_time_s = 3.0;                         // [s] paper: about 3 s
  double jump_threshold_m = 0.05;                   // [m]
  double jump_threshold_rad = 0.3;                  // [rad]

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

struct AvatarArmParameters {
  AvatarArmTuning tuning;
  PoseCommandValidatorParameters command;
  /// Pose of the arm base (link0, the model's base) in the torso frame of the commands.
  Eigen::Isometry3d pose_torso_base = Eigen::Isometry3d::Identity();
  /// Pose of the F/T sensor frame in the hand frame (to carry its wrench into the hand frame).
  Eigen::Isometry3d pose_hand_sensor = Eigen::Isometry3d::Identity();
  /// Posture the null space pulls toward (elbows out: the home configuration) [rad]; within the
  /// model's joint limits.
  Vector7d nullspace_posture_rad = Vector7d::Zero();
  double nullspace_damping_ratio = 1.0;   // [1] per joint, of K_n and the joint's inertia
  double velocity_feedforward = 1.0;      // [1] share of the goal twist fed forward, [0, 1]
  double acceleration_feedforward = 1.0;  // [1] share of Lambda a_goal fed forward, [0, 1]
  /// [Hz] low-pass of the commands' twist and of their acceleration. 30 / 20 Hz: when a third of
  /// the commands come 1-3 ticks late the torque changes by under 0.3 Nm per tick (50 / 50 Hz:
  /// 0.54), while the mean error on the ideal arm grows from 0.59 to 0.76 mm (tests' plant).
  double goal_velocity_cutoff_hz = 30.0;
  /// Commands implying a faster hand than this (the Panda's Cartesian limit is 1.7 m/s,
  /// 2.5 rad/s) are steps, not motion: they are not differentiated, nothing is fed forward from
  /// them [m/s], [0.1, 100]; [rad/s], [0.1, 1000].
  double max_command_speed_m_per_s = 3.0;
  double max_command_angular_speed_rad_per_s = 10.0;
  double goal_acceleration_cutoff_hz = 20.0;
  /// Speed and acceleration bounds of the goal (and of what is fed forward).
  GoalLimiterParameters goal_limits;
  /// The box the hand commands are clamped to, in the torso frame of the commands [m]; the
  /// station file's arms/<side>/workspace. The default box holds every pose a Panda reaches.
  Eigen::Vector3d workspace_min_m = Eigen::Vector3d::Constant(-2.0);
  Eigen::Vector3d workspace_max_m = Eigen::Vector3d::Constant(2.0);
  /// The largest pose error the stiffness acts on: with the default gains 100 N and 45 Nm, above
  /// what the tracking needs (errors of a few mm) and below the arm's effort limits, (0, 1] m,
  /// (0, pi] rad.
  double max_position_error_m = 0.05;
  double max_orientation_error_rad = 0.3;
  /// Between commands the goal moves on (the last command's motion, brought to a stop as below)
  /// instead of holding at the last command as plain Eq. (10) does.
  bool goal_extrapolation = true;
  /// [s] T of the goal's stop between commands: 15 ms slows a goal moving at 0.3 m/s to 16 mm/s
  /// (5 %) by the 100 ms timeout, 14 mm past the last command, the torque changing by under
  /// 0.75 Nm per tick while it brakes (tests' plant).
  double extrapolation_time_constant_s = 0.015;
  /// [s] before that stop begins, the goal coasts at the last acceleration: a command late by up
  /// to this much (network jitter) takes over without a change in the feed-forward.
  double extrapolation_coast_s = 0.005;
  /// Remove the end-effector's own inertial force (the calibrated mass times the hand's linear
  /// acceleration, smoothed by the sensor's own low-pass) from the sensor wrench that is fed
  /// back, as the weight is removed: the operator then feels what the hand touches, not the
  /// avatar hand's inertia, which closed through the operator arm drives an oscillation.
  bool sensor_inertia_compensation = true;
  /// [Hz] the F/T sensor's low-pass (second-order Butterworth; FtSensorParameters::cutoff_hz),
  /// (0, 0.5 / control_period_s).
  double sensor_filter_cutoff_hz = 15.0;
  double cartesian_mass_regularisation = 1e-6;  // added to diag(J M^-1 J^T), [0, 1e-2]
  double tuning_time_constant_s = 0.5;          // [s] first-order approach of retuned values
  double max_torque_step_nm = 1.0;     // [Nm] per tick (the robot's 1000 Nm/s is a last line)
  double effort_limit_fraction = 1.0;  // [1] output clamp as a share of the effort limits
  double reflex_wait_s = 1.0;          // [s] stopped before recovery is requested
  double recover_retry_s = 1.0;        // [s] between repeated requests while still stopped
  /// Contact stops (force and torque reflexes) within contact_stop_window_s after which the arm
  /// is not recovered automatically but stays stopped until releaseRecovery() (a person's
  /// explicit recover), [0, 16]; 0: never automatically after a contact stop.
  int max_contact_stops = 3;
  double contact_stop_window_s = 60.0;  // [s], (0, 3600]
  double engage_time_s = 1.0;          // [s] ramp of the posture term after start / recovery
  double fault_decay_time_s = 0.5;     // [s] a held output decays to zero over this
  double control_period_s = kControlPeriodS;  // [s] nominal tick

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

enum class AvatarArmStatus : std::uint8_t {
  kOk,
  kInvalidRobotState,  // non-finite, unknown mode or reason, or not newer than the last state
  kModelRefused,       // the model refused the joint state
  kNonFiniteTerm,      // a term of the law was not finite
};
const char* toString(AvatarArmStatus status);

/// The answer to one robot state.
struct AvatarArmOutput {
  Vector7d tau_nm = Vector7d::Zero();  // [Nm] for this tick, gravity excluded
  /// Set on the tick the controller asks the nodelet to call the robot's recover service.
  bool request_recover = false;
  AvatarArmStatus status = AvatarArmStatus::kOk;
  AvatarArmState state = AvatarArmState::kHolding;
  // Terms of Eq. (9) before the clamp and the rate limit [Nm].
  Vector7d tau_cmd_nm = Vector7d::Zero();
  Vector7d tau_init_nm = Vector7d::Zero();
  Vector7d tau_na_nm = Vector7d::Zero();
  Vector7d tau_ca_nm = Vector7d::Zero();
  Vector6d pose_error = Vector6d::Zero();  // [m; rad] hand minus goal, base frame
  Eigen::Vector3d goal_position_in_base_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond goal_orientation_in_base = Eigen::Quaterniond::Identity();
  double fade_progress = 1.0;  // [1]
};

/// Feedback for the operator station (1 kHz), the common hand frame.
struct AvatarArmFeedback {
  std::int64_t stamp_ns = 0;  // [ns] the robot state it belongs to
  /// Wrist F/T wrench, bias and mounted load removed (calibration), in the hand frame about its
  /// origin [N; Nm]; zero until the first valid sample.
  Vector6d sensor_wrench_in_hand = Vector6d::Zero();
  bool sensor_wrench_valid = false;
  std::int64_t sensor_stamp_ns = 0;                     // [ns] of that sample
  Vector6d external_wrench_in_hand = Vector6d::Zero();  // the robot's estimate [N; Nm]
  Vector7d q_rad = Vector7d::Zero();                    // [rad]
  Eigen::Vector3d hand_position_in_torso_m = Eigen::Vector3d::Zero();  // measured [m]
  Eigen::Quaterniond hand_orientation_in_torso = Eigen::Quaterniond::Identity();
  AvatarArmState state = AvatarArmState::kHolding;
  bool has_applied_command = false;
  std::int64_t last_command_stamp_ns = 0;  // [ns] the command the goal came from
  std::uint64_t last_command_sequence = 0;
  SafetyStopCounters safety_stops;
  plant::ReflexReason last_stop_reason = plant::ReflexReason::kNone;
};

/// Counters and state for diagnostics (handed to a slower thread each tick).
struct AvatarArmDiagnostics {
  AvatarArmState state = AvatarArmState::kHolding;
  AvatarArmStatus last_status = AvatarArmStatus::kOk;
  CommandCounters commands;
  CommandStatus last_rejection = CommandStatus::kAccepted;
  bool publisher_conflict = false;
  FixedName active_publisher;
  FixedName other_publisher;
  SafetyStopCounters safety_stops;
  plant::ReflexReason last_stop_reason = plant::ReflexReason::kNone;
  std::uint64_t ticks = 0;
  std::uint64_t invalid_robot_states = 0;
  std::uint64_t model_refusals = 0;
  std::uint64_t non_finite_terms = 0;
  std::uint64_t command_timeouts = 0;  // following/fading -> holding for lack of commands
  std::uint64_t fades_started = 0;
  std::uint64_t goal_jumps = 0;  // fades started by a jump while following
  std::uint64_t clock_steps = 0;           // the clock found stepped back behind the commands
  std::uint64_t state_clock_steps = 0;     // robot-state stamps found stepped (LocalClock)
  std::uint64_t hand_overs = 0;            // explicit hand-overs of the command stream
  bool station_stopped = false;            // the station stop holds the arm
  std::uint64_t commands_clamped = 0;      // commands outside the workspace box
  std::uint64_t commands_superseded = 0;   // taken with a newer one in the same tick
  /// Commands stamped less than a control period after the one before (differentiated over one
  /// period).
  std::uint64_t command_stamps_too_close = 0;
  std::uint64_t commands_overflowed = 0;   // refused by a full queue (ticks stalled)
  bool last_command_clamped = false;       // the latest accepted command was
  std::uint64_t goal_limited_ticks = 0;    // ticks the goal limiter held the goal back
  std::uint64_t goal_limit_episodes = 0;   // times it began to
  std::uint64_t error_saturated_ticks = 0; // ticks the pose error was saturated
  std::uint64_t recover_requests = 0;
  bool recovery_capped = false;  // contact stops reached max_contact_stops: stopped until released
  std::uint64_t tunings_applied = 0;
  std::uint64_t sensor_samples_rejected = 0;
  std::uint64_t torque_rate_limited_ticks = 0;  // ticks where the step limit cut the output
  int model_queries_per_tick = 0;  // ArmModel calls of the last tick (setState included)
  AvatarArmTuning tuning_applied;  // the smoothed values in use
  AvatarArmTuning tuning_target;
};

class AvatarArmController {
 public:
  /// model: the avatar arm, 7 joints, base link0 -> hand frame; cloned. Throws
  /// std::invalid_argument for bad parameters or a model of the wrong size.
  AvatarArmController(const plant::ArmModel& model, const AvatarArmParameters& parameters);
  ~AvatarArmController();
  AvatarArmController(const AvatarArmController&) = delete;
  AvatarArmController& operator=(const AvatarArmController&) = delete;

  /// The wrist sensor's calibration (bias and mounted load), before the first update() or from
  /// the 1 kHz thread between updates. Without it the raw wrench is only carried into the hand
  /// frame.
  void setForceTorqueCalibration(const FtCalibrationResult& calibration);

  /// 1 kHz thread, once per robot state.
  const AvatarArmOutput& update(const plant::RobotState& state);

  static constexpr std::size_t kCommandQueue = 32;  // commands queued between two ticks at most

  /// Command subscriber thread (one producer). Wait-free; false (counted in the diagnostics'
  /// commands_overflowed) when kCommandQueue commands wait already (the robot's ticks stalled).
  bool submitCommand(const PoseCommand& command) {
    if (command_queue_.push(command))
      return true;
    commands_overflowed_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  /// F/T subscriber thread (one producer). Wait-free.
  void submitForceTorque(const ForceTorqueSample& sample) { sensor_buffer_.write(sample); }
  /// Reconfigure thread (one producer): validates (throws std::invalid_argument naming the
  /// parameter; nothing is taken) and hands the tuning to the loop, which approaches it with
  /// the tuning time constant. Not for the 1 kHz thread (may throw).
  void setTuning(const AvatarArmTuning& tuning);
  /// A person's explicit recover (any thread; taken at the next update()): after
  /// max_contact_stops contact stops the arm is recovered again.
  void releaseRecovery() { release_requested_.store(true, std::memory_order_release); }
  /// A person's explicit hand-over of the command stream (any thread; taken at the next
  /// update()): the next publisher seen commands the arm. Silence hands nothing over.
  void handOverCommand() { hand_over_requested_.store(true, std::memory_order_release); }
  /// The station stop (any thread): while set the arm holds where it is, whatever commands
  /// come; once cleared, fresh commands fade in again.
  void setStationStop(bool stop) { station_stop_.store(stop, std::memory_order_release); }
  /// Diagnostics thread (one consumer): the latest snapshot, when new. Wait-free.
  bool readDiagnostics(AvatarArmDiagnostics& diagnostics) {
    return diagnostics_buffer_.read(diagnostics);
  }

  // Read from the 1 kHz thread (or after update() returned, in a test).
  const AvatarArmOutput& output() const { return out_; }
  const AvatarArmFeedback& feedback() const { return feedback_; }
  const AvatarArmDiagnostics& diagnostics() const { return diagnostics_; }
  AvatarArmState state() const { return state_; }
  const AvatarArmParameters& parameters() const { return parameters_; }
  const plant::ArmModel& model() const { return *model_; }
  /// Gains in use this tick (smoothed toward the tuning target).
  const CartesianImpedanceGains& gains() const { return gains_; }

 private:
  bool validState(const plant::RobotState& state) const;
  void applyTuningStep();
  /// Every queued command, in order (takeOneCommand() each).
  void takeCommands(std::int64_t now_ns, std::int64_t local_ns);
  /// command_scratch_; whether it was accepted.
  bool takeOneCommand(std::int64_t now_ns, std::int64_t local_ns);
  void takeSensorSample();
  void enterHolding(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& orientation);
  void enterFade(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& orientation);
  void updateGoal(std::int64_t local_ns, double dt_s);
  /// Fading in or following: a stale command (or a conflict) holds, a jump fades in again from
  /// the last tick's goal; true when either happened.
  bool leaveForStaleOrJump(bool fresh, bool conflict);
  void differentiateCommand(const Eigen::Vector3d& position_m,
                            const Eigen::Quaterniond& orientation,
                            std::int64_t stamp_ns);
  void resetCommandDerivatives();
  void extrapolateCommand(double dt_s);
  void fillFeedForward(double dt_s);
  void holdDecaying(AvatarArmStatus status);
  void finish(const Vector7d& target_nm);
  void publish(const Vector7d& tau_nm);
  void fillFeedback(const plant::RobotState& state);
  void publishDiagnostics();

  AvatarArmParameters parameters_;
  std::unique_ptr<plant::ArmModel> model_;
  Eigen::Isometry3d pose_base_torso_;
  Vector7d effort_limit_nm_ = Vector7d::Zero();
  std::optional<FtCalibrationResult> calibration_;

  PoseCommandValidator validator_;
  CartesianImpedance impedance_;
  PoseInterpolation fade_;
  GoalLimiter limiter_;
  bool limited_ = false;  // the limiter held the goal back on the last tick

  SpscQueue<PoseCommand, kCommandQueue> command_queue_;
  std::atomic<std::uint64_t> commands_overflowed_{0};
  RealtimeBuffer<ForceTorqueSample> sensor_buffer_;
  RealtimeBuffer<AvatarArmTuning> tuning_buffer_;
  RealtimeBuffer<AvatarArmDiagnostics> diagnostics_buffer_;

  // Loop state.
  AvatarArmState state_ = AvatarArmState::kHolding;
  bool started_ = false;
  std::int64_t last_local_ns_ = 0;     // local_clock_'s time of the last state
  LocalClock local_clock_;
  SmoothParameter<8> tuning_;  // AvatarArmTuning's fields, in declaration order
  CartesianImpedanceGains gains_;
  double engagement_ = 0.0;  // [1] posture term ramp

  // Latest accepted command, in the base frame.
  bool has_command_ = false;
  PoseCommand command_scratch_;
  Eigen::Vector3d command_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond command_orientation_ = Eigen::Quaterniond::Identity();
  std::int64_t command_stamp_ns_ = 0;
  std::uint64_t command_sequence_ = 0;
  std::int64_t command_arrival_ns_ = 0;  // local_clock_'s time the command was accepted
  bool command_jumped_ = false;          // this tick's command jumped from the previous one
  bool command_new_ = false;             // a command was accepted this tick
  // The command carried on between commands (base frame), and the target of the tick.
  bool extrapolating_ = false;
  Eigen::Vector3d extrapolated_offset_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond extrapolated_rotation_ = Eigen::Quaterniond::Identity();
  Vector6d extrapolated_twist_ = Vector6d::Zero();
  Vector6d extrapolated_acceleration_ = Vector6d::Zero();
  Vector6d extrapolated_jerk_ = Vector6d::Zero();
  double extrapolated_for_s_ = 0.0;  // [s] since the last command
  Eigen::Vector3d target_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond target_orientation_ = Eigen::Quaterniond::Identity();
  bool force_hold_ = false;  // a publisher conflict this tick

  // Goal of the impedance, base frame.
  Eigen::Vector3d goal_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond goal_orientation_ = Eigen::Quaterniond::Identity();
  // The commands' filtered twist and acceleration (base frame), and the feed-forward share.
  LowPassFilter<6> command_twist_filter_;
  LowPassFilter<6> command_acceleration_filter_;
  double derivative_lag_s_ = 0.0;        // [s] 1 / (2 pi fc)
  double feedforward_scale_ = 0.0;       // [1] 1 following, s fading, 0 otherwise
  double hold_feedforward_scale_ = 0.0;  // [1] the scale when a timeout began the hold
  // The hand's linear acceleration (base frame) from its velocity, through the sensor's filter.
  Eigen::Vector3d previous_hand_velocity_m_per_s_ = Eigen::Vector3d::Zero();
  bool has_previous_hand_velocity_ = false;
  plant::ButterworthFilter<3> hand_acceleration_filter_;
  // The hand's bias acceleration from two Jacobians.
  Jacobian6x7 previous_jacobian_ = Jacobian6x7::Zero();
  bool has_previous_jacobian_ = false;

  // Stopped (reflex): when to ask for recovery.
  ReflexRecovery recovery_;
  std::atomic<bool> release_requested_{false};
  std::atomic<bool> hand_over_requested_{false};
  std::atomic<bool> station_stop_{false};
  // Clamp, step limit, non-finite guard and the decaying hold of faults.
  std::optional<TorqueOutputStage> output_stage_;

  // Model quantities of the tick.
  Eigen::Isometry3d pose_base_hand_ = Eigen::Isometry3d::Identity();
  CartesianImpedanceInput law_input_;
  Vector7d coriolis_nm_ = Vector7d::Zero();

  AvatarArmOutput out_;
  AvatarArmFeedback feedback_;
  AvatarArmDiagnostics diagnostics_;
  // Latest F/T sample, corrected when taken.
  ForceTorqueSample sensor_scratch_;
  bool sensor_pending_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
