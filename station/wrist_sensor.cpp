#include "avatar_telemanip/station/wrist_sensor.h"

#include <stdexcept>

#include "avatar_telemanip/station/station_description.h"

namespace avatar_telemanip {
namespace station {

WristSensor::WristSensor(const std::string& urdf_xml, const plant::ArmModel& model,
                         const std::string& sensor_link, int tare_samples)
    : model_(model.clone()) {
  sensor_index_ = model_->linkIndex(sensor_link);
  if (sensor_index_ < 0)
    throw std::invalid_argument("the arm chain has no link '" + sensor_link + "'");
  const MountedLoad load = mountedLoad(urdf_xml, sensor_link);
  tare_ = std::make_unique<FtTare>(tare_samples, load.mass_kg, load.com_in_sensor_m);
  q_scratch_ = Eigen::VectorXd::Zero(kArmDof);
  qd_scratch_ = Eigen::VectorXd::Zero(kArmDof);
}

bool WristSensor::gravityInSensor(const Vector7d& q_rad, Eigen::Vector3d& gravity_in_sensor) {
  q_scratch_ = q_rad;
  if (model_->setState(q_scratch_, qd_scratch_, false) != plant::StateStatus::kOk)
    return false;
  gravity_in_sensor.noalias() =
      model_->linkPose(sensor_index_).linear().transpose() * model_->gravityInBase();
  return true;
}

bool WristSensor::addTareSample(const Vector6d& raw_wrench_in_sensor, const Vector7d& q_rad) {
  Eigen::Vector3d gravity_in_sensor;
  if (!gravityInSensor(q_rad, gravity_in_sensor))
    return false;
  return tare_->add(raw_wrench_in_sensor, gravity_in_sensor);
}

}  // namespace station
}  // namespace avatar_telemanip
