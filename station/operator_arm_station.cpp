#include "avatar_telemanip/station/operator_arm_station.h"

#include <algorithm>
#include <stdexcept>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/station/checked_read.h"
#include "avatar_telemanip/station/station_description.h"

namespace avatar_telemanip {
namespace station {

void OperatorArmStationParameters::validate() const {
  const char* o = "OperatorArmStationParameters";
  requireStationRange(o, "ft_tare_samples", ft_tare_samples, 1, 100000, "samples");
  requireStationRange(o, "max_ft_age_s", max_ft_age_s, 0.002, 1.0, "s");
  requireStationRange(o, "ft_fade_time_s", ft_fade_time_s, 0.001, 1.0, "s");
}

void loadOperatorArmStationParameters(const ParameterSource& source,
                                      OperatorArmStationParameters& p) {
  control::OperatorArmControllerParams& c = p.controller;
  readChecked(source, "feedback_timeout_s", c, c.feedback_timeout_s);
  readChecked(source, "torque_rate_limit_nm_per_s", c, c.torque_rate_limit_nm_per_s);
  readChecked(source, "fault_decay_time_s", c, c.fault_decay_time_s);
  readChecked(source, "sensor_hold_stiffness_nm_per_rad", c, c.sensor_hold_stiffness_nm_per_rad);
  readChecked(source, "sensor_hold_damping_nm_s_per_rad", c, c.sensor_hold_damping_nm_s_per_rad);
  readRecoveryAndTuningKeys(source, c);
  readWristSensorKeys(source, p);
  readChecked(source, "ft_fade_time_s", p, p.ft_fade_time_s);
  loadOperatorArmLawParameters(source, c);
}

void loadOperatorArmLawParameters(const ParameterSource& source,
                                  control::OperatorArmControllerParams& c) {
  // Eq. (2).
  readChecked(source, "command_gain", c, c.command_gain);
  readChecked(source, "command_force_deadband_n", c, c.command_force_deadband_n);
  readChecked(source, "command_torque_deadband_nm", c, c.command_torque_deadband_nm);
  readChecked(source, "max_command_force_n", c, c.max_command_force_n);
  readChecked(source, "max_command_torque_nm", c, c.max_command_torque_nm);
  readChecked(source, "avatar_alpha_scales_command", c, c.avatar_alpha_scales_command);
  // Eq. (3), (4).
  control::ForceFeedbackParams& f = c.force_feedback;
  readChecked(source, "feedback_gain", c, f.feedback_gain);
  readChecked(source, "torque_feedback_scale", c, f.torque_scale);
  readChecked(source, "feedback_cutoff", c, f.sensor_cutoff_hz);
  readChecked(source, "max_feedback_force_n", c, f.max_force_n);
  readChecked(source, "max_feedback_torque_nm", c, f.max_torque_nm);
  readChecked(source, "diff_cutoff_hz", c, f.diff_cutoff_hz);
  readChecked(source, "diff_deadband_n", c, f.diff_deadband_n);
  // Eq. (8).
  readChecked(source, "avatar_velocity_threshold", c,
              c.avatar_model.limits.velocity_threshold_rad_per_s);
}

OperatorArmStation::OperatorArmStation(const std::string& operator_xml,
                                       const std::string& avatar_xml, plant::Side side,
                                       const Vector7d& operator_home_rad,
                                       const Vector7d& avatar_home_rad,
                                       const OperatorArmStationParameters& parameters) {
  parameters.validate();
  const std::string name(plant::toString(side));
  const std::string op = "operator/" + name + "/";
  const std::string av = "avatar/" + name + "/";
  plant::ArmModel operator_model(operator_xml, op + "link0", op + "hand");
  plant::ArmModel avatar_model(avatar_xml, av + "link0", av + "hand");
  const Eigen::Isometry3d pose_torso_operator_base =
      poseTorsoBase(operator_xml, operator_model, "operator/torso", op + "hand");
  const Eigen::Isometry3d pose_torso_avatar_base =
      poseTorsoBase(avatar_xml, avatar_model, "avatar/torso", av + "hand");
  pose_hand_sensor_ = poseTipLink(operator_model, op + "ft_sensor");
  wrist_ = std::make_unique<WristSensor>(operator_xml, operator_model, op + "ft_sensor",
                                         parameters.ft_tare_samples);
  control::OperatorArmControllerParams p = parameters.controller;
  p.null_space_q_rad = operator_home_rad;
  controller_ = std::make_unique<control::OperatorArmController>(
      operator_model, pose_torso_operator_base, avatar_model, pose_torso_avatar_base,
      avatar_home_rad, p);
  max_ft_age_s_ = parameters.max_ft_age_s;
  const double step = control::ScalarRateLimiter::ratePerTick(1.0, parameters.ft_fade_time_s,
                                                              p.period_s);
  ft_share_.setRates(step, step);
  if (parameters.calibration) {
    calibration_ = control::FtCalibration(*parameters.calibration);
    started_.store(true, std::memory_order_release);  // calibrated: no start-up tare
  }
}

void OperatorArmStation::submitFeedback(const control::AvatarFeedback& feedback) {
  if (!has_session_ || feedback.session != feedback_session_) {
    has_session_ = true;
    feedback_session_ = feedback.session;
    feedback_sessions_.fetch_add(1, std::memory_order_relaxed);
    feedback_sequence_offset_ = feedback_sequence_last_;
  }
  feedback_scratch_ = feedback;
  feedback_scratch_.sequence = feedback_sequence_offset_ + feedback.sequence;
  if (feedback.sensor_stale) {
    // The avatar's sensor is frozen or failed: nothing of this sample is felt.
    feedback_scratch_.sensor_wrench_in_hand.setZero();
    feedback_scratch_.panda_wrench_in_hand.setZero();
  }
  feedback_sequence_last_ = std::max(feedback_sequence_last_, feedback_scratch_.sequence);
  controller_->submitFeedback(feedback_scratch_);
}

const OperatorArmStationOutput& OperatorArmStation::update(
    const control::OperatorRobotState& state) {
  Eigen::Vector3d gravity_in_sensor;
  const bool have_gravity = wrist_->gravityInSensor(state.q_rad, gravity_in_sensor);
  const bool have_raw = ft_buffer_.pull();
  const RawWrench& raw = ft_buffer_.latest();
  if (!started_.load(std::memory_order_acquire)) {
    if (have_raw && have_gravity && wrist_->addTare(raw.wrench_in_sensor, gravity_in_sensor)) {
      calibration_ = control::FtCalibration(wrist_->tare().result());
      started_.store(true, std::memory_order_release);
    }
    out_.command_valid = false;
    out_.request_recover = false;
    out_.pose_command_valid = false;
    return out_;
  }
  control::OperatorRobotState& s = state_scratch_;
  s = state;
  // A frozen or failed sensor: the wrench (and the command term it drives) fades out from its
  // last good value, and back in when fresh samples come.
  // (An age below -max_ft_age_s: the clock stepped back behind the sample, whose age is unknown.)
  const double age_s = 1e-9 * static_cast<double>(state.stamp_ns - raw.stamp_ns);
  const bool fresh = age_s <= max_ft_age_s_ && age_s >= -max_ft_age_s_;
  Vector6d wrench_in_sensor;
  bool good = false;
  if (fresh && have_gravity &&
      calibration_.correct(raw.wrench_in_sensor, gravity_in_sensor, wrench_in_sensor)) {
    // From the sensor origin to the hand frame origin, hand axes.
    last_good_wrench_ = control::wrenchAtFrame(pose_hand_sensor_, wrench_in_sensor);
    good = true;
  }
  // The station stop takes the wrench away as a stale sensor does: the arm is held.
  out_.station_stopped = station_stop_.load(std::memory_order_acquire);
  s.ft_wrench_in_hand =
      ft_share_.update(good && !out_.station_stopped ? 1.0 : 0.0) * last_good_wrench_;
  out_.ft_stale = !good;
  out_.ft_share = ft_share_.value();
  s.ft_share = out_.ft_share;
  const control::OperatorArmOutput& out = controller_->update(s);
  out_.command_valid = true;
  out_.tau_nm = out.tau_nm;
  out_.request_recover = out.request_recover;
  out_.pose_command_valid = out.pose_command_valid;
  if (out.pose_command_valid)
    out_.pose_command = out.pose_command;
  out_.wrench_in_hand = s.ft_wrench_in_hand;
  out_.ft_stamp_ns = raw.stamp_ns;
  return out_;
}

}  // namespace station
}  // namespace avatar_telemanip
