// Files of the F/T calibration (ROS-free, YAML): the per-sensor result that the arm controllers
// load at start, and the joint poses of a calibration run.
//
// Calibration file (<station>_<side>_ft_calibration.yaml):
//   sensor_frame: avatar/right/ft_sensor
//   force_bias_n: [x, y, z]           # [N] sensor frame
//   torque_bias_nm: [x, y, z]         # [Nm]
//   mass_kg: m                        # everything mounted on the sensor [kg]
//   com_in_sensor_m: [x, y, z]        # [m]
//   residual_force_rms_n, residual_torque_rms_nm, condition_number, samples, orientations
//   robot_load: {mass_kg: m, com_in_flange_m: [x, y, z]}   # for the robot's gravity compensation
// Pose file: `left:` and `right:`, each a list of 7 joint values [rad].
#pragma once

#include <array>
#include <string>
#include <vector>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/side.h"
#include "avatar_telemanip/plant/types.h"
#include "avatar_telemanip/system/ft_calibration_station.h"

namespace avatar_telemanip {
namespace system {

/// "<station>_<side>_ft_calibration.yaml"
std::string ftCalibrationFileName(const std::string& station, const std::string& side);

/// Writes the file (to a temporary name, then renamed: a reader never sees half a file).
/// Throws std::runtime_error when the file cannot be written.
void writeFtCalibrationFile(const std::string& path, const FtSensorCalibration& calibration);

/// Reads a calibration file. Throws control::FtCalibrationError naming the file and the missing
/// or invalid key (non-finite numbers, a negative mass, a list of the wrong length).
control::FtCalibrationResult loadFtCalibrationFile(const std::string& path);
/// As above, and the sensor frame the file names.
control::FtCalibrationResult loadFtCalibrationFile(const std::string& path,
                                                   std::string& sensor_frame);

/// Reads joint poses per side. Throws control::FtCalibrationError naming the file, side and
/// pose that is not a list of 7 finite numbers.
std::array<std::vector<Vector7d>, plant::kNumSides> loadFtCalibrationPoses(const std::string& path);
void writeFtCalibrationPoses(const std::string& path,
                             const std::array<std::vector<Vector7d>, plant::kNumSides>& poses);

}  // namespace system
}  // namespace avatar_telemanip
