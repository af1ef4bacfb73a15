// The controller presets (ROS-free): config/controllers/<name>.yaml, one file per preset, with a
// section per component (operator_arm, avatar_arm) of the control-law keys that the arm
// stations' loaders read (loadOperatorArmLawParameters, loadAvatarArmStationParameters).
//  - `paper`: the equations and constants as the paper states them, nothing added;
//  - `tuned`: the package's defaults, each addition to the paper's law with its reason
//    (config/controllers/additions.yaml, doc/deviations.md).
// A station applies its preset first and its own nodelet keys over it, so a key a station file
// or a launch file sets for one arm still wins. The preset is chosen by the launch argument
// `controller` (the stations' `controller` parameter), else the station file's `controller`
// key, else `tuned`.
#pragma once

#include <string>

#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace station {

/// The preset a station runs when nothing chooses one.
inline constexpr const char* kDefaultControllerPreset = "tuned";
/// The preset's sections, read by loadOperatorArmLawParameters and loadAvatarArmLawParameters.
inline constexpr const char* kOperatorArmPresetSection = "operator_arm";
inline constexpr const char* kAvatarArmPresetSection = "avatar_arm";

/// `requested` when it is not empty, else the station file's `controller` key when present and
/// not empty, else kDefaultControllerPreset. Throws ParameterError when the name is not a
/// preset's name (lower-case letters, digits and '_') or a path to a .yaml file.
std::string controllerPresetName(const std::string& requested, const ParameterSource& station_file);

/// The file of a preset: a name's config/controllers/<name>.yaml under source_dir, or the path
/// itself when it ends in ".yaml" (a preset written for an evaluation).
std::string controllerPresetPath(const std::string& source_dir, const std::string& name);

}  // namespace station
}  // namespace avatar_telemanip
