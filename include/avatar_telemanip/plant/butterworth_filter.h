// Second-order Butterworth low-pass filter of a fixed-size vector (ROS-free, allocation-free),
// discretised by the bilinear transform with pre-warping at the cut-off: the filter a wrist F/T
// sensor applies on its side (FtSensorModel, FtSensorParameters::cutoff_hz), and, in the
// controllers, the same filter for signals that must be delayed and smoothed as the sensor's are
// before they are compared with its readings.
//
// Starts from rest at zero (reset() with a value starts at that value, settled). A sample with a
// non-finite element is ignored: the output holds and rejectedSamples() counts it.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace avatar_telemanip {
namespace plant {

template <int N>
class ButterworthFilter {
  static_assert(N > 0, "ButterworthFilter needs a fixed size");

 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  /// Throws std::invalid_argument unless 0 < cutoff_hz < 0.5 / period_s and both are finite.
  ButterworthFilter(double cutoff_hz, double period_s);

  /// Settles the filter at `value` (its output and state as after an infinite constant input).
  void reset(const Vector& value = Vector::Zero());
  const Vector& update(const Vector& x);

  const Vector& value() const { return y_; }
  std::uint64_t rejectedSamples() const { return rejected_samples_; }

 private:
  double b0_, b1_, b2_, a1_, a2_;
  Vector z1_, z2_, y_;  // transposed direct form II state; output
  std::uint64_t rejected_samples_ = 0;
};

extern template class ButterworthFilter<3>;
extern template class ButterworthFilter<6>;

}  // namespace plant
}  // namespace avatar_telemanip
