#include "avatar_telemanip/control/vr_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

void requireRange(const char* name, double value, double low, double high) {
  if (!std::isfinite(value) || value <= low || value > high)
    throw std::invalid_argument("VrControllerParameters: " + std::string(name) + " must be in (" +
                                std::to_string(low) + ", " + std::to_string(high) + "], got " +
                                std::to_string(value));
}

void requireGlove(const char* name, const GloveVector& glove) {
  for (int j = 0; j < kGloveJoints; ++j)
    if (!std::isfinite(glove[j]) || std::abs(glove[j]) > M_PI)
      throw std::invalid_argument("VrControllerParameters: " + std::string(name) + "[" +
                                  std::to_string(j) + "] must be finite and in [-pi, pi] rad");
}

bool finite(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return p.allFinite() && q.coeffs().allFinite();
}

}  // namespace

GloveVector VrControllerParameters::defaultClosedGlove() {
  // Per finger: abduction (thumb: opposition), then flexion proximal .. distal [rad].
  GloveVector g;
  g << 0.56, 0.48, 0.72, 0.96,  // thumb
      0.0, 1.16, 1.32, 0.88,    // index
      0.0, 1.20, 1.36, 0.92,    // middle
      0.0, 1.20, 1.36, 0.88,    // ring
      0.0, 1.20, 1.32, 0.84;    // pinky
  return g;
}

void VrControllerParameters::validate() const {
  requireRange("translation_scale", translation_scale, 0.0, 10.0);
  requireRange("max_linear_velocity_m_per_s", max_linear_velocity_m_per_s, 0.0, 5.0);
  requireRange("max_angular_velocity_rad_per_s", max_angular_velocity_rad_per_s, 0.0, 20.0);
  requireRange("max_linear_acceleration_m_per_s2", max_linear_acceleration_m_per_s2, 0.0, 50.0);
  requireRange("quaternion_norm_tolerance", quaternion_norm_tolerance, 0.0, 0.5);
  requireRange("hand_transition_s", hand_transition_s, 0.0, 10.0);
  static const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(workspace_min_m[i]) || !std::isfinite(workspace_max_m[i]) ||
        workspace_min_m[i] >= workspace_max_m[i])
      throw std::invalid_argument("VrControllerParameters: workspace_min_m." +
                                  std::string(axes[i]) +
                                  " must be finite and below workspace_max_m." + axes[i]);
  }
  requireGlove("open_glove_rad", open_glove_rad);
  requireGlove("closed_glove_rad", closed_glove_rad);
}

const char* toString(VrInputStatus status) {
  static constexpr EnumName<VrInputStatus> kNames[] = {
      {VrInputStatus::kAccepted, "accepted"},
      {VrInputStatus::kNonFinite, "non-finite pose"},
      {VrInputStatus::kQuaternionNotUnit, "quaternion not unit"},
  };
  return nameOf(status, kNames);
}

VrController::VrController(const VrControllerParameters& parameters,
                           const Eigen::Vector3d& initial_position_torso_hand_m,
                           const Eigen::Quaterniond& initial_orientation_torso_hand)
    : parameters_(parameters) {
  parameters_.validate();
  Eigen::Quaterniond q;
  if (check(initial_position_torso_hand_m, initial_orientation_torso_hand, q) !=
      VrInputStatus::kAccepted)
    throw std::invalid_argument(
        "VrController: the initial hand pose must be finite with a unit "
        "quaternion");
  rejected_ = 0;
  target_position_m_ = initial_position_torso_hand_m;
  target_orientation_ = q;
  clampTarget();
  command_position_m_ = target_position_m_;
  command_orientation_ = target_orientation_;
  glove_rad_ = parameters_.open_glove_rad;
}

VrInputStatus VrController::check(const Eigen::Vector3d& position,
                                  const Eigen::Quaterniond& orientation,
                                  Eigen::Quaterniond& normalised) {
  if (!finite(position, orientation)) {
    ++rejected_;
    return VrInputStatus::kNonFinite;
  }
  const double norm = orientation.norm();
  if (std::abs(norm - 1.0) > parameters_.quaternion_norm_tolerance) {
    ++rejected_;
    return VrInputStatus::kQuaternionNotUnit;
  }
  normalised.coeffs() = orientation.coeffs() / norm;
  return VrInputStatus::kAccepted;
}

void VrController::clampTarget() {
  target_position_m_ = target_position_m_.cwiseMax(parameters_.workspace_min_m)
                           .cwiseMin(parameters_.workspace_max_m);
}

VrInputStatus VrController::pressTrigger(const Eigen::Vector3d& position_torso_controller_m,
                                         const Eigen::Quaterniond& orientation_torso_controller) {
  Eigen::Quaterniond q;
  const VrInputStatus status = check(position_torso_controller_m, orientation_torso_controller, q);
  if (status != VrInputStatus::kAccepted)
    return status;
  controller_at_press_m_ = position_torso_controller_m;
  controller_orientation_at_press_ = q;
  hand_at_press_m_ = target_position_m_;
  hand_orientation_at_press_ = target_orientation_;
  engaged_ = true;
  return status;
}

