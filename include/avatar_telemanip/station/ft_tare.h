// Start-up tare of a wrist F/T sensor whose mounted load is known (from the URDF): while the arm
// stands still, the mean raw reading minus the load's weight and moment is the sensor's bias.
// One static pose suffices because the load is not estimated (the full least-squares calibration
// over several poses is control/ft_calibration.h).
//
// Threading: one thread calls add() and result(). add() allocates nothing.
#pragma once

#include <Eigen/Core>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace station {

class FtTare {
 public:
  /// samples: readings averaged [1, inf); the load: mass [kg], centre of mass in the sensor
  /// frame [m].
  FtTare(int samples, double load_mass_kg, const Eigen::Vector3d& load_com_in_sensor_m)
      : needed_(samples < 1 ? 1 : samples) {
    result_.mass_kg = load_mass_kg;
    result_.com_in_sensor_m = load_com_in_sensor_m;
  }

  /// One raw sample with the gravity vector in the sensor frame [m/s^2] (toward the earth).
  /// Returns true once enough samples were averaged (then result() holds the bias).
  bool add(const Vector6d& raw_wrench_in_sensor, const Eigen::Vector3d& gravity_in_sensor) {
    if (done())
      return true;
    if (!raw_wrench_in_sensor.allFinite() || !gravity_in_sensor.allFinite())
      return false;
    control::FtCalibrationResult load_only = result_;
    load_only.force_bias_n.setZero();
    load_only.torque_bias_nm.setZero();
    sum_ += raw_wrench_in_sensor - load_only.expectedWrench(gravity_in_sensor);
    if (++count_ == needed_) {
      const Vector6d bias = sum_ / static_cast<double>(count_);
      result_.force_bias_n = bias.head<3>();
      result_.torque_bias_nm = bias.tail<3>();
      result_.samples = count_;
      result_.orientations = 1;
    }
    return done();
  }

  /// Restarts the averaging (the arm moved).
  void restart() {
    sum_.setZero();
    count_ = 0;
  }

  bool done() const { return count_ >= needed_; }
  const control::FtCalibrationResult& result() const { return result_; }

 private:
  int needed_;
  int count_ = 0;
  Vector6d sum_ = Vector6d::Zero();
  control::FtCalibrationResult result_;
};

}  // namespace station
}  // namespace avatar_telemanip
