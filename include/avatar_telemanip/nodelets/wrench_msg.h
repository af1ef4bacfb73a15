// A wrench [N, Nm] (force, then torque, as Vector6d everywhere in plant/ and control/) to and
// from geometry_msgs/Wrench.
#pragma once

#include <Eigen/Core>
#include <geometry_msgs/Wrench.h>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace nodelets {

inline void toMsg(const Eigen::Ref<const Vector6d>& w, geometry_msgs::Wrench& msg) {
  msg.force.x = w[0];
  msg.force.y = w[1];
  msg.force.z = w[2];
  msg.torque.x = w[3];
  msg.torque.y = w[4];
  msg.torque.z = w[5];
}

inline Vector6d fromMsg(const geometry_msgs::Wrench& msg) {
  Vector6d w;
  w << msg.force.x, msg.force.y, msg.force.z, msg.torque.x, msg.torque.y, msg.torque.z;
  return w;
}

}  // namespace nodelets
}  // namespace avatar_telemanip
