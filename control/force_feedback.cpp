#include "avatar_telemanip/control/force_feedback.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace {

// Scales v so that its norm is at most max_norm.
template <typename Derived>
void boundNorm(Eigen::MatrixBase<Derived>& v, double max_norm) {
  const double norm = v.norm();
  if (norm > max_norm) {
    v *= max_norm / norm;
  }
}

// The display filter's cut-off. Without one (0) the filter is bypassed but keeps following the
// wrench, so a cut-off tuned in later starts from the current wrench, without a jump.
double displayCutoff(const ForceFeedbackParams& p) {
  return p.sensor_cutoff_hz > 0.0 ? p.sensor_cutoff_hz : 0.25 / p.period_s;
}

}  // namespace

void ForceFeedbackParams::validate() const {
  const char* o = "ForceFeedbackParams";
  require(finitePositive(period_s), o, "period_s", "finite and > 0 [s]");
  require(finiteIn(feedback_gain, 0.0, 10.0), o, "feedback_gain", "in [0, 10]");
  require(finiteIn(torque_scale, 0.0, 1.0), o, "torque_scale", "in [0, 1]");
  require(finitePositive(diff_cutoff_hz) && diff_cutoff_hz < 0.5 / period_s, o, "diff_cutoff_hz",
          "in (0, 0.5 / period_s) [Hz]");
  require(std::isfinite(sensor_cutoff_hz) && sensor_cutoff_hz >= 0.0 &&
              sensor_cutoff_hz < 0.5 / period_s,
          o, "sensor_cutoff_hz", "0 (none) or in (0, 0.5 / period_s) [Hz]");
  require(std::isfinite(diff_deadband_n) && diff_deadband_n >= 0.0, o, "diff_deadband_n",
          "finite and >= 0 [N]");
  require(finitePositive(max_force_n), o, "max_force_n", "finite and > 0 [N]");
  require(finitePositive(max_torque_nm), o, "max_torque_nm", "finite and > 0 [Nm]");
}

ForceFeedback::ForceFeedback(const ForceFeedbackParams& params)
    : params_(validated(params)),
      panda_force_filter_(params.diff_cutoff_hz, params.period_s),
      sensor_force_filter_(params.diff_cutoff_hz, params.period_s),
      display_filter_(displayCutoff(params), params.period_s) {}

void ForceFeedback::setParams(const ForceFeedbackParams& params) {
  params.validate();
  if (params.period_s != params_.period_s) {
    throw std::invalid_argument("ForceFeedbackParams.period_s cannot change after construction");
  }
  panda_force_filter_.setCutoff(params.diff_cutoff_hz);
  sensor_force_filter_.setCutoff(params.diff_cutoff_hz);
  display_filter_.setCutoff(displayCutoff(params));
  params_ = params;
}

void ForceFeedback::reset(const Vector6d& sensor_wrench_in_hand,
                          const Vector6d& panda_wrench_in_hand) {
  sensor_force_filter_.reset(Eigen::Vector3d(sensor_wrench_in_hand.head<3>()));
  panda_force_filter_.reset(Eigen::Vector3d(panda_wrench_in_hand.head<3>()));
  display_filter_.reset(sensor_wrench_in_hand);
}

void ForceFeedback::update(const Vector6d& sensor_wrench_in_hand,
                           const Vector6d& panda_wrench_in_hand,
                           const Jacobian6x7& body_jacobian,
                           ForceFeedbackOutput& out) {
  // Eq. (3): the part of the arm's estimate the wrist sensor does not see (lower-arm contacts).
  const Eigen::Vector3d& panda_lp = panda_force_filter_.update(panda_wrench_in_hand.head<3>());
  const Eigen::Vector3d& sensor_lp = sensor_force_filter_.update(sensor_wrench_in_hand.head<3>());
  out.f_diff_n.setZero();
  if (params_.diff_enabled) {
    const Eigen::Vector3d raw = panda_lp - sensor_lp;
    const double norm = raw.norm();
    if (norm > params_.diff_deadband_n) {
      out.f_diff_n = raw * ((norm - params_.diff_deadband_n) / norm);
    }
  }
  out.observed_force_n = sensor_wrench_in_hand.head<3>() + out.f_diff_n;

  // Eq. (4): tau_f = tau_sensor + tau_diff, both through the operator's body Jacobian.
  const Vector6d& displayed = display_filter_.update(sensor_wrench_in_hand);
  Vector6d sensor_wrench =
      params_.feedback_gain * (params_.sensor_cutoff_hz > 0.0 ? displayed : sensor_wrench_in_hand);
  sensor_wrench.tail<3>() *= params_.torque_scale;
  Eigen::Vector3d diff_force = params_.feedback_gain * out.f_diff_n;
  // Bound the displayed force (sensor + diff together) and torque, keeping their directions.
  const double force_norm = (sensor_wrench.head<3>() + diff_force).norm();
  if (force_norm > params_.max_force_n) {
    const double scale = params_.max_force_n / force_norm;
    sensor_wrench.head<3>() *= scale;
    diff_force *= scale;
  }
  auto torque = sensor_wrench.tail<3>();
  boundNorm(torque, params_.max_torque_nm);

  out.wrench_in_hand = sensor_wrench;
  out.wrench_in_hand.head<3>() += diff_force;
  out.tau_sensor_nm.noalias() = body_jacobian.transpose() * sensor_wrench;
  out.tau_diff_nm.noalias() = body_jacobian.topRows<3>().transpose() * diff_force;
  out.tau_f_nm = out.tau_sensor_nm + out.tau_diff_nm;
}

}  // namespace control
}  // namespace avatar_telemanip