VrInputStatus VrController::moveController(const Eigen::Vector3d& position_torso_controller_m,
                                           const Eigen::Quaterniond& orientation_torso_controller) {
  Eigen::Quaterniond q;
  const VrInputStatus status = check(position_torso_controller_m, orientation_torso_controller, q);
  if (status != VrInputStatus::kAccepted || !engaged_)
    return status;
  target_position_m_.noalias() =
      hand_at_press_m_ +
      parameters_.translation_scale * (position_torso_controller_m - controller_at_press_m_);
  target_orientation_ =
      (q * controller_orientation_at_press_.conjugate() * hand_orientation_at_press_).normalized();
  clampTarget();
  return status;
}

void VrController::releaseTrigger() {
  engaged_ = false;
}

void VrController::toggleHand() {
  closed_goal_ = !closed_goal_;
}

VrInputStatus VrController::apply(const VrControllerInput& input) {
  VrInputStatus worst = VrInputStatus::kAccepted;
  if (input.presses != applied_presses_) {
    applied_presses_ = input.presses;
    const VrInputStatus s = pressTrigger(input.position_at_press_m, input.orientation_at_press);
    if (s != VrInputStatus::kAccepted)
      worst = s;
  }
  if (engaged_) {
    const VrInputStatus s = moveController(input.position_m, input.orientation);
    if (s != VrInputStatus::kAccepted)
      worst = s;
  }
  if (!input.trigger_held)
    releaseTrigger();
  if (input.toggles != applied_toggles_) {
    if ((input.toggles - applied_toggles_) % 2 == 1)
      toggleHand();
    applied_toggles_ = input.toggles;
  }
  return worst;
}

void VrController::update(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0)
    return;
  // Position: the velocity heads for the target at the speed from which the acceleration bound
  // still stops it there (and at most max_linear_velocity), and changes by at most
  // max_linear_acceleration * dt per tick.
  const Eigen::Vector3d error_m = target_position_m_ - command_position_m_;
  const double distance_m = error_m.norm();
  const double a_max = parameters_.max_linear_acceleration_m_per_s2;
  const double max_dv = a_max * dt_s;
  if (distance_m <= max_dv * dt_s &&
      command_velocity_m_per_s_.norm() <= max_dv) {  // arrived and slow: settle on the target
    command_position_m_ = target_position_m_;
    command_velocity_m_per_s_.setZero();
  } else {
    // The discrete stopping speed: n ticks of braking by max_dv each cover n (n + 1) / 2 max_dv
    // dt, so from distance d the speed is n max_dv with n (n + 1) / 2 = d / (max_dv dt).
    const double n = std::sqrt(0.25 + 2.0 * distance_m / (max_dv * dt_s)) - 0.5;
    const double speed = std::min(parameters_.max_linear_velocity_m_per_s, n * max_dv);
    const Eigen::Vector3d wanted =
        distance_m > 0.0 ? ((speed / distance_m) * error_m).eval() : Eigen::Vector3d::Zero();
    Eigen::Vector3d dv = wanted - command_velocity_m_per_s_;
    const double dv_norm = dv.norm();
    if (dv_norm > max_dv)
      dv *= max_dv / dv_norm;
    command_velocity_m_per_s_ += dv;
    const Eigen::Vector3d step = command_velocity_m_per_s_ * dt_s;
    // Never past the target along the line to it.
    if (step.dot(error_m) >= distance_m * distance_m && distance_m > 0.0) {
      command_position_m_ = target_position_m_;
      command_velocity_m_per_s_ = error_m / dt_s;
    } else {
      command_position_m_ += step;
    }
  }
  // Orientation: at most max_angular_velocity * dt along the shortest arc.
  const double angle_rad = command_orientation_.angularDistance(target_orientation_);
  const double max_turn_rad = parameters_.max_angular_velocity_rad_per_s * dt_s;
  if (angle_rad <= max_turn_rad)
    command_orientation_ = target_orientation_;
  else
    command_orientation_ =
        command_orientation_.slerp(max_turn_rad / angle_rad, target_orientation_).normalized();
  // Hand: the closure ramps toward its goal; the readings lie between the two set poses.
  const double goal = closed_goal_ ? 1.0 : 0.0;
  const double max_change = dt_s / parameters_.hand_transition_s;
  closure_ += std::clamp(goal - closure_, -max_change, max_change);
  glove_rad_.noalias() = parameters_.open_glove_rad +
                         closure_ * (parameters_.closed_glove_rad - parameters_.open_glove_rad);
}

}  // namespace control
}  // namespace avatar_telemanip
