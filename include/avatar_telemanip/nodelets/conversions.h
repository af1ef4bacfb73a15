// Message <-> struct conversions the arm nodelets share: wrenches (geometry_msgs/Wrench, force
// then torque) and the robot state's joints. Allocation-free (the 1 kHz path uses them).
#pragma once

#include <Eigen/Core>
#include <geometry_msgs/Wrench.h>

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
inline void jointsFromMsg(const ArmState& msg, Vector7d& q_rad, Vector7d& qd_rad_per_s) {
  for (int j = 0; j < kArmDof; ++j) {
    q_rad[j] = msg.q[j];
    qd_rad_per_s[j] = msg.dq[j];
  }
}

}  // namespace nodelets
}  // namespace avatar_telemanip
