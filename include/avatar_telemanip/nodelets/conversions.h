// Message <-> struct conversions the arm nodelets share: wrenches (geometry_msgs/Wrench, force
// then torque), poses (geometry_msgs/Pose), the robot state's joints and the command that answers
// a state. Allocation-free
// (the 1 kHz path uses them), but for the command's pool prototype.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Wrench.h>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace nodelets {

inline Vector6d wrenchFromMsg(const geometry_msgs::Wrench& msg) {
  Vector6d w;
  w << msg.force.x, msg.force.y, msg.force.z, msg.torque.x, msg.torque.y, msg.torque.z;
  return w;
}

inline void wrenchToMsg(const Eigen::Ref<const Vector6d>& w, geometry_msgs::Wrench& msg) {
  msg.force.x = w[0];
  msg.force.y = w[1];
  msg.force.z = w[2];
  msg.torque.x = w[3];
  msg.torque.y = w[4];
  msg.torque.z = w[5];
}

/// The state's joint positions [rad] and velocities [rad/s].
inline void poseToMsg(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation,
                      geometry_msgs::Pose& msg) {
  msg.position.x = position.x();
  msg.position.y = position.y();
  msg.position.z = position.z();
  msg.orientation.w = orientation.w();
  msg.orientation.x = orientation.x();
  msg.orientation.y = orientation.y();
  msg.orientation.z = orientation.z();
}

inline void jointsFromMsg(const ArmState& msg, Vector7d& q_rad, Vector7d& qd_rad_per_s) {
  for (int j = 0; j < kArmDof; ++j) {
    q_rad[j] = msg.q[j];
    qd_rad_per_s[j] = msg.dq[j];
  }
}

/// An ArmCommand with room for the arm's torques: the prototype of a command pool.
inline ArmCommand commandPrototype() {
  ArmCommand command;
  command.tau.assign(kArmDof, 0.0);
  return command;
}

/// `command` (from commandPrototype()) as the answer to `state`: its stamp and tick, by which the
/// plant pairs the two, and the torques [Nm].
inline void answerState(const ArmState& state, const Vector7d& tau_nm, ArmCommand& command) {
  command.header.stamp = state.header.stamp;
  command.tick = state.tick;
  for (int j = 0; j < kArmDof; ++j)
    command.tau[j] = tau_nm[j];
}

}  // namespace nodelets
}  // namespace avatar_telemanip
