#include "avatar_telemanip/control/goal_limiter.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "avatar_telemanip/control/cartesian_impedance.h"

namespace avatar_telemanip {
namespace control {
namespace {

void requireIn(const char* name, double value, double lo, double hi, const char* unit) {
  if (!(std::isfinite(value) && value > lo && value <= hi)) {
    std::ostringstream s;
    s << "GoalLimiterParameters." << name << " = " << value << " must be in (" << lo << ", " << hi
      << "] " << unit;
    throw std::invalid_argument(s.str());
  }
}

void clampNorm(Eigen::Vector3d& v, double max_norm) {
  const double n = v.norm();
  if (n > max_norm)
    v *= max_norm / n;
}

}  // namespace

void GoalLimiterParameters::validate() const {
  requireIn("max_speed_m_per_s", max_speed_m_per_s, 0.0, 1.7, "m/s (the Panda's Cartesian limit)");
  requireIn("max_acceleration_m_per_s2", max_acceleration_m_per_s2, 0.0, 13.0,
            "m/s^2 (the Panda's Cartesian limit)");
  requireIn("max_angular_speed_rad_per_s", max_angular_speed_rad_per_s, 0.0, 2.5,
            "rad/s (the Panda's Cartesian limit)");
  requireIn("max_angular_acceleration_rad_per_s2", max_angular_acceleration_rad_per_s2, 0.0, 25.0,
            "rad/s^2 (the Panda's Cartesian limit)");
  requireIn("catch_up_speed_m_per_s", catch_up_speed_m_per_s, 0.0, max_speed_m_per_s,
            "m/s (max_speed_m_per_s)");
  requireIn("catch_up_acceleration_m_per_s2", catch_up_acceleration_m_per_s2, 0.0,
            max_acceleration_m_per_s2, "m/s^2 (max_acceleration_m_per_s2)");
  requireIn("catch_up_angular_speed_rad_per_s", catch_up_angular_speed_rad_per_s, 0.0,
            max_angular_speed_rad_per_s, "rad/s (max_angular_speed_rad_per_s)");
  requireIn("catch_up_angular_acceleration_rad_per_s2", catch_up_angular_acceleration_rad_per_s2,
            0.0, max_angular_acceleration_rad_per_s2,
            "rad/s^2 (max_angular_acceleration_rad_per_s2)");
  requireIn("catch_tolerance_m", catch_tolerance_m, 0.0, 0.01, "m");
  requireIn("catch_tolerance_rad", catch_tolerance_rad, 0.0, 0.1, "rad");
}

GoalLimiter::GoalLimiter(const GoalLimiterParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  translation_.pass_speed = parameters_.max_speed_m_per_s;
  translation_.max_speed = parameters_.catch_up_speed_m_per_s;
  translation_.max_acceleration = parameters_.catch_up_acceleration_m_per_s2;
  translation_.tolerance = parameters_.catch_tolerance_m;
  rotation_.pass_speed = parameters_.max_angular_speed_rad_per_s;
  rotation_.max_speed = parameters_.catch_up_angular_speed_rad_per_s;
  rotation_.max_acceleration = parameters_.catch_up_angular_acceleration_rad_per_s2;
  rotation_.tolerance = parameters_.catch_tolerance_rad;
}

void GoalLimiter::Channel::reset() {
  catching_up = false;
  velocity.setZero();
  acceleration.setZero();
  residual.setZero();
}

Eigen::Vector3d GoalLimiter::Channel::step(const Eigen::Vector3d& error,
                                           const Eigen::Vector3d& target_twist, double dt_s) {
  const Eigen::Vector3d previous_velocity = velocity;
  if (!catching_up) {
    if (error.norm() <= pass_speed * dt_s * (1.0 + 1e-9)) {
      velocity = error / dt_s;
      acceleration = (velocity - previous_velocity) / dt_s;
      residual.setZero();
      return error;
    }
    catching_up = true;  // with the goal's velocity, which then changes by catch-up steps
    residual = error - velocity * dt_s;  // the step beyond the goal's own motion
  }
  // The target's own velocity (bounded), and the gap that is left when the goal moves with the
  // target: the residual of the last tick.
  const Eigen::Vector3d gap = residual;
  Eigen::Vector3d target_velocity = target_twist.allFinite() ? target_twist : Eigen::Vector3d::Zero();
  clampNorm(target_velocity, pass_speed);
  Eigen::Vector3d desired = target_velocity;
  const double distance = gap.norm();
  if (distance > 0.0) {
    // The fastest closing speed from which the goal still stops within the gap, braking by
    // max_acceleration * dt per tick: s = a dt n with a dt^2 n (n + 1) / 2 = d (the discrete
    // form of sqrt(2 a d), which would overshoot by about a step).
    const double a_dt = max_acceleration * dt_s;
    const double n = std::sqrt(0.25 + 2.0 * distance / (a_dt * dt_s)) - 0.5;
    const double closing = std::min(a_dt * n, distance / dt_s);
    desired += (closing / distance) * gap;
  }
  // Closing at up to the catch-up speed relative to a moving target, never above the passing bound.
  clampNorm(desired, std::min(pass_speed, max_speed + target_velocity.norm()));
  Eigen::Vector3d change = desired - velocity;
  clampNorm(change, max_acceleration * dt_s);
  velocity += change;
  Eigen::Vector3d displacement = velocity * dt_s;
  residual = error - displacement;
  if (residual.norm() <= tolerance &&
      (velocity - target_velocity).norm() <= max_acceleration * dt_s * (1.0 + 1e-9)) {
    catching_up = false;  // caught: the rest of the tolerance in this step
    displacement = error;
    residual.setZero();
  }
  acceleration = (velocity - previous_velocity) / dt_s;
  return displacement;
}

void GoalLimiter::reset(const Eigen::Vector3d& position_m, const Eigen::Quaterniond& orientation) {
  position_m_ = position_m;
  orientation_ = orientation;
  translation_.reset();
  rotation_.reset();
}

bool GoalLimiter::update(const Eigen::Vector3d& target_position_m,
                         const Eigen::Quaterniond& target_orientation,
                         const Vector6d& target_twist, double dt_s) {
  if (!(dt_s > 0.0) || !target_position_m.allFinite() || !target_orientation.coeffs().allFinite())
    return translation_.catching_up || rotation_.catching_up;
  const Eigen::Vector3d dp = translation_.step(target_position_m - position_m_,
                                              target_twist.head<3>(), dt_s);
  if (translation_.catching_up)
    position_m_ += dp;
  else
    position_m_ = target_position_m;  // passing: the target itself, bit for bit
  const Eigen::Vector3d dr = rotation_.step(
      CartesianImpedance::orientationError(target_orientation, orientation_),
      target_twist.tail<3>(), dt_s);
  if (rotation_.catching_up) {
    const double angle = dr.norm();
    if (angle > 1e-15)
      orientation_ = Eigen::Quaterniond(Eigen::AngleAxisd(angle, dr / angle)) * orientation_;
    orientation_.normalize();
  } else {
    orientation_ = target_orientation;
  }
  return translation_.catching_up || rotation_.catching_up;
}

Vector6d GoalLimiter::twist() const {
  Vector6d t;
  t << translation_.velocity, rotation_.velocity;
  return t;
}

Vector6d GoalLimiter::acceleration() const {
  Vector6d a;
  a << translation_.acceleration, rotation_.acceleration;
  return a;
}

}  // namespace control
}  // namespace avatar_telemanip
