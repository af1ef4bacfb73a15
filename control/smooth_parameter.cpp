#include "avatar_telemanip/control/smooth_parameter.h"

#include <cmath>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace detail {

double smoothingFactor(const char* owner, double time_constant_s, double period_s) {
  if (!(std::isfinite(time_constant_s) && time_constant_s >= 0.0))
    invalidValue(owner, "time_constant_s", time_constant_s, "finite and >= 0 [s]");
  if (!finitePositive(period_s))
    invalidValue(owner, "period_s", period_s, "finite and > 0 [s]");
  if (time_constant_s == 0.0)
    return 1.0;
  return -std::expm1(-period_s / time_constant_s);
}

}  // namespace detail

}  // namespace control
}  // namespace avatar_telemanip
