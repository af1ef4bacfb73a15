// One operator arm as its station runs it (ROS-free): the torque controller of Eq. (1)
// (control::OperatorArmController, with the predictive avatar model and the oscillation
// observer) with what surrounds it between the robot, the wrist F/T sensor and the network: the
// start-up tare (or a calibration file's result), the per-tick correction of the raw wrench for
// bias and load at the measured pose and its transport to the hand frame, the numbering of the
// avatar's feedback across reconnections, and the recovery requests. The OperatorArm nodelet
// converts messages around it and TeleopSystem drives the same object.
//
// Feedback numbering: the avatar numbers its feedback from 1 each time it starts, and each of its
// starts draws a session id that every sample carries. A new session continues the numbering
// after the last sample taken, so the controller's "newer than the last accepted" check holds
// within a session (across reconnections of the same avatar, and against replays) without
// refusing a restarted avatar for as long as the previous one ran, whether it comes on a new
// connection or behind a relay that keeps the old one.
//
// Threading: update() on the robot's thread (allocation-free, lock-free); submitForceTorque()
// and submitFeedback() each from one thread at a time (wait-free hand-overs); submitTuning()
// from the reconfigure thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/control/operator_arm_controller.h"
#include "avatar_telemanip/control/rate_limiter.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/side.h"
#include "avatar_telemanip/station/ft_tare.h"
#include "avatar_telemanip/station/parameter_source.h"
#include "avatar_telemanip/station/wrist_sensor.h"

namespace avatar_telemanip {
namespace station {

struct OperatorArmStationParameters {
  /// The controller's parameters; the null-space posture is set from the home by the station.
  control::OperatorArmControllerParams controller;
  int ft_tare_samples = 100;  // [samples] at 500 Hz: 0.2 s, [1, 100000]
  /// [s] an F/T sample older than this (5 periods at 500 Hz), or one the correction refuses, is
  /// stale: the operator's wrench, and with it the command term tau_cmd, fades to zero over
  /// ft_fade_time_s, and back in over the same time once fresh samples come, [0.002, 1].
  double max_ft_age_s = 0.01;
  double ft_fade_time_s = 0.05;  // [s], [0.001, 1]
  /// A least-squares calibration (tools/ft_calibrate) to use instead of the start-up tare.
  std::optional<control::FtCalibrationResult> calibration;

  /// The station's own fields (the controller's are its validate()); throws
  /// std::invalid_argument naming the field and its range.
  void validate() const;
};

/// Reads the OperatorArm component's keys (the `<side>_arm` section of
/// config/nodelets/operator.yaml, or the nodelet's private namespace): feedback_timeout_s,
/// torque_rate_limit_nm_per_s, fault_decay_time_s, tuning_time_constant_s, reflex_wait_s,
/// recover_retry_s, ft_tare_samples, max_ft_age_s, ft_fade_time_s, and those of
/// loadOperatorArmLawParameters. Throws ParameterError naming the key and the range.
void loadOperatorArmStationParameters(const ParameterSource& source,
                                      OperatorArmStationParameters& p);

/// The keys of the control law that the controller presets set (config/controllers/*.yaml,
/// section operator_arm; also read by loadOperatorArmStationParameters): Eq. (2) command_gain,
/// command_force_deadband_n, command_torque_deadband_nm, max_command_force_n,
/// max_command_torque_nm, avatar_alpha_scales_command; Eq. (3), (4) feedback_gain,
/// torque_feedback_scale, feedback_cutoff, max_feedback_force_n, max_feedback_torque_nm,
/// diff_cutoff_hz, diff_deadband_n; Eq. (8) avatar_velocity_threshold. The names of those that
/// cfg/OperatorArm.cfg tunes are its names, so a value set here is the tuning's start value.
void loadOperatorArmLawParameters(const ParameterSource& source,
                                  control::OperatorArmControllerParams& c);

/// A raw wrist F/T sample of the operator's arm.
struct RawWrench {
  std::int64_t stamp_ns = 0;                     // [ns] the sample's time
  Vector6d wrench_in_sensor = Vector6d::Zero();  // [N; Nm] bias and mounted load included
};

struct OperatorArmStationOutput {
  /// False while the F/T sensor is tared: send nothing, the robot stays braked.
  bool command_valid = false;
  Vector7d tau_nm = Vector7d::Zero();  // [Nm] gravity excluded
  bool request_recover = false;
  bool pose_command_valid = false;  // the avatar's goal for this tick
  control::PoseCommand pose_command;
  Vector6d wrench_in_hand = Vector6d::Zero();  // [N; Nm] the corrected operator wrench, faded
  std::int64_t ft_stamp_ns = 0;                // [ns] of the F/T sample used (0: none yet)
  bool ft_stale = false;                       // the sample is too old or refused
  double ft_share = 1.0;                       // [0, 1] of the wrench applied
  bool station_stopped = false;                // the station stop holds the arm
};

class OperatorArmStation {
 public:
  /// operator_xml / avatar_xml: the two stations' URDFs; the homes [rad]: the operator's
  /// null-space posture and the avatar's (the prediction's seed). Throws std::invalid_argument.
  OperatorArmStation(const std::string& operator_xml, const std::string& avatar_xml,
                     plant::Side side, const Vector7d& operator_home_rad,
                     const Vector7d& avatar_home_rad, const OperatorArmStationParameters& p);

