// The F/T calibration of both sensors of a simulated station (ROS-free): builds each arm's
// model from the station URDF, generates (or takes) the poses, steps the StationSimulator with
// both arms' FtCalibrationProcedure at once, solves, hands the identified load to each arm's
// gravity compensation (ArmInterface::setLoad, as the paper configures the Panda's), and
// optionally writes one calibration file per sensor (ft_calibration_file.h).
//
// For a meaningful run the simulator does not know the load beforehand: configure it with
// StationSimulatorConfig::arm_load_from_end_effector = false (and any wrong arm[side].load_*).
// On the operator station the operator takes the hands out of the glove adapters first
// (StationSimulatorConfig::human_attached = false): the calibration measures the adapters alone.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/system/ft_calibration_procedure.h"

namespace avatar_telemanip {
namespace system {

struct FtStationCalibrationOptions {
  FtCalibrationProcedureParams procedure;
  FtCalibrationPoseParams pose_generation;
  /// Per side; an empty list: generated around the station's home joints.
  std::array<std::vector<Vector7d>, plant::kNumSides> poses{};
  double table_clearance_m = 0.12;  // avatar: lowest arm point above the table top [m], > 0
  double max_duration_s = 600.0;    // simulated time before giving up [s], > 0
  bool set_load = true;             // hand the identified load to the arms' gravity compensation

  /// Throws std::invalid_argument naming the option and its allowed range.
  void validate() const;
};

/// One sensor's outcome.
struct FtSensorCalibration {
  std::string station;       // "avatar" / "operator"
  std::string side;          // "left" / "right"
  std::string sensor_frame;  // "<station>/<side>/ft_sensor"
  control::FtCalibrationResult result;
  /// The load for the robot's gravity compensation: the centre of mass in the flange frame
  /// (link8) [m], as Panda's setLoad takes it (ArmInterface::setLoad takes it in the sensor frame).
  Eigen::Vector3d com_in_flange_m = Eigen::Vector3d::Zero();
  std::vector<Vector7d> poses;  // [rad] visited, in order
  std::vector<control::FtSample> samples;
};

struct FtStationCalibration {
  std::array<FtSensorCalibration, plant::kNumSides> sensors;
  double duration_s = 0.0;           // simulated time of the procedure [s]
  double max_contact_force_n = 0.0;  // largest contact force on a hand or an arm link [N]
  std::vector<std::string> files;    // written calibration files (calibrateStationToFiles)
};

/// The arm chain base -> hand of one side of the simulator's station.
plant::ArmModel stationArmModel(const plant::StationSimulatorConfig& config, plant::Side side);
/// The workspace limits of one arm of the simulated station (table, torso, midline).
FtCalibrationWorkspace stationCalibrationWorkspace(const plant::StationSimulator& sim,
                                                   plant::Side side,
                                                   double table_clearance_m);

/// Runs the procedure on both arms at once from the simulator's current state. The first
/// failure stops the run (both arms hold where they are) and throws control::FtCalibrationError
/// naming the side and the reason; nothing is set on the arms then.
FtStationCalibration calibrateStation(plant::StationSimulator& sim,
                                      const FtStationCalibrationOptions& options);

/// As calibrateStation(), then writes `<output_dir>/<station>_<side>_ft_calibration.yaml` for
/// both sensors; on any failure no file is written (or replaced).
FtStationCalibration calibrateStationToFiles(plant::StationSimulator& sim,
                                             const FtStationCalibrationOptions& options,
                                             const std::string& output_dir);

/// The start-up tare of both sensors as the arm stations take it (station::WristSensor: the
/// bias from `samples` raw readings at the current pose, the load's mass and centre of mass from
/// the URDF), the arms held still meanwhile. Throws std::runtime_error naming the side when a
/// sensor cannot be tared (a refused reading, or no result within 10 s).
std::array<control::FtCalibrationResult, plant::kNumSides> tareStation(plant::StationSimulator& sim,
                                                                       int samples = 100);

/// What a correction (the calibration's, or the tare's) leaves in slow free motion.
struct CorrectedWrench {
  double max_force_n = 0.0;    // max |corrected force| over the motion [N]
  double rms_force_n = 0.0;    // rms of |corrected force| [N]
  double max_torque_nm = 0.0;  // max |corrected torque| [Nm]
};

/// What the calibration leaves in slow free motion, per side.
struct FreeMotionWrench {
  /// The same motion's samples corrected by the tare (when measureFreeMotionWrench is given one).
  CorrectedWrench tare;
  double max_corrected_force_n = 0.0;    // max |corrected force| over the motion [N]
  double rms_corrected_force_n = 0.0;    // rms of |corrected force| [N]
  double max_corrected_torque_nm = 0.0;  // max |corrected torque| [Nm]
  /// The same correction of the sensor's noise-free reading (the simulator's filtered true
  /// wrench plus the true bias): what calibration error, filter lag and inertia leave [N].
  double max_noise_free_corrected_force_n = 0.0;
  double min_raw_force_n = 0.0;  // min |raw force| (uncorrected) [N]
  double max_raw_force_n = 0.0;  // max |raw force| [N]
  double max_joint_speed_rad_per_s = 0.0;
  int samples = 0;
};

/// Holds both arms for `settle_s` [s], then moves them slowly back along their last `segments`
/// calibration poses (peak joint speed `speed_rad_per_s`) and measures the raw and the
/// corrected wrench at every sensor sample of the motion.
/// With `tare`, the same samples are also corrected by it (FreeMotionWrench::tare).
std::array<FreeMotionWrench, plant::kNumSides> measureFreeMotionWrench(
    plant::StationSimulator& sim,
    const FtStationCalibration& calibration,
    int segments = 3,
    double speed_rad_per_s = 0.2,
    double settle_s = 0.5,
    const std::array<control::FtCalibrationResult, plant::kNumSides>* tare = nullptr);

}  // namespace system
}  // namespace avatar_telemanip
