// What an arm station reads from its URDF (the robot_description): the arm
// chain's mount in the torso frame, the F/T sensor's place on the chain, and the load mounted
// beyond the sensor (the end-effector subtree), from which the F/T calibration starts.
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/plant/arm_model.h"

namespace avatar_telemanip {
namespace station {

/// Pose of the arm base (the model's base link) in the torso link; both chains start at the URDF
/// root, so torso -> base = (root -> torso)^-1 (root -> base).
Eigen::Isometry3d poseTorsoBase(const std::string& urdf_xml, const plant::ArmModel& arm,
                                const std::string& torso_link, const std::string& tip_link);

/// Pose of a link of the arm chain in the chain's tip frame (at any joint values: the link and
/// the tip must be fixed to each other, as the F/T sensor and the hand frame are).
Eigen::Isometry3d poseTipLink(plant::ArmModel& arm, const std::string& link);

struct MountedLoad {
  double mass_kg = 0.0;                                       // [kg]
  Eigen::Vector3d com_in_sensor_m = Eigen::Vector3d::Zero();  // [m]
};

/// Mass and centre of mass (sensor frame) of every link distal of sensor_link (the sensor's own
/// mass stays on the arm side), from the URDF inertials. Movable joints beyond the sensor (the
/// fingers) are taken at zero. Throws std::invalid_argument naming what is missing.
MountedLoad mountedLoad(const std::string& urdf_xml, const std::string& sensor_link);

}  // namespace station
}  // namespace avatar_telemanip
