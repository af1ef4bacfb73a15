// The F/T sensor calibration procedure of one arm (paper section 4.3; ROS-free): moves the arm
// through a list of joint poses with its own joint impedance (JointImpedanceController), waits
// in each until the sensor is still (StillnessDetector), averages `samples_per_pose` raw
// samples and the gravity vector in the sensor frame over the same ticks, and solves for bias
// and mounted load by least squares (FtCalibration::solve). The gravity vector comes from the
// arm model's kinematics: R_base_sensor(q)^T g_base.
//
// Driving it: each control tick the caller hands over the measured joints, whether the sensor
// published a sample on this tick, and that sample; update() answers the joint torque to command
// (gravity excluded: the robot compensates its own links and configured load). A real station
// calls it from its 1 kHz loop, a simulation from its stepping loop (calibrateStation() in
// ft_calibration_station.h). When update() reports kCollected, solve() (not real-time: it
// allocates) gives the result; kFailed means the procedure stopped (the arm holds where it is)
// and error() says why: a non-finite F/T sample or joint state, or a sensor that did not settle
// within the stillness detector's timeout.
//
// Poses: generateFtCalibrationPoses() picks them around the arm's home joints so that the
// gravity directions in the sensor frame spread over the sphere (farthest-point selection), the
// arm keeps clear of the table, the torso, the other arm and itself (FtCalibrationWorkspace),
// and the joint path from one pose to the next stays clear too; or the caller gives them (YAML,
// see ft_calibration_file.h). The constructor refuses poses outside the joint limits (with the
// controller's margin), non-finite poses, and pose sets with fewer than the solver's
// min_orientations distinct sensor orientations.
//
// Real time: update() allocates nothing (samples are reserved at construction) and builds no
// string; error() builds the message when asked.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/control/stillness_detector.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"
#include "avatar_telemanip/system/joint_impedance_controller.h"

namespace avatar_telemanip {
namespace system {

struct FtCalibrationProcedureParams {
  int samples_per_pose = 100;                  // raw samples averaged per pose, [1, 100000]
  control::StillnessDetectorParams stillness;  // window 100 samples, timeout 10 s at 500 Hz
  JointImpedanceParams controller;
  control::FtCalibrationOptions solver;

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/// Where the arm may go during the calibration: every checked point of the arm (origins of
/// link4 to link7, the sensor, the hand and a point as far again beyond the hand, for the
/// fingers) stays above min_height_in_world_m; the sensor, hand and finger points stay
/// min_forward_in_torso_m in front of the torso and min_lateral_in_torso_m from the midline
/// on the arm's own side (so the two arms, each on its own side, cannot meet), and
/// min_distance_to_elbow_m from the elbow (link4 origin) so the hand does not fold onto the
/// forearm.
struct FtCalibrationWorkspace {
  Eigen::Isometry3d pose_world_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d pose_world_torso = Eigen::Isometry3d::Identity();
  double min_height_in_world_m = -1e9;    // [m]
  double min_forward_in_torso_m = 0.15;   // [m]
  double min_lateral_in_torso_m = 0.08;   // [m]
  double lateral_sign = 1.0;              // +1: the arm's side is torso +y (left), -1: right
  double min_distance_to_elbow_m = 0.25;  // [m]
};

struct FtCalibrationPoseParams {
  int poses = 20;  // [3, 200]
  // Candidate offsets from the centre pose for joints 5, 6, 7 [rad]; the centre is the home
  // pose raised by offsets of joints 2 and 4 (the candidate with the best spread wins).
  std::vector<double> joint2_offsets_rad{0.0, -0.25, -0.5, -0.75};
  std::vector<double> joint4_offsets_rad{0.0, 0.3, 0.6, -0.3};
  std::vector<double> joint5_offsets_rad{-1.2, -0.8, -0.4, 0.0, 0.4, 0.8, 1.2};
  std::vector<double> joint6_offsets_rad{-0.9, -0.6, -0.3, 0.0, 0.3, 0.6, 0.9};
  std::vector<double> joint7_offsets_rad{-1.6, -0.8, 0.0, 0.8, 1.6};
  int path_checks = 12;  // points checked on the joint path between two poses, [2, 1000]

