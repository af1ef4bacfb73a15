#include "avatar_telemanip/system/joint_impedance_controller.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace system {

void JointImpedanceParams::validate() const {
  std::ostringstream msg;
  if (!(frequency_hz > 0.0 && frequency_hz <= 20.0)) {
    msg << "frequency_hz = " << frequency_hz << " must be in (0, 20] [Hz]";
  } else if (!(damping_ratio >= 0.3 && damping_ratio <= 3.0)) {
    msg << "damping_ratio = " << damping_ratio << " must be in [0.3, 3]";
  } else if (!(max_joint_speed_rad_per_s > 0.0 && max_joint_speed_rad_per_s <= 2.0)) {
    msg << "max_joint_speed_rad_per_s = " << max_joint_speed_rad_per_s
        << " must be in (0, 2] [rad/s]";
  } else if (!(std::isfinite(min_move_duration_s) && min_move_duration_s > 0.0)) {
    msg << "min_move_duration_s = " << min_move_duration_s << " must be finite and > 0 [s]";
  } else if (!(torque_rate_limit_nm_per_s > 0.0 && torque_rate_limit_nm_per_s <= 1000.0)) {
    msg << "torque_rate_limit_nm_per_s = " << torque_rate_limit_nm_per_s
        << " must be in (0, 1000] [Nm/s]";
  } else if (!(torque_limit_nm.allFinite() && torque_limit_nm.minCoeff() > 0.0 &&
               torque_limit_nm.maxCoeff() <= 87.0)) {
    msg << "torque_limit_nm = [" << torque_limit_nm.transpose() << "] must be in (0, 87] [Nm]";
  } else if (!(joint_limit_margin_rad >= 0.0 && joint_limit_margin_rad <= 0.5)) {
    msg << "joint_limit_margin_rad = " << joint_limit_margin_rad << " must be in [0, 0.5] [rad]";
  } else if (!(period_s > 0.0 && period_s <= 0.01)) {
    msg << "period_s = " << period_s << " must be in (0, 0.01] [s]";
  }
  if (!msg.str().empty())
    throw std::invalid_argument("JointImpedanceParams: " + msg.str());
}

JointImpedanceController::JointImpedanceController(const plant::ArmModel& model,
                                                   const JointImpedanceParams& params)
    : model_(model.clone()), params_(params), mass_(7, 7), coriolis_(7) {
  params_.validate();
  if (model_->dof() != kArmDof)
    throw std::invalid_argument("JointImpedanceController: the arm model has " +
                                std::to_string(model_->dof()) + " joints, 7 needed");
  mass_.setZero();
  coriolis_.setZero();
}

bool JointImpedanceController::withinMargin(const Vector7d& q) const {
  if (!q.allFinite())
    return false;
  const double margin = params_.joint_limit_margin_rad;
  for (int i = 0; i < kArmDof; ++i) {
    if (q[i] < model_->lowerLimits()[i] + margin || q[i] > model_->upperLimits()[i] - margin)
      return false;
  }
  return true;
}

bool JointImpedanceController::moveTo(const Vector7d& q_start, const Vector7d& q_goal) {
  return moveTo(q_start, q_goal, 0.0);
}

bool JointImpedanceController::moveTo(const Vector7d& q_start,
                                      const Vector7d& q_goal,
                                      double min_duration_s) {
  if (!q_start.allFinite() || !withinMargin(q_goal) || !std::isfinite(min_duration_s))
    return false;
  const double distance_rad = (q_goal - q_start).cwiseAbs().maxCoeff();
  // A minimum-jerk move of length d in time T peaks at 1.875 d / T.
  const double speed_limited_s = 1.875 * distance_rad / params_.max_joint_speed_rad_per_s;
  q_start_ = q_start;
  q_goal_ = q_goal;
  duration_s_ = std::max({params_.min_move_duration_s, speed_limited_s, min_duration_s});
  time_s_ = 0.0;
  started_ = true;
  return true;
}

void JointImpedanceController::hold(const Vector7d& q) {
  q_start_ = q;
  q_goal_ = q;
  duration_s_ = 0.0;
  time_s_ = 0.0;
  started_ = true;
}

JointControlStatus JointImpedanceController::update(const Vector7d& q,
                                                    const Vector7d& qd,
                                                    Vector7d& tau_nm) {
  if (!q.allFinite() || !qd.allFinite())
    return JointControlStatus::kNonFiniteState;
  if (model_->setState(q, qd, false) != plant::StateStatus::kOk)
    return JointControlStatus::kWrongSize;
  if (!started_)
    hold(q);

  // Minimum-jerk profile s(t) = 10 u^3 - 15 u^4 + 6 u^5, u = t / T.
  double s = 1.0, s_dot = 0.0, s_ddot = 0.0;
  if (duration_s_ > 0.0 && time_s_ < duration_s_) {
    const double u = time_s_ / duration_s_;
    const double t = duration_s_;
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    s_dot = u * u * (30.0 + u * (-60.0 + 30.0 * u)) / t;
    s_ddot = u * (60.0 + u * (-180.0 + 120.0 * u)) / (t * t);
  }
  const Vector7d delta = q_goal_ - q_start_;
  q_desired_.noalias() = q_start_ + s * delta;
  const Vector7d qd_desired = s_dot * delta;
  const Vector7d qdd_desired = s_ddot * delta;
  time_s_ = std::min(time_s_ + params_.period_s, std::max(duration_s_, 0.0));

  const double w = 2.0 * M_PI * params_.frequency_hz;
  const Vector7d acceleration =
      w * w * (q_desired_ - q) + 2.0 * params_.damping_ratio * w * (qd_desired - qd) + qdd_desired;
  model_->massMatrix(mass_);
  model_->coriolisTorques(coriolis_);
  Vector7d tau;
  tau.noalias() = mass_ * acceleration;
  tau += coriolis_;

  const double step_nm = params_.torque_rate_limit_nm_per_s * params_.period_s;
  for (int i = 0; i < kArmDof; ++i) {
    const double limited =
        std::clamp(tau[i], tau_previous_[i] - step_nm, tau_previous_[i] + step_nm);
    tau[i] = std::clamp(limited, -params_.torque_limit_nm[i], params_.torque_limit_nm[i]);
  }
  tau_previous_ = tau;
  tau_nm = tau;
  return JointControlStatus::kOk;
}

}  // namespace system
}  // namespace avatar_telemanip
