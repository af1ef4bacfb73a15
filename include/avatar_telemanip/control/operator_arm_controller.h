// Operator arm torque controller, Eq. (1) (ROS-free):
//   tau_o = alpha * tau_cmd + beta * tau_f + tau_lo + tau_la + tau_no + tau_co       // Eq. (1)
//  - tau_cmd = J^T F (Eq. (2)): the operator's wrench on the hand, measured by the wrist F/T
//    sensor, moves the arm along (a gain, a deadband), so the arm feels light; alpha (Eq. (7))
//    fades it per joint near the operator's joint limits.
//  - tau_f (Eq. (3), (4), ForceFeedback): the avatar's hand wrench displayed to the operator,
//    scaled by beta from the OscillationObserver on the displayed force, faded out while the
//    feedback is missing or switched off.
//  - tau_lo (Eq. (5), (6), LimitAvoidance): operator joint position and velocity limits.
//  - tau_la (Eq. (8), PredictiveAvatarModel): the avatar's limits, predicted.
//  - tau_no: joint stiffness and damping toward a convenient arm pose, projected into the null
//    space of the hand: tau_no = (I - J^T (J^T)^+) (K_n (q_n - q) - D_n qd).
//  - tau_co: Coriolis and centrifugal torques C(q, qd) qd of the operator arm model.
// Gravity is not part of the output: the robot compensates it.
//
// Usage (a nodelet):
//  - once per robot state, in the robot's 1 kHz thread: out = update(state); send out.tau_nm to
//    the robot, out.pose_command to the avatar (when out.pose_command_valid), and hand
//    out.telemetry to a publishing thread;
//  - from the thread that receives avatar feedback: submitFeedback() (lock-free latest-value
//    hand-over; update() takes the newest sample at its start);
//  - from the reconfigure thread: submitTuning() (validated there, applied smoothly in update());
//  - setForceFeedbackEnabled() from any thread.
//
// Wrench conventions (all in the hand frame, about its origin, rows [force; torque]):
//  - state.ft_wrench_in_hand: the wrench the operator's hand exerts on the arm's hand frame
//    (bias- and load-corrected, see ft_calibration.h); pushing the hand along +x gives +x.
//  - feedback wrenches: the wrench the environment exerts on the avatar hand.
//
// Faults: every input is checked. A bad robot state (wrong mode, non-finite, out of order) or a
// non-finite term holds the last safe torque decaying linearly to zero over fault_decay_time_s
// and is counted; bad feedback is refused and counted (the last good sample stays until the
// timeout). The output is bounded by the effort limits and rate-limited, and never non-finite.
//
// Real time: update() allocates nothing, takes no lock and builds no string.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/feedback_validator.h"
#include "avatar_telemanip/control/force_feedback.h"
#include "avatar_telemanip/control/limit_avoidance.h"
#include "avatar_telemanip/control/local_clock.h"
#include "avatar_telemanip/control/oscillation_observer.h"
#include "avatar_telemanip/control/pose_command_validator.h"
#include "avatar_telemanip/control/predictive_avatar_model.h"
#include "avatar_telemanip/control/rate_limiter.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/control/reflex_recovery.h"
#include "avatar_telemanip/control/smooth_parameter.h"
#include "avatar_telemanip/control/torque_output_stage.h"
#include "avatar_telemanip/plant/arm_interface.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

