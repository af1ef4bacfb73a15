// One avatar arm as its station runs it (ROS-free): the Cartesian impedance controller
// (control::AvatarArmController, Eq. (9)-(10)) with what surrounds it between the robot and the
// network: the start-up tare of the wrist F/T sensor (or a calibration file's result), the
// feedback numbering, and the recovery requests. The AvatarArm nodelet converts messages around
// it and TeleopSystem drives the same object, so the synchronized simulation measures what ships.
//
// Start-up: until the tare is done the station answers no robot state (update() says
// command_valid = false): the robot stands braked until its first command. The tare averages the
// raw F/T samples that arrive, each with the gravity direction of the measured pose (the arm
// model's), and subtracts the weight of the end-effector known from the URDF; the rest is the bias.
//
// Threading: update() on the robot's thread (allocation-free, lock-free); submitForceTorque() and
// submitCommand() each from one thread at a time (wait-free hand-overs), setTuning() from the
// reconfigure thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/feedback_validator.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/side.h"
#include "avatar_telemanip/station/ft_tare.h"
#include "avatar_telemanip/station/parameter_source.h"
#include "avatar_telemanip/station/wrist_sensor.h"

namespace avatar_telemanip {
namespace station {

/// What an avatar arm station is configured with besides its URDF and home.
struct AvatarArmStationParameters {
  /// The controller's parameters; the mount, sensor pose and posture are set from the URDF and
  /// the home by the station.
  control::AvatarArmParameters controller;
  int ft_tare_samples = 100;  // [samples] at 500 Hz: 0.2 s standing still, [1, 100000]
  /// [s] an F/T sample older than this (5 periods at 500 Hz) is stale: the feedback says so
  /// and carries zero sensor wrench, [0.002, 1].
  double max_ft_age_s = 0.01;
  /// A least-squares calibration (tools/ft_calibrate) to use instead of the start-up tare.
  std::optional<control::FtCalibrationResult> calibration;

  /// The station's own fields (the controller's are its validate()); throws
  /// std::invalid_argument naming the field and its range.
  void validate() const;
};

/// Reads the AvatarArm component's keys (the `<side>_arm` section of config/nodelets/avatar.yaml,
/// or the nodelet's private namespace): reflex_wait_s, recover_retry_s, max_contact_stops,
/// contact_stop_window_s, max_torque_step_nm,
/// effort_limit_fraction, tuning_time_constant_s, future_stamp_tolerance_s, max_command_age_s,
/// the goal limits, the error bounds, ft_tare_samples, max_ft_age_s, and those of
/// loadAvatarArmLawParameters. Throws ParameterError naming the key and the range the
/// controller allows. (ft_calibration_file is read by the caller, which
/// loads the file into `calibration`.)
void loadAvatarArmStationParameters(const ParameterSource& source, AvatarArmStationParameters& p);

/// The keys of the control law that the controller presets set (config/controllers/*.yaml,
/// section avatar_arm; also read by loadAvatarArmStationParameters): Eq. (10)
/// velocity_feedforward, acceleration_feedforward, goal_extrapolation; Eq. (4)
/// sensor_inertia_compensation.
void loadAvatarArmLawParameters(const ParameterSource& source, control::AvatarArmParameters& c);

struct AvatarArmStationOutput {
  /// False while the F/T sensor is tared: send nothing, the robot stays braked.
  bool command_valid = false;
  Vector7d tau_nm = Vector7d::Zero();  // [Nm] gravity excluded
  bool request_recover = false;        // ask the robot to leave its reflex stop
  /// The feedback to the operator (valid with command_valid), numbered 1, 2, ... from start-up.
  control::AvatarFeedback feedback;
};

class AvatarArmStation {
 public:
  /// urdf_xml: the avatar station's URDF (links avatar/<side>/link0 .. hand, ft_sensor);
  /// home_rad: the null-space posture. Throws std::invalid_argument naming what is wrong.
  AvatarArmStation(const std::string& urdf_xml, plant::Side side, const Vector7d& home_rad,
                   const AvatarArmStationParameters& parameters);

  /// A raw wrist F/T sample (bias and mounted load included). One thread at a time; wait-free.
  void submitForceTorque(const control::ForceTorqueSample& raw);
  /// A hand pose command from the operator. One thread at a time; wait-free.
  void submitCommand(const control::PoseCommand& command) { controller_->submitCommand(command); }
  /// The reconfigure thread. Throws std::invalid_argument (the tuning in force stays).
  void setTuning(const control::AvatarArmTuning& tuning) { controller_->setTuning(tuning); }

  /// One robot state (the robot's thread). Allocates nothing.
  const AvatarArmStationOutput& update(const plant::RobotState& state);

  bool started() const { return started_.load(std::memory_order_acquire); }
  const FtTare& tare() const { return wrist_->tare(); }
  control::AvatarArmController& controller() { return *controller_; }
  const control::AvatarArmController& controller() const { return *controller_; }
  const AvatarArmStationOutput& output() const { return out_; }

 private:
  void tareStep(const plant::RobotState& state);
  static std::uint64_t drawSession();

  std::unique_ptr<control::AvatarArmController> controller_;
  std::unique_ptr<WristSensor> wrist_;  // gravity in the sensor frame, the start-up tare
  control::RealtimeBuffer<control::ForceTorqueSample> tare_buffer_;
  std::atomic<bool> started_{false};
  std::uint64_t feedback_sequence_ = 0;
  double max_ft_age_s_ = 0.01;  // [s]
  AvatarArmStationOutput out_;
};

}  // namespace station
}  // namespace avatar_telemanip
