#include "avatar_telemanip/plant/ft_sensor_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace plant {
namespace {

void require(bool ok, const std::string& name, double value, const std::string& range) {
  if (!ok)
    throw std::invalid_argument("FtSensorParameters." + name + " = " + std::to_string(value) +
                                " outside " + range);
}

std::uint64_t splitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

const FtSensorParameters& validated(const FtSensorParameters& parameters) {
  parameters.validate();
  return parameters;
}

}  // namespace

void FtSensorParameters::validate() const {
  require(tick_period_s > 0.0 && tick_period_s <= 0.01, "tick_period_s", tick_period_s,
          "(0, 0.01] s");
  const double tick_rate = 1.0 / tick_period_s;
  require(sample_rate_hz > 0.0 && sample_rate_hz <= tick_rate, "sample_rate_hz", sample_rate_hz,
          "(0, 1 / tick_period_s] Hz");
  const double ratio = tick_rate / sample_rate_hz;
  require(std::abs(ratio - std::round(ratio)) < 1e-9, "sample_rate_hz", sample_rate_hz,
          "divisors of 1 / tick_period_s");
  require(cutoff_hz > 0.0 && cutoff_hz < 0.45 * tick_rate, "cutoff_hz", cutoff_hz,
          "(0, 0.45 / tick_period_s) Hz");
  for (int i = 0; i < 3; ++i) {
    require(std::isfinite(bias_force_n[i]) && std::abs(bias_force_n[i]) <= 1000.0,
            "bias_force_n[" + std::to_string(i) + "]", bias_force_n[i], "[-1000, 1000] N");
    require(std::isfinite(bias_torque_nm[i]) && std::abs(bias_torque_nm[i]) <= 100.0,
            "bias_torque_nm[" + std::to_string(i) + "]", bias_torque_nm[i], "[-100, 100] Nm");
  }
  require(noise_force_std_n >= 0.0 && noise_force_std_n <= 100.0, "noise_force_std_n",
          noise_force_std_n, "[0, 100] N");
  require(noise_torque_std_nm >= 0.0 && noise_torque_std_nm <= 10.0, "noise_torque_std_nm",
          noise_torque_std_nm, "[0, 10] Nm");
}

FtSensorModel::FtSensorModel(const FtSensorParameters& parameters)
    : parameters_(validated(parameters)),
      filter_(parameters_.cutoff_hz, parameters_.tick_period_s) {
  decimation_ =
      static_cast<int>(std::lround(1.0 / (parameters_.tick_period_s * parameters_.sample_rate_hz)));
  reset();
}

void FtSensorModel::reset() {
  started_ = false;
  tick_ = 0;
  sample_count_ = 0;
  filter_.reset();
  sample_.setZero();
  filtered_at_sample_.setZero();
  std::uint64_t x = parameters_.seed;
  for (auto& word : rng_)
    word = splitMix64(x);
  has_spare_ = false;
  spare_ = 0.0;
}

double FtSensorModel::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  auto next = [this]() {
    // xoshiro256** (Blackman and Vigna), to a double in (0, 1).
    const std::uint64_t result = rotl(rng_[1] * 5, 7) * 9;
    const std::uint64_t t = rng_[1] << 17;
    rng_[2] ^= rng_[0];
    rng_[3] ^= rng_[1];
    rng_[1] ^= rng_[2];
    rng_[0] ^= rng_[3];
    rng_[2] ^= t;
    rng_[3] = rotl(rng_[3], 45);
    return (static_cast<double>(result >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  };
  const double u1 = next();
  const double u2 = next();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  spare_ = radius * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return radius * std::cos(2.0 * M_PI * u2);
}

bool FtSensorModel::update(const Vector6d& true_wrench_in_sensor) {
  if (!started_) {
    filter_.reset(true_wrench_in_sensor);  // start at rest at the input
    started_ = true;
  }
  const Vector6d& y = filter_.update(true_wrench_in_sensor);
  const bool publish = (tick_ % static_cast<std::uint64_t>(decimation_)) == 0;
  ++tick_;
  if (!publish)
    return false;
  filtered_at_sample_ = y;
  for (int i = 0; i < 3; ++i) {
    sample_[i] = y[i] + parameters_.bias_force_n[i] + parameters_.noise_force_std_n * gaussian();
    sample_[3 + i] =
        y[3 + i] + parameters_.bias_torque_nm[i] + parameters_.noise_torque_std_nm * gaussian();
  }
  ++sample_count_;
  return true;
}

}  // namespace plant
}  // namespace avatar_telemanip
