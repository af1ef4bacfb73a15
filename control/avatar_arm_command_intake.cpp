// AvatarArmController, the command intake: every command queued since the last tick, taken in
// order and validated (PoseCommandValidator), clamped to the workspace box, checked for a jump
// against the previous one, and differentiated by the stamps into the goal's twist and
// acceleration, which extrapolate the goal between commands (avatar_arm_controller.h).
#include <algorithm>
#include <cmath>

#include "avatar_telemanip/control/avatar_arm_controller.h"

namespace avatar_telemanip {
namespace control {

void AvatarArmController::takeCommands(std::int64_t now_ns, std::int64_t local_ns) {
  command_jumped_ = false;
  command_new_ = false;
  if (hand_over_requested_.exchange(false, std::memory_order_acq_rel)) {
    validator_.handOver();
    diagnostics_.hand_overs = validator_.handOvers();
  }
  std::uint64_t accepted = 0;
  while (command_queue_.pop(command_scratch_)) {
    if (takeOneCommand(now_ns, local_ns))
      ++accepted;
  }
  if (accepted > 1)
    diagnostics_.commands_superseded += accepted - 1;
  diagnostics_.commands_overflowed = commands_overflowed_.load(std::memory_order_relaxed);
}

bool AvatarArmController::takeOneCommand(std::int64_t now_ns, std::int64_t local_ns) {
  const CommandStatus status = validator_.check(command_scratch_, now_ns);
  diagnostics_.clock_steps = validator_.clockSteps();
  if (status != CommandStatus::kAccepted) {
    diagnostics_.last_rejection = status;
    return false;
  }
  const Eigen::Vector3d& commanded = command_scratch_.position_torso_hand_m;
  const Eigen::Vector3d in_box =
      commanded.cwiseMax(parameters_.workspace_min_m).cwiseMin(parameters_.workspace_max_m);
  diagnostics_.last_command_clamped = in_box != commanded;
  if (diagnostics_.last_command_clamped)
    ++diagnostics_.commands_clamped;
  const Eigen::Vector3d position_m = pose_base_torso_ * in_box;
  Eigen::Quaterniond orientation =
      Eigen::Quaterniond(pose_base_torso_.linear()) * command_scratch_.orientation_torso_hand;
  orientation.normalize();
  bool jumped = false;
  if (has_command_) {
    const AvatarArmTuning& tuning = diagnostics_.tuning_applied;
    const double jump_m = (position_m - command_position_m_).norm();
    const double jump_rad =
        CartesianImpedance::orientationError(orientation, command_orientation_).norm();
    jumped = jump_m > tuning.jump_threshold_m || jump_rad > tuning.jump_threshold_rad;
    command_jumped_ = command_jumped_ || jumped;
  }
  if (has_command_ && !jumped) {
    differentiateCommand(position_m, orientation, command_scratch_.stamp_ns);
  } else {
    resetCommandDerivatives();
  }
  command_new_ = true;
  has_command_ = true;
  extrapolating_ = false;
  command_position_m_ = position_m;
  command_orientation_ = orientation;
  target_position_m_ = position_m;
  target_orientation_ = orientation;
  command_stamp_ns_ = command_scratch_.stamp_ns;
  command_sequence_ = command_scratch_.sequence;
  command_arrival_ns_ = local_ns;
  return true;
}

void AvatarArmController::differentiateCommand(const Eigen::Vector3d& position_m,
                                               const Eigen::Quaterniond& orientation,
                                               std::int64_t stamp_ns) {
  const double dt_s = static_cast<double>(stamp_ns - command_stamp_ns_) * 1e-9;
  if (dt_s <= 0.0) {
    return;  // same sample time, nothing to differentiate
  }
  if (dt_s > 0.1) {
    resetCommandDerivatives();  // a gap: start again from rest
    return;
  }
  // Commands are the operator robot's ticks, one control period apart at least: stamps closer
  // than that are not a hand's sample times. A station whose robot caught up after a stall
  // stamped the ticks it ran back to back a tenth of a tick apart, each a tick of motion on:
  // differentiated as stamped, ten times the hand's speed and a 1100 Nm task torque
  // (test_avatar_arm_controller_commands, CommandStamps). The derivatives take one period then.
  const double dt_derivative_s = std::max(dt_s, parameters_.control_period_s);
  if (dt_derivative_s > dt_s)
    ++diagnostics_.command_stamps_too_close;
  Vector6d raw_twist;
  raw_twist.head<3>() = (position_m - command_position_m_) / dt_derivative_s;
  raw_twist.tail<3>() =
      CartesianImpedance::orientationError(orientation, command_orientation_) / dt_derivative_s;
  if (raw_twist.head<3>().norm() > parameters_.max_command_speed_m_per_s ||
      raw_twist.tail<3>().norm() > parameters_.max_command_angular_speed_rad_per_s) {
    // Faster than a hand moves (a step below the jump threshold, a re-targeting publisher):
    // the impedance takes the hand over to it, nothing is fed forward from it.
    resetCommandDerivatives();
    return;
  }
  // The filters are discretised for one control period: a sample that stands for n periods (the
  // commands in between were late or dropped) is applied n times, which is the exact first-order
  // response over n periods to an input held for that long.
  const int periods = std::max(
      1, std::min(100, static_cast<int>(std::lround(dt_s / parameters_.control_period_s))));
  const Vector6d previous_twist = command_twist_filter_.value();
  for (int i = 0; i < periods; ++i) {
    command_twist_filter_.update(raw_twist);
  }
  const Vector6d raw_acceleration =
      (command_twist_filter_.value() - previous_twist) / dt_derivative_s;
  for (int i = 0; i < periods; ++i) {
    command_acceleration_filter_.update(raw_acceleration);
  }
}

void AvatarArmController::resetCommandDerivatives() {
  command_twist_filter_.reset(Vector6d::Zero());
  command_acceleration_filter_.reset(Vector6d::Zero());
}

void AvatarArmController::extrapolateCommand(double dt_s) {
  if (!extrapolating_) {
    extrapolating_ = true;
    extrapolated_twist_ =
        command_twist_filter_.value() + derivative_lag_s_ * command_acceleration_filter_.value();
    extrapolated_acceleration_ = command_acceleration_filter_.value();
    extrapolated_jerk_.setZero();
    extrapolated_offset_m_.setZero();
    extrapolated_rotation_.setIdentity();
    extrapolated_for_s_ = 0.0;
  }
  // First coasting (at the last command's acceleration, so a command that is only late takes
  // over without a change in the feed-forward), then (d/dt + 1 / T)^3 v = 0,
  // critically damped with the jerk starting at zero. Semi-implicit Euler in steps of at most
  // 1 ms (a longer gap between robot states is split).
  const double t = parameters_.extrapolation_time_constant_s;
  const int steps = std::max(1, static_cast<int>(std::ceil(dt_s / 1e-3 - 1e-9)));
  const double h = dt_s / steps;
  for (int i = 0; i < steps; ++i) {
    extrapolated_for_s_ += h;
    if (extrapolated_for_s_ > parameters_.extrapolation_coast_s + 1e-9) {
      extrapolated_jerk_ +=
          h * (-(3.0 / t) * extrapolated_jerk_ - (3.0 / (t * t)) * extrapolated_acceleration_ -
               extrapolated_twist_ / (t * t * t));
      extrapolated_acceleration_ += h * extrapolated_jerk_;
    }
    extrapolated_twist_ += h * extrapolated_acceleration_;
    extrapolated_offset_m_ += h * extrapolated_twist_.head<3>();
    const Eigen::Vector3d rotation = h * extrapolated_twist_.tail<3>();
    const double angle = rotation.norm();
    if (angle > 1e-12) {
      extrapolated_rotation_ =
          Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation / angle)) * extrapolated_rotation_;
    }
  }
  extrapolated_rotation_.normalize();
  target_position_m_ = command_position_m_ + extrapolated_offset_m_;
  target_orientation_ = extrapolated_rotation_ * command_orientation_;
}

}  // namespace control
}  // namespace avatar_telemanip
