// A wrist force/torque sensor as a separate device (ROS-free), after the OnRobot HEX-E of the
// paper: it samples the true wrench across its mount every simulation tick, low-pass filters it
// on the sensor side (15 Hz), and publishes every other tick (500 Hz) the filtered wrench plus a
// constant bias and white noise. The weight of what is mounted on it is part of the true wrench
// (the simulator computes the mount's reaction, gravity and inertia of the distal bodies
// included), so a raw sample is what a real sensor gives before calibration.
//
// Sign and frame: the wrench that the distal side (tool, hand, and whatever touches them)
// exerts on the robot side, [force (3) N; torque (3) Nm] about the sensor origin, in the sensor
// frame. A tool of mass m at rest reads force m g (pointing down in the world).
//
// Noise: a seeded xoshiro256** generator with Box-Muller, so a seed gives the same samples on
// every machine and standard library.
//
// Real time: update() allocates nothing.
#pragma once

#include <array>
#include <cstdint>

#include "avatar_telemanip/plant/butterworth_filter.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace plant {

struct FtSensorParameters {
  double tick_period_s = kControlPeriodS;  // [s] simulation tick at which update() is called
  double sample_rate_hz = 500.0;           // [Hz] published rate; a divisor of 1 / tick_period_s
  double cutoff_hz = 15.0;                 // [Hz] sensor-side low-pass (2nd-order Butterworth)
  Eigen::Vector3d bias_force_n{1.2, -0.8, 2.5};       // [N] constant offset
  Eigen::Vector3d bias_torque_nm{0.04, -0.06, 0.02};  // [Nm] constant offset
  double noise_force_std_n = 0.05;                    // [N] white noise on each force axis
  double noise_torque_std_nm = 0.002;                 // [Nm] white noise on each torque axis
  std::uint64_t seed = 1;

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

class FtSensorModel {
 public:
  explicit FtSensorModel(const FtSensorParameters& parameters = {});

  /// One simulation tick with the true wrench across the mount [N, Nm] in the sensor frame.
  /// Returns true on the ticks that publish a new sample (every other tick at 500 Hz, the first
  /// call included).
  bool update(const Vector6d& true_wrench_in_sensor);
  /// The latest published sample (raw: filtered wrench + bias + noise) [N, Nm].
  const Vector6d& sample() const { return sample_; }
  /// The filtered true wrench behind the latest sample, without bias and noise [N, Nm].
  const Vector6d& filteredTrueWrench() const { return filtered_at_sample_; }
  /// Number of samples published so far.
  std::uint64_t sampleCount() const { return sample_count_; }

  const FtSensorParameters& parameters() const { return parameters_; }
  /// Restarts filter, decimation and noise from the seed; the next update() starts the filter
  /// at rest at its input.
  void reset();

 private:
  double gaussian();

  FtSensorParameters parameters_;
  int decimation_ = 2;
  ButterworthFilter<6> filter_;  // sensor side, on the true wrench
  Vector6d sample_ = Vector6d::Zero();
  Vector6d filtered_at_sample_ = Vector6d::Zero();
  bool started_ = false;
  std::uint64_t tick_ = 0;
  std::uint64_t sample_count_ = 0;
  std::array<std::uint64_t, 4> rng_{};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace plant
}  // namespace avatar_telemanip