/// The values a person tunes while watching (dynamic_reconfigure). update() moves the applied
/// values toward these with a first-order filter (OperatorArmControllerParams::
/// tuning_time_constant_s); the DFT bin, the observer's fall and rise times and the display
/// filter's cut-off take effect at once (a cut-off passing through every value between two
/// settings would sweep the filter's lag with it). Defaults: the paper's values, but the predicted avatar's
/// t_v (1.0 rad/s, see avatarLimitDefaults in predictive_avatar_model.h).
struct OperatorArmTuning {
  double command_gain = 3.0;           // tau_cmd gain [-], [0, 10]
  double feedback_gain = 1.0;          // tau_f gain [-], [0, 10]
  double torque_feedback_scale = 0.3;  // on the displayed torque (ForceFeedbackParams) [-], [0, 1]
  /// Low-pass of the displayed sensor wrench (ForceFeedbackParams::sensor_cutoff_hz) [Hz], 0
  /// (none) or (0, 0.5 / control period); applied at once, as the observer's bin.
  double feedback_cutoff_hz = 10.0;
  double operator_position_threshold_rad = 0.17453292519943295;       // t_p [rad], (0, 0.5]
  double operator_velocity_threshold_rad_per_s = 0.6981317007977318;  // t_v [rad/s], (0, 2]
  double operator_limit_gain_scale = 1.0;  // on the configured gamma_p, gamma_v [-], [0, 10]
  double avatar_position_threshold_rad = 0.17453292519943295;  // [rad], (0, 0.5]
  double avatar_velocity_threshold_rad_per_s = 1.0;            // [rad/s], (0, 2]
  double avatar_limit_gain_scale = 1.0;                        // [-], [0, 10]
  double observer_amplitude_min = 163.0;                       // [DFT units], >= 0 and < max
  double observer_amplitude_max = 500.0;                       // [DFT units], <= 1e6
  double observer_fall_time_s = 0.8;                           // [s], (0, 60]
  double observer_rise_time_s = 1.7;                           // [s], (0, 60]
  int observer_bin = 3;                                        // [1, dft_size / 2 - 1]
  double null_space_stiffness_nm_per_rad = 2.0;                // [Nm/rad], [0, 50]

  /// Throws std::invalid_argument naming the field and its allowed range (dft_size: the
  /// observer's, for the bin).
  void validate(int dft_size = 512) const;
};

struct OperatorArmControllerParams {
  /// tau_cmd = command_gain J^T F [-], [0, 10]. Eq. (2) has gain 1, which only halves the force a
  /// person needs to accelerate the arm (the arm adds as much as the person pushes); 3 quarters
  /// it, which is what makes the arm feel weightless rather than light.
  double command_gain = 3.0;
  /// Deadbands on the measured force and torque magnitudes (magnitudes reduced by them, so the
  /// term stays continuous) [N], [Nm], >= 0; bounds on the wrench used [N], [Nm], > 0.
  double command_force_deadband_n = 0.3;
  double command_torque_deadband_nm = 0.03;
  double max_command_force_n = 60.0;
  double max_command_torque_nm = 6.0;

  ForceFeedbackParams force_feedback;    // feedback_gain: tuned
  OscillationObserverParams observer;    // clamps, times, bin: tuned
  LimitAvoidanceParams operator_limits;  // thresholds: tuned; gains: scaled by the tuning
  PredictiveAvatarModelParams avatar_model;
  FeedbackValidatorParams feedback_validator;
  bool avatar_limit_avoidance_enabled = true;
  /// The predicted avatar's alpha (Eq. (7) on its predicted joints, the smallest over the
  /// joints) also fades tau_cmd, as the operator's own alpha does: near an avatar limit the
  /// operator arm stops assisting the motion toward it, and the person feels the arm's own
  /// inertia on top of tau_la. Without it the assistance (command_gain times the person's push)
  /// grew as the person pushed against tau_la, and outran it (the waving scenario).
  bool avatar_alpha_scales_command = true;
  /// The velocity part of the avatar prediction counts only while the avatar follows the
  /// commands: when it reports another state (stopped, holding, fading in) or its feedback is
  /// stale, the share of that part falls to 0 over avatar_velocity_share_fall_s, and rises back
  /// over avatar_velocity_share_rise_s once it follows again [s], (0, 10]. A stopped arm does
  /// not move, and the IK seeded from its joints moved the predicted elbow 2-3 times faster
  /// than the hand needed: the velocity barrier then kicked the operator's wrist past its own
  /// velocity limit.
  double avatar_velocity_share_fall_s = 0.05;
  double avatar_velocity_share_rise_s = 0.5;

