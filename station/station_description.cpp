#include "avatar_telemanip/station/station_description.h"

#include <cmath>
#include <stdexcept>

#include <urdf_parser/urdf_parser.h>

#include "avatar_telemanip/plant/urdf_chain.h"

namespace avatar_telemanip {
namespace station {

Eigen::Isometry3d poseTorsoBase(const std::string& urdf_xml, const plant::ArmModel& arm,
                                const std::string& torso_link, const std::string& tip_link) {
  const plant::UrdfChain to_torso = plant::parseUrdfChain(urdf_xml, torso_link, tip_link);
  return to_torso.pose_root_base.inverse() * arm.chain().pose_root_base;
}

Eigen::Isometry3d poseTipLink(plant::ArmModel& arm, const std::string& link) {
  const int index = arm.linkIndex(link);
  if (index < 0)
    throw std::invalid_argument("the arm chain has no link '" + link + "'");
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(arm.dof());
  arm.setState(zero, zero, false);
  return arm.tipPose().inverse() * arm.linkPose(index);
}

namespace {

Eigen::Isometry3d toEigen(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return t;
}

}  // namespace

MountedLoad mountedLoad(const std::string& urdf_xml, const std::string& sensor_link) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model)
    throw std::invalid_argument("the robot description is not a valid URDF");
  const urdf::LinkConstSharedPtr sensor = model->getLink(sensor_link);
  if (!sensor)
    throw std::invalid_argument("the robot description has no link '" + sensor_link + "'");
  double mass = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // [kg m]
  struct Walker {
    double& mass;
    Eigen::Vector3d& moment;
    void walk(const urdf::Link& link, const Eigen::Isometry3d& pose_sensor_link) {
      for (const urdf::JointSharedPtr& joint : link.child_joints) {
        const urdf::LinkConstSharedPtr child_link = [&] {
          for (const urdf::LinkSharedPtr& c : link.child_links)
            if (c->name == joint->child_link_name)
              return urdf::LinkConstSharedPtr(c);
          return urdf::LinkConstSharedPtr();
        }();
        if (!child_link)
          continue;
        const Eigen::Isometry3d pose_sensor_child =
            pose_sensor_link * toEigen(joint->parent_to_joint_origin_transform);
        if (child_link->inertial) {
          const double m = child_link->inertial->mass;
          mass += m;
          moment += m * (pose_sensor_child * toEigen(child_link->inertial->origin).translation());
        }
        walk(*child_link, pose_sensor_child);
      }
    }
  } walker{mass, moment};
  walker.walk(*sensor, Eigen::Isometry3d::Identity());
  MountedLoad load;
  load.mass_kg = mass;
  if (mass > 0.0)
    load.com_in_sensor_m = moment / mass;
  return load;
}

}  // namespace station
}  // namespace avatar_telemanip
