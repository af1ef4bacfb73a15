// Start-up tare of a wrist F/T sensor whose mounted load is known (from the URDF): while the arm
// stands still, the mean raw reading minus the load's weight and moment is the sensor's bias.
// One static pose suffices because the load is not estimated (the full least-squares calibration
// over several poses is control/ft_calibration.h).
//
// The tare refuses a window that is not still or not plausible, and starts over: a reading whose
// spread over the window (max - min of any axis, after the load) exceeds the stillness bound (a
// push or a knock while the arm stands braked), or a bias beyond the plausibility bound (a person
// leaning on the hand, a broken sensor). A refused push never becomes bias.
//
// Threading: one thread calls add() and result(). add() allocates nothing.
#pragma once

#include <Eigen/Core>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace station {

struct FtTareLimits {
  double max_force_spread_n = 1.0;     // [N] per axis over the window (sensor noise: ~0.1 N)
  double max_torque_spread_nm = 0.1;   // [Nm]
  double max_bias_force_n = 30.0;      // [N] per axis
  double max_bias_torque_nm = 3.0;     // [Nm] per axis
};

class FtTare {
 public:
  enum class Refusal { kNone, kNotStill, kImplausibleBias };
  /// samples: readings averaged [1, inf); the load: mass [kg], centre of mass in the sensor
  /// frame [m].
  FtTare(int samples, double load_mass_kg, const Eigen::Vector3d& load_com_in_sensor_m,
         const FtTareLimits& limits = {})
      : needed_(samples < 1 ? 1 : samples), limits_(limits) {
    result_.mass_kg = load_mass_kg;
    result_.com_in_sensor_m = load_com_in_sensor_m;
  }

  /// One raw sample with the gravity vector in the sensor frame [m/s^2] (toward the earth).
  /// Returns true once a still, plausible window was averaged (then result() holds the bias).
  bool add(const Vector6d& raw_wrench_in_sensor, const Eigen::Vector3d& gravity_in_sensor) {
    if (done())
      return true;
    if (!raw_wrench_in_sensor.allFinite() || !gravity_in_sensor.allFinite())
      return false;
    control::FtCalibrationResult load_only = result_;
    load_only.force_bias_n.setZero();
    load_only.torque_bias_nm.setZero();
    const Vector6d reading = raw_wrench_in_sensor - load_only.expectedWrench(gravity_in_sensor);
    if (count_ == 0) {
      min_ = reading;
      max_ = reading;
    }
    min_ = min_.cwiseMin(reading);
    max_ = max_.cwiseMax(reading);
    sum_ += reading;
    ++count_;
    const Vector6d spread = max_ - min_;
    if (spread.head<3>().maxCoeff() > limits_.max_force_spread_n ||
        spread.tail<3>().maxCoeff() > limits_.max_torque_spread_nm) {
      refuse(Refusal::kNotStill);
      return false;
    }
    if (count_ == needed_) {
      const Vector6d bias = sum_ / static_cast<double>(count_);
      if (bias.head<3>().cwiseAbs().maxCoeff() > limits_.max_bias_force_n ||
          bias.tail<3>().cwiseAbs().maxCoeff() > limits_.max_bias_torque_nm) {
        refuse(Refusal::kImplausibleBias);
        return false;
      }
      result_.force_bias_n = bias.head<3>();
      result_.torque_bias_nm = bias.tail<3>();
      result_.samples = count_;
      result_.orientations = 1;
      done_ = true;
    }
    return done();
  }

  /// Restarts the averaging (the arm moved).
  void restart() {
    sum_.setZero();
    count_ = 0;
  }

  bool done() const { return done_; }
  const control::FtCalibrationResult& result() const { return result_; }
  /// Windows refused so far, and why the last one was.
  int refusals() const { return refusals_; }
  Refusal lastRefusal() const { return last_refusal_; }

 private:
  void refuse(Refusal why) {
    ++refusals_;
    last_refusal_ = why;
    restart();
  }

  int needed_;
  FtTareLimits limits_;
  int count_ = 0;
  bool done_ = false;
  Vector6d sum_ = Vector6d::Zero();
  Vector6d min_ = Vector6d::Zero();
  Vector6d max_ = Vector6d::Zero();
  int refusals_ = 0;
  Refusal last_refusal_ = Refusal::kNone;
  control::FtCalibrationResult result_;
};

}  // namespace station
}  // namespace avatar_telemanip