  /// tau_no: convenient pose [rad], stiffness [Nm/rad] (tuned), [0, 50], damping [Nm s/rad],
  /// [0, 20].
  Vector7d null_space_q_rad = (Vector7d() << 0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.0).finished();
  double null_space_stiffness_nm_per_rad = 2.0;
  double null_space_damping_nm_s_per_rad = 0.5;
  /// The sensor hold (OperatorRobotState::ft_share): per joint stiffness [Nm/rad], [0, 200], and
  /// damping [Nm s/rad], [0, 20]. 50 Nm/rad: a 10 N push at the hand (about 5 Nm at the
  /// shoulder) moves the arm by about 0.1 rad.
  double sensor_hold_stiffness_nm_per_rad = 50.0;
  double sensor_hold_damping_nm_s_per_rad = 2.0;
  /// Damping of the pseudo-inverse in the null-space projector [-], (0, 1].
  double null_space_projector_damping = 0.02;
  bool coriolis_enabled = true;

  /// Feedback older than this fades out (force feedback only) [s], (0, 10]; fade time [s],
  /// (0, 10].
  double feedback_timeout_s = 0.1;
  double feedback_fade_time_s = 0.5;
  /// Output rate bound [Nm/s], > 0 (the effort limits come from the operator model).
  double torque_rate_limit_nm_per_s = 1000.0;
  /// On a fault the last safe torque decays linearly to zero over this [s], (0, 10].
  double fault_decay_time_s = 0.1;
  /// A reflex stop of the operator arm: after this long braked, the output asks for the robot's
  /// recovery (request_recover), then again every recover_retry_s while it lasts [s], (0, 60].
  /// The operator's hand stays in the glove, so the arm resumes weightless where it stopped.
  double reflex_wait_s = 1.0;
  double recover_retry_s = 1.0;
  /// After a reflex stop the operator's command (alpha * tau_cmd) fades back in over this [s],
  /// (0, 10]: the person kept pushing while the arm stood braked, and that force applied at once
  /// would throw the light wrist joints past their velocity limit again.
  double resume_time_s = 0.5;
  /// Time constant with which tuning changes are applied [s], [0, 10].
  double tuning_time_constant_s = 0.3;
  double period_s = kControlPeriodS;    // [s], > 0
  std::string pose_frame_id = "torso";  // frame_id of the pose commands

