// What the whole-system tests share: the package's source and URDF folders, the standard
// configuration (1 ms of link each way) and the shipped task scripts.
#pragma once

#include <string>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/teleop_system.h"

namespace avatar_telemanip {
namespace system {
namespace test {

inline const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
inline const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;

inline TeleopSystemConfig baseConfig() {
  TeleopSystemConfig c;
  c.source_dir = kSource;
  c.urdf_dir = kUrdf;
  c.delay_operator_to_avatar_ticks = 1;
  c.delay_avatar_to_operator_ticks = 1;
  return c;
}

/// config/scenarios/<name>.yaml
inline plant::Scenario scenario(const std::string& name) {
  return plant::Scenario::fromFile(kSource + "/config/scenarios/" + name + ".yaml");
}

}  // namespace test
}  // namespace system
}  // namespace avatar_telemanip
