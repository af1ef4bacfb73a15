// The hand components' parameters, read in one place for the hand nodelets and TeleopSystem
// (ROS-free): the avatar hand's glove validation, timeouts and brake thresholds, the operator's
// calibration poses of the glove-to-hand mapping, and the operator glove's brake timeouts.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "avatar_telemanip/control/avatar_hand_controller.h"
#include "avatar_telemanip/control/hand_mapping.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace station {

struct AvatarHandStationParameters {
  control::AvatarHandParameters controller;
  /// The operator's poses open_hand, fist, thumb_opposed (all three or none).
  std::optional<std::array<control::HandCalibration, 3>> calibration;
};

/// Reads comm_timeout_s, max_sample_age_s, future_stamp_tolerance_s, brake_on_current_a and
/// brake_off_current_a (5 values each [A]) and calibration/{open_hand, fist, thumb_opposed}
/// (20 glove joints [rad] each). Throws ParameterError naming the key.
void loadAvatarHandParameters(const ParameterSource& source, AvatarHandStationParameters& p);

/// Reads brake_timeout_s and brake_max_age_s [s]. Throws ParameterError naming the key.
void loadOperatorHandParameters(const ParameterSource& source,
                                control::OperatorHandParameters& p);

/// <source_dir>/config/hands/<end_effector>.yaml: the end-effector's description file.
std::string handDescriptionPath(const std::string& source_dir, const std::string& end_effector);

/// The glove-to-hand mapping of an end-effector from its description file
/// (control::HandMapping::fromDescription), calibrated when the poses are given. Throws
/// std::invalid_argument for an end-effector without a description file, naming the path, and
/// for a file that is refused, naming the file, channel and key.
control::HandMapping avatarHandMapping(const std::string& source_dir,
                                       const std::string& end_effector,
                                       const AvatarHandStationParameters& p);

}  // namespace station
}  // namespace avatar_telemanip