  /// The tuning these parameters start with.
  OperatorArmTuning initialTuning() const;
  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/// The robot's state for one tick (the robot contract) and the operator's wrench on the hand.
struct OperatorRobotState : plant::RobotState {
  Vector6d ft_wrench_in_hand = Vector6d::Zero();  // operator wrench on the hand [N, Nm]
  /// [0, 1] how much of the sensor is in ft_wrench_in_hand (the station fades it out when the
  /// sensor is stale). Below 1 the arm is held, with (1 - ft_share) of the sensor hold's joint
  /// impedance, toward its pose when the share first fell: without the wrench the operator cannot
  /// move it, and the arm neither floats off nor goes limp.
  double ft_share = 1.0;
};

enum class OperatorControllerStatus : std::uint8_t {
  kOk,
  kRobotNotMoving,  // ready or reflex: zero torque, terms reset
  kBadState,        // state refused: decaying hold
  kNonFiniteTerm,   // a term was not finite: decaying hold
};
const char* toString(OperatorControllerStatus status);

struct OperatorArmTelemetry {
  // Oscillation observer.
  Eigen::Vector3d bin_amplitudes = Eigen::Vector3d::Zero();  // per force axis [DFT units]
  double amplitude_norm = 0.0;
  double v = 0.0;
  double beta = 1.0;
  Eigen::Vector3d observer_input_n = Eigen::Vector3d::Zero();  // force the observer was given [N]
  double feedback_fade = 0.0;   // [0, 1]: applied share of the force feedback
  double feedback_age_s = 0.0;  // since the last accepted sample [s] (inf before the first)
  bool feedback_fresh = false;
  bool force_feedback_enabled = true;
  // Per-joint scalars of Eq. (7): operator, and the predicted avatar's.
  Vector7d alpha = Vector7d::Ones();
  Vector7d alpha_avatar = Vector7d::Ones();
  double alpha_avatar_command = 1.0;   // the share of tau_cmd the avatar prediction leaves
  double avatar_velocity_share = 0.0;  // [0, 1], see avatar_velocity_share_fall_s
  // Terms of Eq. (1) as applied [Nm] (tau_cmd with alpha, tau_f with beta and fade).
  Vector7d tau_cmd_nm = Vector7d::Zero();
  Vector7d tau_f_nm = Vector7d::Zero();
  Vector7d tau_sensor_nm = Vector7d::Zero();  // parts of tau_f, before beta and fade
  Vector7d tau_diff_nm = Vector7d::Zero();
  Vector7d tau_lo_nm = Vector7d::Zero();
  Vector7d tau_la_nm = Vector7d::Zero();
  Vector7d tau_no_nm = Vector7d::Zero();
  Vector7d tau_co_nm = Vector7d::Zero();
  Vector7d tau_hold_nm = Vector7d::Zero();  // the sensor hold (ft_share below 1)
  Vector7d tau_sum_nm = Vector7d::Zero();  // before bounds and rate limit
  Eigen::Vector3d f_diff_n = Eigen::Vector3d::Zero();
  // Predicted avatar arm.
  Vector7d q_avatar_predicted_rad = Vector7d::Zero();
  Vector7d qd_avatar_predicted_rad_per_s = Vector7d::Zero();
  Vector7d q_avatar_measured_rad = Vector7d::Zero();
  PredictionStatus prediction_status = PredictionStatus::kOk;
  int ik_iterations = 0;
  // Applied tuning (after smoothing).
  OperatorArmTuning tuning;
  // Counters since construction.
  std::uint64_t bad_states = 0;
  std::uint64_t non_finite_terms = 0;
  std::uint64_t feedback_accepted = 0;
  std::uint64_t feedback_rejected = 0;
  std::uint64_t feedback_timeouts = 0;  // fresh -> stale transitions
  std::uint64_t ik_not_converged = 0;
  std::uint64_t ik_solution_jumps = 0;  // predicted avatar switched IK solution
  std::uint64_t tunings_applied = 0;
  std::uint64_t reflex_stops = 0;  // times the robot entered a reflex stop
  std::uint64_t recover_requests = 0;
  FeedbackStatus last_feedback_status = FeedbackStatus::kOk;
};

struct OperatorArmOutput {
  Vector7d tau_nm = Vector7d::Zero();  // joint torques for this tick, gravity excluded
  OperatorControllerStatus status = OperatorControllerStatus::kOk;
  /// The pose for the avatar: the operator hand frame in the operator torso frame, stamped with
  /// the robot state's time, sequence +1 per valid pose, frame_id "torso" (publisher fields are
  /// the nodelet's). Not valid when the state was refused.
  bool pose_command_valid = false;
  PoseCommand pose_command;
  /// Set on the tick the controller asks for the robot's recover service (reflex stop).
  bool request_recover = false;
  OperatorArmTelemetry telemetry;
};

class OperatorArmController {
 public:
  /// operator_model: the operator arm (7 joints, base -> hand frame), cloned.
  /// pose_torso_operator_base: operator torso -> operator model base.
  /// avatar_model, pose_torso_avatar_base, avatar_home_q_rad: see PredictiveAvatarModel.
  /// Throws std::invalid_argument for bad parameters or models.
  OperatorArmController(const plant::ArmModel& operator_model,
                        const Eigen::Isometry3d& pose_torso_operator_base,
                        const plant::ArmModel& avatar_model,
                        const Eigen::Isometry3d& pose_torso_avatar_base,
                        const Vector7d& avatar_home_q_rad,
                        const OperatorArmControllerParams& params = {});
  ~OperatorArmController();
  OperatorArmController(const OperatorArmController&) = delete;
  OperatorArmController& operator=(const OperatorArmController&) = delete;

  /// 1 kHz thread, once per robot state.
  const OperatorArmOutput& update(const OperatorRobotState& state);