  /// One thread at a time; wait-free.
  void submitForceTorque(const RawWrench& raw) { ft_buffer_.write(raw); }
  /// Avatar feedback (its session tells a restarted avatar). One thread at a time.
  void submitFeedback(const control::AvatarFeedback& feedback);
  /// Avatar sessions seen (1 until the avatar restarts). Any thread.
  std::uint64_t feedbackSessions() const { return feedback_sessions_.load(std::memory_order_relaxed); }
  void submitTuning(const control::OperatorArmTuning& tuning) { controller_->submitTuning(tuning); }
  void setForceFeedbackEnabled(bool enabled) { controller_->setForceFeedbackEnabled(enabled); }
  /// The station stop (any thread): the wrench that moves the arm fades out as for a stale
  /// sensor, and the arm is held where it was (the controller's sensor hold), until cleared.
  void setStationStop(bool stop) { station_stop_.store(stop, std::memory_order_release); }

  /// One robot state (its ft_wrench_in_hand is replaced by the corrected sensor wrench). The
  /// robot's thread; allocates nothing.
  const OperatorArmStationOutput& update(const control::OperatorRobotState& state);

  bool started() const { return started_.load(std::memory_order_acquire); }
  const FtTare& tare() const { return wrist_->tare(); }
  control::OperatorArmController& controller() { return *controller_; }
  const control::OperatorArmController& controller() const { return *controller_; }
  /// The controller's output of the last answered state.
  const control::OperatorArmOutput& controllerOutput() const { return controller_->output(); }
  const OperatorArmStationOutput& output() const { return out_; }

 private:
  std::unique_ptr<control::OperatorArmController> controller_;
  std::unique_ptr<WristSensor> wrist_;  // gravity in the sensor frame, the start-up tare
  Eigen::Isometry3d pose_hand_sensor_ = Eigen::Isometry3d::Identity();
  control::FtCalibration calibration_;
  std::atomic<bool> started_{false};
  control::RealtimeBuffer<RawWrench> ft_buffer_;
  // Feedback numbering (the feedback thread).
  control::AvatarFeedback feedback_scratch_;
  bool has_session_ = false;
  std::uint64_t feedback_session_ = 0;
  std::atomic<std::uint64_t> feedback_sessions_{0};
  std::atomic<bool> station_stop_{false};
  std::uint64_t feedback_sequence_offset_ = 0;
  std::uint64_t feedback_sequence_last_ = 0;
  // The robot's thread.
  control::OperatorRobotState state_scratch_;
  double max_ft_age_s_ = 0.01;             // [s]
  control::ScalarRateLimiter ft_share_{1.0, 1.0, 1.0};  // [0, 1] of the wrench applied
  Vector6d last_good_wrench_ = Vector6d::Zero();  // [N; Nm] hand frame
  OperatorArmStationOutput out_;
};

}  // namespace station
}  // namespace avatar_telemanip
