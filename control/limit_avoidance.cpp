#include "avatar_telemanip/control/limit_avoidance.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace control {

namespace {

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("LimitAvoidance: " + what);
}

// gamma (1/d - 1/t) inside the zone (d < t), 0 outside, at most `clamp`; d <= 0 gives the clamp.
inline double hyperbolicTerm(double gain, double distance, double threshold, double clamp) {
  if (distance >= threshold || gain == 0.0)
    return 0.0;
  if (distance <= 0.0)
    return clamp;
  return std::min(gain * (1.0 / distance - 1.0 / threshold), clamp);
}

}  // namespace

void LimitAvoidanceParams::validate() const {
  std::ostringstream msg;
  if (!(std::isfinite(position_threshold_rad) && position_threshold_rad > 0.0 &&
        position_threshold_rad <= 1.0)) {
    msg << "position_threshold_rad = " << position_threshold_rad << " must be in (0, 1] [rad]";
  } else if (!(std::isfinite(velocity_threshold_rad_per_s) && velocity_threshold_rad_per_s > 0.0 &&
               velocity_threshold_rad_per_s <= 10.0)) {
    msg << "velocity_threshold_rad_per_s = " << velocity_threshold_rad_per_s
        << " must be in (0, 10] [rad/s]";
  } else if (!(std::isfinite(max_torque_nm) && max_torque_nm > 0.0)) {
    msg << "max_torque_nm = " << max_torque_nm << " must be finite and > 0 [Nm]";
  } else {
    for (int i = 0; i < kArmDof; ++i) {
      if (!(std::isfinite(position_gain[i]) && position_gain[i] >= 0.0)) {
        msg << "position_gain[" << i << "] = " << position_gain[i]
            << " must be finite and >= 0 [Nm rad]";
        break;
      }
      if (!(std::isfinite(velocity_gain[i]) && velocity_gain[i] >= 0.0)) {
        msg << "velocity_gain[" << i << "] = " << velocity_gain[i]
            << " must be finite and >= 0 [Nm rad/s]";
        break;
      }
    }
  }
  if (!msg.str().empty())
    throw std::invalid_argument("LimitAvoidanceParams: " + msg.str());
}

LimitAvoidance::LimitAvoidance(const LimitAvoidanceParams& params,
                               const Vector7d& lower_rad,
                               const Vector7d& upper_rad,
                               const Vector7d& max_velocity_rad_per_s)
    : params_(params),
      lower_rad_(lower_rad),
      upper_rad_(upper_rad),
      max_velocity_rad_per_s_(max_velocity_rad_per_s) {
  params.validate();
  checkLimits(params);
}

void LimitAvoidance::checkLimits(const LimitAvoidanceParams& params) const {
  for (int i = 0; i < kArmDof; ++i) {
    std::ostringstream msg;
    msg << "joint " << i + 1 << ": ";
    if (!std::isfinite(lower_rad_[i]) || !std::isfinite(upper_rad_[i])) {
      msg << "position limits [" << lower_rad_[i] << ", " << upper_rad_[i] << "] must be finite";
      invalid(msg.str());
    }
    if (!(upper_rad_[i] - lower_rad_[i] > 2.0 * params.position_threshold_rad)) {
      msg << "range upper - lower = " << upper_rad_[i] - lower_rad_[i]
          << " rad must exceed 2 * position_threshold_rad = "
          << 2.0 * params.position_threshold_rad;
      invalid(msg.str());
    }
    if (!(std::isfinite(max_velocity_rad_per_s_[i]) &&
          max_velocity_rad_per_s_[i] > params.velocity_threshold_rad_per_s)) {
      msg << "max velocity " << max_velocity_rad_per_s_[i]
          << " rad/s must be finite and exceed velocity_threshold_rad_per_s = "
          << params.velocity_threshold_rad_per_s;
      invalid(msg.str());
    }
  }
}

void LimitAvoidance::setParams(const LimitAvoidanceParams& params) {
  params.validate();
  checkLimits(params);
  params_ = params;
}

bool LimitAvoidance::compute(const Vector7d& q,
                             const Vector7d& qd,
                             LimitAvoidanceOutput& out,
                             double velocity_share) const {
  if (!q.allFinite() || !qd.allFinite()) {
    out.torque_nm.setZero();
    out.alpha.setZero();
    out.position_distance_rad.setZero();
    out.velocity_distance_rad_per_s.setZero();
    return false;
  }
  const double t_p = params_.position_threshold_rad;
  const double t_v = params_.velocity_threshold_rad_per_s;
  const double clamp = params_.max_torque_nm;
  // A non-finite share counts as the full velocity part (the safe side).
  const double share = std::isfinite(velocity_share) ? std::clamp(velocity_share, 0.0, 1.0) : 1.0;
  for (int i = 0; i < kArmDof; ++i) {
    // Eq. (5): position part, away from the nearer limit.
    const double to_lower = q[i] - lower_rad_[i];
    const double to_upper = upper_rad_[i] - q[i];
    const bool lower_is_nearer = to_lower <= to_upper;
    const double d_p = lower_is_nearer ? to_lower : to_upper;
    const double position_term =
        (lower_is_nearer ? 1.0 : -1.0) * hyperbolicTerm(params_.position_gain[i], d_p, t_p, clamp);
    // Velocity part, against the motion.
    const double d_v = max_velocity_rad_per_s_[i] - std::abs(qd[i]);
    const double velocity_term = share * (qd[i] >= 0.0 ? -1.0 : 1.0) *
                                 hyperbolicTerm(params_.velocity_gain[i], d_v, t_v, clamp);
    const double d_v_weighed = share * d_v + (1.0 - share) * t_v;
    // Eq. (6).
    out.torque_nm[i] = std::clamp(position_term + velocity_term, -clamp, clamp);
    // Eq. (7).
    out.alpha[i] = std::clamp(2.0 * std::min(d_p / t_p, d_v_weighed / t_v) - 1.0, 0.0, 1.0);
    out.position_distance_rad[i] = d_p;
    out.velocity_distance_rad_per_s[i] = d_v;
  }
  return true;
}

}  // namespace control
}  // namespace avatar_telemanip
