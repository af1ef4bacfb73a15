#include "avatar_telemanip/control/rate_limiter.h"

#include <cmath>
#include <utility>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace {

// Relative slack on the last step: absorbs the rounding of many repeated additions, so that a
// move of exactly n steps lands on its target at tick n and not at n + 1.
constexpr double kLastStepSlack = 1e-9;

void requirePositive(const char* name, double value) {
  if (!finitePositive(value))
    invalidValue("ScalarRateLimiter", name, value, "finite and > 0");
}

}  // namespace

ScalarRateLimiter::ScalarRateLimiter(double max_rise_per_tick,
                                     double max_fall_per_tick,
                                     double initial_value)
    : max_rise_per_tick_(max_rise_per_tick),
      max_fall_per_tick_(max_fall_per_tick),
      value_(std::isfinite(initial_value) ? initial_value : 0.0) {
  setRates(max_rise_per_tick, max_fall_per_tick);
}

double ScalarRateLimiter::ratePerTick(double range, double time_s, double period_s) {
  for (const auto& [name, value] : {std::pair<const char*, double>{"range", range},
                                    {"time_s", time_s},
                                    {"period_s", period_s}}) {
    if (!finitePositive(value))
      invalidValue("ScalarRateLimiter::ratePerTick", name, value, "finite and > 0");
  }
  return range * period_s / time_s;
}

double ScalarRateLimiter::update(double target) {
  if (!std::isfinite(target)) {
    ++rejected_targets_;
    return value_;
  }
  const double remaining = target - value_;
  if (remaining > 0.0) {
    value_ = remaining <= max_rise_per_tick_ * (1.0 + kLastStepSlack) ? target
                                                                      : value_ + max_rise_per_tick_;
  } else if (remaining < 0.0) {
    value_ = -remaining <= max_fall_per_tick_ * (1.0 + kLastStepSlack)
                 ? target
                 : value_ - max_fall_per_tick_;
  }
  return value_;
}

void ScalarRateLimiter::reset(double value) {
  if (std::isfinite(value))
    value_ = value;
}

void ScalarRateLimiter::setRates(double max_rise_per_tick, double max_fall_per_tick) {
  requirePositive("max_rise_per_tick", max_rise_per_tick);
  requirePositive("max_fall_per_tick", max_fall_per_tick);
  max_rise_per_tick_ = max_rise_per_tick;
  max_fall_per_tick_ = max_fall_per_tick;
}

}  // namespace control
}  // namespace avatar_telemanip
