// The `ft_calibration_file` parameter of the arm nodelets: a per-sensor calibration written by
// tools/ft_calibrate (system/ft_calibration_file.h). Given, it replaces the start-up tare.
#pragma once

#include <string>

#include <ros/ros.h>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/system/ft_calibration_file.h"

namespace avatar_telemanip {
namespace nodelets {

/// Loads the file and checks that it calibrates `sensor_frame`; throws ParameterError naming the
/// parameter, the file and what is wrong.
inline control::FtCalibrationResult loadCalibration(const ros::NodeHandle& pnh,
                                                    const std::string& path,
                                                    const std::string& sensor_frame) {
  std::string frame;
  control::FtCalibrationResult result;
  try {
    result = system::loadFtCalibrationFile(path, frame);
  } catch (const std::exception& e) {
    throw ParameterError("parameter '" + qualified(pnh, "ft_calibration_file") + "': " + e.what());
  }
  if (frame != sensor_frame) {
    throw ParameterError("parameter '" + qualified(pnh, "ft_calibration_file") + "' = '" + path +
                         "' calibrates '" + frame + "', this arm's sensor is '" + sensor_frame +
                         "'");
  }
  return result;
}

}  // namespace nodelets
}  // namespace avatar_telemanip
