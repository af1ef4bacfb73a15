#include "avatar_telemanip/station/avatar_arm_station.h"

#include <chrono>
#include <random>
#include <stdexcept>

#include "avatar_telemanip/station/checked_read.h"
#include "avatar_telemanip/station/station_description.h"

namespace avatar_telemanip {
namespace station {

void AvatarArmStationParameters::validate() const {
  const char* o = "AvatarArmStationParameters";
  requireStationRange(o, "ft_tare_samples", ft_tare_samples, 1, 100000, "samples");
  requireStationRange(o, "max_ft_age_s", max_ft_age_s, 0.002, 1.0, "s");
}

void loadAvatarArmStationParameters(const ParameterSource& source, AvatarArmStationParameters& p) {
  control::AvatarArmParameters& c = p.controller;
  readRecoveryAndTuningKeys(source, c);
  readChecked(source, "max_contact_stops", c, c.max_contact_stops);
  readChecked(source, "contact_stop_window_s", c, c.contact_stop_window_s);
  readChecked(source, "max_torque_step_nm", c, c.max_torque_step_nm);
  readChecked(source, "effort_limit_fraction", c, c.effort_limit_fraction);
  loadAvatarArmLawParameters(source, c);
  readChecked(source, "future_stamp_tolerance_s", c, c.command.future_stamp_tolerance_s);
  readChecked(source, "max_command_age_s", c, c.command.max_command_age_s);
  readChecked(source, "goal_max_speed_m_per_s", c, c.goal_limits.max_speed_m_per_s);
  readChecked(source, "goal_max_acceleration_m_per_s2", c, c.goal_limits.max_acceleration_m_per_s2);
  readChecked(source, "goal_max_angular_speed_rad_per_s", c,
              c.goal_limits.max_angular_speed_rad_per_s);
  readChecked(source, "goal_max_angular_acceleration_rad_per_s2", c,
              c.goal_limits.max_angular_acceleration_rad_per_s2);
  readChecked(source, "max_position_error_m", c, c.max_position_error_m);
  readChecked(source, "max_orientation_error_rad", c, c.max_orientation_error_rad);
  readWristSensorKeys(source, p);
}

void loadAvatarArmLawParameters(const ParameterSource& source, control::AvatarArmParameters& c) {
  // Eq. (10).
  readChecked(source, "velocity_feedforward", c, c.velocity_feedforward);
  readChecked(source, "acceleration_feedforward", c, c.acceleration_feedforward);
  readChecked(source, "goal_extrapolation", c, c.goal_extrapolation);
  // Eq. (4): what is fed back.
  readChecked(source, "sensor_inertia_compensation", c, c.sensor_inertia_compensation);
}

std::uint64_t AvatarArmStation::drawSession() {
  std::random_device device;
  const std::uint64_t drawn =
      (static_cast<std::uint64_t>(device()) << 32) ^ static_cast<std::uint64_t>(device()) ^
      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  return drawn == 0 ? 1 : drawn;
}

AvatarArmStation::AvatarArmStation(const std::string& urdf_xml, plant::Side side,
                                   const Vector7d& home_rad,
                                   const AvatarArmStationParameters& parameters) {
  parameters.validate();
  const std::string prefix = std::string("avatar/") + plant::toString(side) + "/";
  plant::ArmModel model(urdf_xml, prefix + "link0", prefix + "hand");
  control::AvatarArmParameters p = parameters.controller;
  p.pose_torso_base = poseTorsoBase(urdf_xml, model, "avatar/torso", prefix + "hand");
  p.pose_hand_sensor = poseTipLink(model, prefix + "ft_sensor");
  p.nullspace_posture_rad = home_rad;
  wrist_ = std::make_unique<WristSensor>(urdf_xml, model, prefix + "ft_sensor",
                                         parameters.ft_tare_samples);
  controller_ = std::make_unique<control::AvatarArmController>(model, p);
  max_ft_age_s_ = parameters.max_ft_age_s;
  out_.feedback.frame_id = control::FixedName("hand");
  out_.feedback.session = drawSession();
  out_.feedback.joint_count = kArmDof;
  if (parameters.calibration) {
    controller_->setForceTorqueCalibration(*parameters.calibration);
    started_.store(true, std::memory_order_release);  // calibrated: no start-up tare
  }
}

void AvatarArmStation::submitForceTorque(const control::ForceTorqueSample& raw) {
  if (started_.load(std::memory_order_acquire))
    controller_->submitForceTorque(raw);
  else
    tare_buffer_.write(raw);
}

void AvatarArmStation::tareStep(const plant::RobotState& state) {
  control::ForceTorqueSample raw;
  if (!tare_buffer_.read(raw))
    return;
  if (wrist_->addTareSample(raw.wrench_in_sensor, state.q_rad)) {
    controller_->setForceTorqueCalibration(wrist_->tare().result());
    started_.store(true, std::memory_order_release);
  }
}

const AvatarArmStationOutput& AvatarArmStation::update(const plant::RobotState& state) {
  if (!started_.load(std::memory_order_acquire)) {
    tareStep(state);
    out_.command_valid = false;
    out_.request_recover = false;
    return out_;
  }
  const control::AvatarArmOutput& out = controller_->update(state);
  out_.command_valid = true;
  out_.tau_nm = out.tau_nm;
  out_.request_recover = out.request_recover;
  const control::AvatarArmFeedback& f = controller_->feedback();
  control::AvatarFeedback& fb = out_.feedback;
  fb.sequence = ++feedback_sequence_;
  fb.stamp_ns = f.stamp_ns;
  fb.last_command_stamp_ns = f.has_applied_command ? f.last_command_stamp_ns : 0;
  // A frozen or failed sensor is never felt as force: past its age bound the feedback says so
  // and carries no wrench (the operator then feels none, not the arm's estimate alone either).
  fb.sensor_age_s = f.sensor_wrench_valid ? 1e-9 * static_cast<double>(state.stamp_ns -
                                                                        f.sensor_stamp_ns)
                                          : 0.0;
  // An age below -max_ft_age_s: the sample lies ahead of the state, the clock stepped back; the
  // sample is of no known age (stale) until the next one.
  fb.sensor_stale = !f.sensor_wrench_valid || fb.sensor_age_s > max_ft_age_s_ ||
                    fb.sensor_age_s < -max_ft_age_s_;
  if (fb.sensor_stale) {
    fb.sensor_wrench_in_hand.setZero();
    fb.panda_wrench_in_hand.setZero();
  } else {
    fb.sensor_wrench_in_hand = f.sensor_wrench_in_hand;
    fb.panda_wrench_in_hand = f.external_wrench_in_hand;
  }
  fb.q_rad = f.q_rad;
  fb.state = f.state;
  return out_;
}

}  // namespace station
}  // namespace avatar_telemanip
