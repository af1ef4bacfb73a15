#include "avatar_telemanip/plant/butterworth_filter.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

template <int N>
ButterworthFilter<N>::ButterworthFilter(double cutoff_hz, double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    std::ostringstream msg;
    msg << "ButterworthFilter: period_s = " << period_s << " must be finite and > 0 [s]";
    throw std::invalid_argument(msg.str());
  }
  if (!(std::isfinite(cutoff_hz) && cutoff_hz > 0.0 && cutoff_hz < 0.5 / period_s)) {
    std::ostringstream msg;
    msg << "ButterworthFilter: cutoff_hz = " << cutoff_hz << " outside (0, " << 0.5 / period_s
        << ") [Hz]";
    throw std::invalid_argument(msg.str());
  }
  const double k = std::tan(M_PI * cutoff_hz * period_s);
  const double q = 1.0 / std::sqrt(2.0);
  const double norm = 1.0 / (1.0 + k / q + k * k);
  b0_ = k * k * norm;
  b1_ = 2.0 * b0_;
  b2_ = b0_;
  a1_ = 2.0 * (k * k - 1.0) * norm;
  a2_ = (1.0 - k / q + k * k) * norm;
  reset();
}

template <int N>
void ButterworthFilter<N>::reset(const Vector& value) {
  // Steady state of the transposed direct form II for a constant input u (unit DC gain, y = u).
  y_ = value.allFinite() ? value : Vector::Zero();
  z2_ = (b2_ - a2_) * y_;
  z1_ = (b1_ - a1_) * y_ + z2_;
}

template <int N>
const typename ButterworthFilter<N>::Vector& ButterworthFilter<N>::update(const Vector& x) {
  if (!x.allFinite()) {
    ++rejected_samples_;
    return y_;
  }
  y_ = b0_ * x + z1_;
  z1_ = b1_ * x - a1_ * y_ + z2_;
  z2_ = b2_ * x - a2_ * y_;
  return y_;
}

template class ButterworthFilter<3>;
template class ButterworthFilter<6>;

}  // namespace plant
}  // namespace avatar_telemanip
