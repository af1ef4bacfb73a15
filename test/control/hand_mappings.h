// The avatar hands' glove mappings as the stations build them: from the hand description files
// (config/hands/svh.yaml, sih.yaml; control::HandMapping::fromDescription).
#pragma once

#include <string>

#include "avatar_telemanip/control/hand_mapping.h"
#include "avatar_telemanip/plant/hand_description.h"

namespace avatar_telemanip {
namespace control {

inline HandMapping handMappingOf(const std::string& hand) {
  return HandMapping::fromDescription(plant::readHandDescription(
      std::string(AVATAR_TELEMANIP_SOURCE_DIR) + "/config/hands/" + hand + ".yaml"));
}
/// Schunk SVH (right avatar hand), 9 channels.
inline HandMapping svhMapping() { return handMappingOf("svh"); }
/// Schunk SIH (left avatar hand), 5 channels.
inline HandMapping sihMapping() { return handMappingOf("sih"); }

}  // namespace control
}  // namespace avatar_telemanip
