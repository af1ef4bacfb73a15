#include "avatar_telemanip/control/torque_output_stage.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace control {

TorqueOutputStage::TorqueOutputStage(const Vector7d& effort_limit_nm, double max_step_nm,
                                     double decay_time_s, double period_s)
    : effort_limit_nm_(effort_limit_nm),
      max_step_nm_(max_step_nm),
      decay_time_s_(decay_time_s),
      period_s_(period_s) {
  if (!effort_limit_nm.allFinite() || !(effort_limit_nm.array() > 0.0).all())
    throw std::invalid_argument("TorqueOutputStage: effort limits must be finite and > 0 [Nm]");
  if (!(std::isfinite(max_step_nm) && max_step_nm > 0.0))
    throw std::invalid_argument("TorqueOutputStage: max_step_nm = " + std::to_string(max_step_nm) +
                                " must be finite and > 0 [Nm per tick]");
  if (!(std::isfinite(decay_time_s) && decay_time_s > 0.0))
    throw std::invalid_argument("TorqueOutputStage: decay_time_s = " +
                                std::to_string(decay_time_s) + " must be finite and > 0 [s]");
  if (!(std::isfinite(period_s) && period_s > 0.0))
    throw std::invalid_argument("TorqueOutputStage: period_s = " + std::to_string(period_s) +
                                " must be finite and > 0 [s]");
}

const Vector7d& TorqueOutputStage::limit(const Vector7d& target_nm) {
  bool limited = false;
  for (int j = 0; j < kArmDof; ++j) {
    double target = std::isfinite(target_nm[j]) ? target_nm[j] : last_nm_[j];
    target = std::min(effort_limit_nm_[j], std::max(-effort_limit_nm_[j], target));
    const double step = target - last_nm_[j];
    if (step > max_step_nm_) {
      last_nm_[j] += max_step_nm_;
      limited = true;
    } else if (step < -max_step_nm_) {
      last_nm_[j] -= max_step_nm_;
      limited = true;
    } else {
      last_nm_[j] = target;
    }
  }
  if (limited)
    ++limited_ticks_;
  return last_nm_;
}

const Vector7d& TorqueOutputStage::apply(const Vector7d& target_nm) {
  in_fault_ = false;
  return limit(target_nm);
}

const Vector7d& TorqueOutputStage::hold() {
  if (!in_fault_) {
    in_fault_ = true;
    fault_ticks_ = 0;
    fault_start_nm_ = last_nm_;
  }
  ++fault_ticks_;
  const double elapsed_s = static_cast<double>(fault_ticks_) * period_s_;
  const double factor = std::max(0.0, 1.0 - elapsed_s / decay_time_s_);
  return limit(factor * fault_start_nm_);
}

void TorqueOutputStage::reset() {
  in_fault_ = false;
  last_nm_.setZero();
}

}  // namespace control
}  // namespace avatar_telemanip
