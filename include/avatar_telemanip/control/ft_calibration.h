// Force/torque sensor calibration: bias and mounted load by least squares (paper section 4.3,
// after Kubus, Kroeger and Wahl, IROS 2007, reduced to static poses; ROS-free).
//
// Model of a static sample. The sensor reads the wrench that the load mounted on it exerts on
// it (its weight m g acting at the centre of mass c), plus a constant bias:
//   f = f_bias + m g
//   t = t_bias + c x (m g) = t_bias - [g]x (m c)
// g is the gravitational acceleration in the SENSOR frame [m/s^2], pointing toward the earth
// (about 9.81 m/s^2 long; an accelerometer at rest reads -g). Unknowns, linear in
// theta = (f_bias, t_bias, m, m c), 10 in all; each sample gives 6 equations. The regressor
// columns of m and m c are divided by 9.81 m/s^2 before the solve so that the reported
// condition number is dimensionless and does not depend on the units.
//
// Identifiability: m needs 2 different gravity directions, m c needs the differences of the
// gravity vectors to span a plane, which 3 distinct directions always give. solve() therefore
// refuses fewer than 3 directions that are at least `min_orientation_angle_rad` apart.
//
// This header also brings in StillnessDetector (stillness_detector.h), which decides when a
// sensor has settled in a pose before the samples are averaged.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

/// Refused calibration input or a failed settling; the message says what and why.
class FtCalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One static pose.
struct FtSample {
  Eigen::Vector3d gravity_in_sensor = Eigen::Vector3d::Zero();  // [m/s^2] toward the earth
  Vector6d wrench_in_sensor = Vector6d::Zero();  // mean raw wrench [N; Nm] (force, torque)
};

struct FtCalibrationOptions {
  int min_samples = 3;                                     // [1, inf)
  int min_orientations = 3;                                // [3, inf)
  double min_orientation_angle_rad = 10.0 * M_PI / 180.0;  // (0, pi/2] between two directions
  double min_gravity_mps2 = 5.0;                           // plausible |g| [m/s^2], (0, max)
  double max_gravity_mps2 = 15.0;                          // [m/s^2]
  double max_condition_number = 1e3;  // of the scaled regressor (spread poses: about 2), > 1
  double min_mass_kg = -0.01;         // a clearly negative mass means g points the wrong way [kg]

  /// Throws std::invalid_argument naming the option and its allowed range.
  void validate() const;
};

struct FtCalibrationResult {
  Eigen::Vector3d force_bias_n = Eigen::Vector3d::Zero();     // [N] in the sensor frame
  Eigen::Vector3d torque_bias_nm = Eigen::Vector3d::Zero();   // [Nm] in the sensor frame
  double mass_kg = 0.0;                                       // everything mounted [kg]
  Eigen::Vector3d com_in_sensor_m = Eigen::Vector3d::Zero();  // centre of mass [m]
  double residual_force_rms_n = 0.0;    // sqrt(mean over samples of |force residual|^2) [N]
  double residual_torque_rms_nm = 0.0;  // same for torque [Nm]
  double condition_number = 0.0;        // of the scaled regressor (1 = ideal)
  int samples = 0;                      // samples used
  int orientations = 0;                 // distinct gravity directions among them

  /// The load's contribution plus bias for gravity g [m/s^2] in the sensor frame: what a raw
  /// reading contains besides external contact.
  Vector6d expectedWrench(const Eigen::Vector3d& gravity_in_sensor) const;

  /// Removes bias, the load's weight and its moment: the external wrench at the sensor [N; Nm]
  /// in the sensor frame. Non-finite input gives non-finite output: check, or use
  /// FtCalibration::correct(raw, g, out).
  Vector6d correct(const Vector6d& raw_wrench_in_sensor,
                   const Eigen::Vector3d& gravity_in_sensor) const;
};

/// A wrench measured at the sensor origin in sensor axes, carried to the origin of a frame F in
/// F's axes; pose_frame_sensor is the sensor's pose in F [N; Nm]. Allocation-free.
inline Vector6d wrenchAtFrame(const Eigen::Isometry3d& pose_frame_sensor,
                              const Vector6d& wrench_in_sensor) {
  const Eigen::Matrix3d& r = pose_frame_sensor.linear();
  Vector6d w;
  w.head<3>().noalias() = r * wrench_in_sensor.head<3>();
  w.tail<3>().noalias() = r * wrench_in_sensor.tail<3>();
  w.tail<3>() += pose_frame_sensor.translation().cross(w.head<3>());
  return w;
}

class FtCalibration {
 public:
  /// No correction (zero bias, no load).
  FtCalibration() = default;
  explicit FtCalibration(const FtCalibrationResult& result) : result_(result) {}

  /// Least-squares solve. Throws FtCalibrationError for too few samples, a non-finite sample,
  /// an implausible gravity magnitude, fewer than min_orientations distinct orientations, a
  /// condition number above the limit, or a clearly negative mass; std::invalid_argument for
  /// invalid options.
  static FtCalibrationResult solve(const std::vector<FtSample>& samples,
                                   const FtCalibrationOptions& options = FtCalibrationOptions());

  /// Number of gravity directions at least `min_angle_rad` apart (greedy clustering in sample
  /// order; non-finite or zero vectors are skipped).
  static int countOrientations(const std::vector<FtSample>& samples, double min_angle_rad);

  /// See FtCalibrationResult::correct().
  Vector6d correct(const Vector6d& raw_wrench_in_sensor,
                   const Eigen::Vector3d& gravity_in_sensor) const {
    return result_.correct(raw_wrench_in_sensor, gravity_in_sensor);
  }
  /// As above; returns false and leaves `corrected` untouched if an input is non-finite.
  /// Allocation-free.
  bool correct(const Vector6d& raw_wrench_in_sensor,
               const Eigen::Vector3d& gravity_in_sensor,
               Vector6d& corrected) const;

  const FtCalibrationResult& result() const { return result_; }

 private:
  FtCalibrationResult result_;
};

}  // namespace control
}  // namespace avatar_telemanip

#include "avatar_telemanip/control/stillness_detector.h"
