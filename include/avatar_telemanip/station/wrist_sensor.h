// A wrist F/T sensor on an arm chain, as an arm station uses it (ROS-free): the gravity vector in
// the sensor frame at the measured joints (from the arm model), and the start-up tare over the
// load the URDF mounts beyond the sensor.
//
// Threading: one thread (the robot's). gravityInSensor() and addTareSample() allocate nothing.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"
#include "avatar_telemanip/station/ft_tare.h"

namespace avatar_telemanip {
namespace station {

class WristSensor {
 public:
  /// model: the arm chain (copied); sensor_link: the sensor's link on it; tare_samples: raw
  /// readings the tare averages (at least 1; the stations' parameters validate it). Throws
  /// std::invalid_argument naming what is wrong.
  WristSensor(const std::string& urdf_xml, const plant::ArmModel& model,
              const std::string& sensor_link, int tare_samples);

  /// Gravity [m/s^2] in the sensor frame at q; false when the model refuses q.
  bool gravityInSensor(const Vector7d& q_rad, Eigen::Vector3d& gravity_in_sensor);
  /// One raw reading taken at q; true once the tare is done (then tare().result() holds it).
  bool addTareSample(const Vector6d& raw_wrench_in_sensor, const Vector7d& q_rad);
  /// The same with the gravity already known.
  bool addTare(const Vector6d& raw_wrench_in_sensor, const Eigen::Vector3d& gravity_in_sensor) {
    return tare_->add(raw_wrench_in_sensor, gravity_in_sensor);
  }

  const FtTare& tare() const { return *tare_; }

 private:
  std::unique_ptr<plant::ArmModel> model_;
  int sensor_index_ = -1;
  std::unique_ptr<FtTare> tare_;
  Eigen::VectorXd q_scratch_, qd_scratch_;
};

}  // namespace station
}  // namespace avatar_telemanip
