#include "avatar_telemanip/control/oscillation_observer.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace {

constexpr const char* kOwner = "OscillationObserverParams";

// Complex product written out: std::complex's operator* guards against NaN/inf products with a
// library call; the operands here are always finite.
inline std::complex<double> multiply(const std::complex<double>& a, const std::complex<double>& b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

}  // namespace

void OscillationObserverParams::validate() const {
  if (dft_size < 16 || dft_size > 65536)
    invalidValue(kOwner, "dft_size", dft_size, "in [16, 65536]");
  if (bin < 1 || bin > dft_size / 2 - 1) {
    std::ostringstream range;
    range << "in [1, dft_size / 2 - 1 = " << dft_size / 2 - 1 << "]";
    invalidValue(kOwner, "bin", bin, range.str());
  }
  if (!(std::isfinite(amplitude_min) && amplitude_min >= 0.0)) {
    invalidValue(kOwner, "amplitude_min", amplitude_min, "finite and >= 0");
  }
  if (!(std::isfinite(amplitude_max) && amplitude_max > amplitude_min)) {
    std::ostringstream range;
    range << "finite and > amplitude_min = " << amplitude_min;
    invalidValue(kOwner, "amplitude_max", amplitude_max, range.str());
  }
  if (!(std::isfinite(period_s) && period_s > 0.0 && period_s <= 1.0)) {
    invalidValue(kOwner, "period_s", period_s, "in (0, 1] [s]");
  }
  if (!finitePositive(fall_time_s)) {
    invalidValue(kOwner, "fall_time_s", fall_time_s, "finite and > 0 [s]");
  }
  if (!finitePositive(rise_time_s)) {
    invalidValue(kOwner, "rise_time_s", rise_time_s, "finite and > 0 [s]");
  }
}

OscillationObserver::OscillationObserver(const OscillationObserverParams& params)
    : params_(validated(params)),
      beta_limiter_(ScalarRateLimiter::ratePerTick(1.0, params.rise_time_s, params.period_s),
                    ScalarRateLimiter::ratePerTick(1.0, params.fall_time_s, params.period_s),
                    1.0) {
  allocate();
}

void OscillationObserver::allocate() {
  const int n = params_.dft_size;
  twiddle_.resize(n);
  for (int m = 0; m < n; ++m) {
    const double angle = -2.0 * M_PI * static_cast<double>(m) / n;
    twiddle_[m] = {std::cos(angle), std::sin(angle)};
  }
  samples_.setZero(kAxes, n);
  reset();
}

void OscillationObserver::reset() {
  samples_.setZero();
  next_slot_ = 0;
  last_valid_force_n_.setZero();
  rejected_samples_ = 0;
  updates_ = 0;
  beta_limiter_.reset(1.0);
  recomputeFromSamples();
  refreshOutputs();
}

void OscillationObserver::applyRates() {
  beta_limiter_.setRates(
      ScalarRateLimiter::ratePerTick(1.0, params_.rise_time_s, params_.period_s),
      ScalarRateLimiter::ratePerTick(1.0, params_.fall_time_s, params_.period_s));
}

void OscillationObserver::setParams(const OscillationObserverParams& params) {
  params.validate();
  const bool size_changed = params.dft_size != params_.dft_size;
  const bool bin_changed = params.bin != params_.bin;
  params_ = params;
  applyRates();
  if (size_changed) {
    const double beta = beta_limiter_.value();
    allocate();
    beta_limiter_.reset(beta);
  } else if (bin_changed) {
    recomputeFromSamples();
    refreshOutputs();
  }
}

void OscillationObserver::recomputeFromSamples() {
  const std::int64_t n = params_.dft_size;
  tap_bins_[0] = params_.bin - 1;
  tap_bins_[1] = params_.bin;
  tap_bins_[2] = params_.bin + 1;
  for (int tap = 0; tap < kTaps; ++tap) {
    tap_index_[tap] =
        static_cast<int>((tap_bins_[tap] * static_cast<std::int64_t>(next_slot_)) % n);
    for (int axis = 0; axis < kAxes; ++axis) {
      std::complex<double> running = 0.0;
      std::complex<double> block = 0.0;
      for (std::int64_t slot = 0; slot < n; ++slot) {
        const std::complex<double> term =
            samples_(axis, slot) * twiddle_[static_cast<std::size_t>((tap_bins_[tap] * slot) % n)];
        running += term;
        if (slot < next_slot_)
          block += term;
      }
      running_[axis][tap] = running;
      block_[axis][tap] = block;
    }
  }
}

double OscillationObserver::update(const Eigen::Vector3d& force_n) {
  ++updates_;
  Eigen::Vector3d x = force_n;
  bool rejected = false;
  for (int axis = 0; axis < kAxes; ++axis) {
    if (std::isfinite(x[axis]) && std::abs(x[axis]) <= kMaxAbsForceN) {
      last_valid_force_n_[axis] = x[axis];
    } else {
      x[axis] = last_valid_force_n_[axis];
      rejected = true;
    }
  }
  if (rejected)
    ++rejected_samples_;

  const int slot = next_slot_;
  for (int axis = 0; axis < kAxes; ++axis) {
    const double delta = x[axis] - samples_(axis, slot);
    samples_(axis, slot) = x[axis];
    for (int tap = 0; tap < kTaps; ++tap) {
      const std::complex<double>& w = twiddle_[tap_index_[tap]];
      running_[axis][tap] += delta * w;
      block_[axis][tap] += x[axis] * w;
    }
  }

  const int n = params_.dft_size;
  if (slot == n - 1) {
    // The block sums now hold the direct DFT of exactly the current window: resynchronise.
    for (int axis = 0; axis < kAxes; ++axis) {
      for (int tap = 0; tap < kTaps; ++tap) {
        running_[axis][tap] = block_[axis][tap];
        block_[axis][tap] = 0.0;
      }
    }
    next_slot_ = 0;
    for (int tap = 0; tap < kTaps; ++tap)
      tap_index_[tap] = 0;
  } else {
    next_slot_ = slot + 1;
    for (int tap = 0; tap < kTaps; ++tap) {
      tap_index_[tap] += tap_bins_[tap];
      if (tap_index_[tap] >= n)
        tap_index_[tap] -= n;
    }
  }

  refreshOutputs();
  return beta_limiter_.update(1.0 - v_);
}

std::complex<double> OscillationObserver::alignedBin(int axis, int tap) const {
  // The oldest sample sits in slot next_slot_; X = Y W^(-k o), tap_index_ = (k o) mod N.
  return multiply(running_[axis][tap], std::conj(twiddle_[tap_index_[tap]]));
}

std::complex<double> OscillationObserver::windowedBin(int axis) const {
  if (axis < 0 || axis >= kAxes)
    return 0.0;
  return 0.5 * alignedBin(axis, 1) - 0.25 * (alignedBin(axis, 0) + alignedBin(axis, 2));
}

std::complex<double> OscillationObserver::rawBin(int axis, int offset) const {
  if (axis < 0 || axis >= kAxes || offset < -1 || offset > 1)
    return 0.0;
  return alignedBin(axis, offset + 1);
}

void OscillationObserver::refreshOutputs() {
  for (int axis = 0; axis < kAxes; ++axis)
    bin_amplitudes_[axis] = std::abs(windowedBin(axis));
  amplitude_norm_ = bin_amplitudes_.norm();
  const double scaled =
      (amplitude_norm_ - params_.amplitude_min) / (params_.amplitude_max - params_.amplitude_min);
  v_ = std::clamp(scaled, 0.0, 1.0);
}

}  // namespace control
}  // namespace avatar_telemanip