  /// Feedback thread (one producer): the latest avatar sample. Wait-free.
  void submitFeedback(const AvatarFeedback& feedback) { feedback_buffer_.write(feedback); }
  /// Reconfigure thread (one producer): validates (throws std::invalid_argument, nothing taken)
  /// and hands the tuning to the loop. Not for the 1 kHz thread (may throw).
  void submitTuning(const OperatorArmTuning& tuning);
  /// Any thread: force feedback on (default) or off (tau_f faded to 0).
  void setForceFeedbackEnabled(bool enabled) { force_feedback_enabled_.store(enabled); }

  const OperatorArmControllerParams& params() const { return params_; }
  const OperatorArmOutput& output() const { return out_; }
  const plant::ArmModel& operatorModel() const { return *model_; }
  const PredictiveAvatarModel& avatarModel() const { return *avatar_; }
  const OscillationObserver& observer() const { return observer_; }

 private:
  static constexpr int kSmoothTuned = 12;  // continuous tuned values, smoothed together
  using TunedVector = Eigen::Matrix<double, kSmoothTuned, 1>;
  static TunedVector packTuning(const OperatorArmTuning& tuning);

  bool validState(const OperatorRobotState& state) const;
  void takeFeedback(std::int64_t now_ns);
  void stepTuning();
  void applyTuning(const OperatorArmTuning& tuning);
  void holdDecaying(OperatorControllerStatus status);

  OperatorArmControllerParams params_;
  std::unique_ptr<plant::ArmModel> model_;
  Eigen::Isometry3d pose_torso_base_;
  std::unique_ptr<PredictiveAvatarModel> avatar_;
  std::unique_ptr<LimitAvoidance> limits_;
  OscillationObserver observer_;
  ForceFeedback force_feedback_;
  FeedbackValidator feedback_validator_;

  RealtimeBuffer<AvatarFeedback> feedback_buffer_;
  RealtimeBuffer<OperatorArmTuning> tuning_buffer_;
  std::atomic<bool> force_feedback_enabled_{true};

  // Tuning: target (discrete fields taken at once) and the smoothed continuous values.
  OperatorArmTuning tuning_target_;
  OperatorArmTuning tuning_applied_;
  SmoothParameter<kSmoothTuned> tuning_smoother_;
  ForceFeedbackParams force_feedback_params_;
  OscillationObserverParams observer_params_;
  LimitAvoidanceParams operator_limit_params_;
  PredictiveAvatarModelParams avatar_params_;

  // Feedback.
  AvatarFeedback feedback_;  // last accepted
  bool has_feedback_ = false;
  bool new_feedback_joints_ = false;
  bool feedback_was_fresh_ = false;
  std::int64_t feedback_time_ns_ = 0;        // local_clock_'s time the last sample was accepted
  double fade_ramp_ = 0.0;                   // [0, 1], linear; applied through a smoothstep
  ScalarRateLimiter avatar_velocity_share_;  // [0, 1], linear, toward 1 while the avatar follows

  // Output.
  LocalClock local_clock_{1000000};  // the robot contract's ticks are 1 ms
  bool sensor_holding_ = false;   // ft_share below 1: held toward sensor_hold_q_
  Vector7d sensor_hold_q_ = Vector7d::Zero();
  std::uint64_t pose_sequence_ = 0;
  // Clamp, rate limit, non-finite guard and the decaying hold of faults.
  std::optional<TorqueOutputStage> output_stage_;
  // Reflex stop of the robot, and when to ask for recovery.
  bool in_reflex_ = false;
  double resume_share_ = 1.0;  // [0, 1] of tau_cmd applied, 0 in a reflex stop, fading back in
  ReflexRecovery recovery_;

  // Preallocated per-tick storage.
  Eigen::VectorXd q_;
  Eigen::VectorXd qd_;
  Eigen::VectorXd coriolis_;
  Eigen::MatrixXd jacobian_;
  Jacobian6x7 body_jacobian_;
  LimitAvoidanceOutput operator_limit_out_;
  ForceFeedbackOutput feedback_out_;
  PredictiveAvatarModelOutput prediction_out_;
  OperatorArmOutput out_;
};

}  // namespace control
}  // namespace avatar_telemanip