  void validate() const;
};

/// Joint poses for the calibration, starting near `home_q` and ordered so that each joint path
/// to the next pose is clear (the path from home to the first pose may start lower than the
/// workspace allows, as the avatar's home just above the table, but does not descend). Throws
/// control::FtCalibrationError when no centre or fewer than `poses` clear poses exist.
std::vector<Vector7d> generateFtCalibrationPoses(const plant::ArmModel& model_to_hand,
                                                 const Vector7d& home_q,
                                                 const FtCalibrationWorkspace& workspace,
                                                 const FtCalibrationPoseParams& params,
                                                 double joint_limit_margin_rad);

/// The smallest clearance of the arm at joints `q` to the workspace's limits [m] (negative: a
/// limit is violated).
double workspaceClearance(const plant::ArmModel& model_to_hand,
                          const FtCalibrationWorkspace& workspace,
                          const Vector7d& q);

enum class FtCalibrationPhase { kMoving, kSettling, kAveraging, kCollected, kFailed };
const char* toString(FtCalibrationPhase phase);

class FtCalibrationProcedure {
 public:
  /// `model_to_hand`: the arm chain base -> hand (cloned); `sensor_link`: the sensor frame's
  /// link in that chain. Throws std::invalid_argument for bad parameters or an unknown link,
  /// control::FtCalibrationError for unusable poses (the message says which and why).
  FtCalibrationProcedure(const plant::ArmModel& model_to_hand,
                         const std::string& sensor_link,
                         const std::vector<Vector7d>& poses,
                         const FtCalibrationProcedureParams& params);

  /// One control tick. `ft_sample_ready`: the sensor published `ft_sample` [N; Nm] on this
  /// tick. Writes the joint torque command [Nm] (in kFailed: a hold of the last pose).
  FtCalibrationPhase update(const Vector7d& q,
                            const Vector7d& qd,
                            bool ft_sample_ready,
                            const Vector6d& ft_sample,
                            Vector7d& tau_nm);

  FtCalibrationPhase phase() const { return phase_; }
  bool finished() const {
    return phase_ == FtCalibrationPhase::kCollected || phase_ == FtCalibrationPhase::kFailed;
  }
  /// Index of the pose being visited (poses().size() once collected).
  int poseIndex() const { return pose_index_; }
  const std::vector<Vector7d>& poses() const { return poses_; }
  /// The averaged samples recorded so far, one per pose.
  const std::vector<control::FtSample>& samples() const { return samples_; }
  /// Gravity in the sensor frame at the last update()'s state [m/s^2].
  const Eigen::Vector3d& gravityInSensor() const { return gravity_in_sensor_; }
  /// Why the procedure failed (empty unless kFailed).
  std::string error() const;

  /// Solves from the collected samples. Throws control::FtCalibrationError when the procedure
  /// failed or has not finished, or when the solver refuses the samples.
  control::FtCalibrationResult solve() const;

  const FtCalibrationProcedureParams& params() const { return params_; }
  const JointImpedanceController& controller() const { return controller_; }

  /// Gravity in the sensor frame [m/s^2] at joints q (predicts a pose's sample).
  Eigen::Vector3d gravityInSensorAt(const Vector7d& q) const;

 private:
  enum class Failure { kNone, kNonFiniteSample, kNonFiniteState, kNotSettled, kMoveRefused };
  void fail(Failure failure);
  void startMove();

  FtCalibrationProcedureParams params_;
  JointImpedanceController controller_;
  std::unique_ptr<plant::ArmModel> kinematics_;  // for gravityInSensorAt()
  int sensor_link_ = -1;
  std::vector<Vector7d> poses_;
  std::vector<control::FtSample> samples_;
  control::StillnessDetector detector_;
  FtCalibrationPhase phase_ = FtCalibrationPhase::kMoving;
  Failure failure_ = Failure::kNone;
  bool started_ = false;
  int pose_index_ = 0;
  Vector7d q_ = Vector7d::Zero();
  Eigen::Vector3d gravity_in_sensor_ = Eigen::Vector3d::Zero();
  Vector6d wrench_sum_ = Vector6d::Zero();
  Eigen::Vector3d gravity_sum_ = Eigen::Vector3d::Zero();
  int averaged_ = 0;
  Vector6d failed_sample_ = Vector6d::Zero();
  std::uint64_t samples_seen_ = 0;
};

}  // namespace system
}  // namespace avatar_telemanip
