// The station's controller preset on the parameter server (station/controller_preset.h): the
// launch files load config/controllers/<name>.yaml under controllers/<name> of the station's
// namespace and set the station's `controller` parameter from their `controller` argument.
#pragma once

#include <string>

#include <ros/node_handle.h>

#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"
#include "avatar_telemanip/station/controller_preset.h"

namespace avatar_telemanip {
namespace nodelets {

/// The preset's section (kOperatorArmPresetSection, kAvatarArmPresetSection) for the station of
/// `nh`: the preset is `controller` in that namespace when set and not empty, else the station
/// file's `station/controller`, else tuned. Its name is left in `name`. Throws ParameterError
/// naming the parameter when that preset is not loaded.
inline RosParameterSource controllerPresetSection(const ros::NodeHandle& nh, const char* section,
                                                  std::string& name) {
  std::string requested;
  readOptional(nh, "controller", requested);
  name = station::controllerPresetName(requested,
                                       RosParameterSource(ros::NodeHandle(nh, "station")));
  if (name.find('/') != std::string::npos || name.find('.') != std::string::npos)
    throw station::ParameterError("parameter '" + qualified(nh, "controller") + "' = '" + name +
                                  "': a station takes a preset's name (paper, tuned), not a file");
  const std::string key = "controllers/" + name;
  if (!nh.hasParam(key))
    throw station::ParameterError("controller preset '" + name + "': parameter '" +
                                  qualified(nh, key) +
                                  "' is not set (the station launch files load "
                                  "config/controllers/<name>.yaml there)");
  return RosParameterSource(ros::NodeHandle(nh, key + "/" + section));
}

}  // namespace nodelets
}  // namespace avatar_telemanip
