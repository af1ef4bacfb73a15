#include "avatar_telemanip/control/low_pass_filter.h"

#include <cmath>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace detail {

double lowPassAlpha(const char* owner, double cutoff_hz, double period_s) {
  if (!finitePositive(cutoff_hz))
    invalidValue(owner, "cutoff_hz", cutoff_hz, "finite and > 0 [Hz]");
  if (!finitePositive(period_s))
    invalidValue(owner, "period_s", period_s, "finite and > 0 [s]");
  return -std::expm1(-2.0 * M_PI * cutoff_hz * period_s);
}

}  // namespace detail

template class LowPassFilter<1>;
template class LowPassFilter<3>;
template class LowPassFilter<6>;
template class LowPassFilter<7>;
template class FilteredDerivative<7>;

}  // namespace control
}  // namespace avatar_telemanip
