// Scripted intended motion of the operator's two hands (ROS-free): timed keyframes of each hand's
// pose in the operator torso frame and of its finger closure, read from config/scenarios/*.yaml.
//
// File format (every length in m, angle in rad, time in s):
//
//   name: waving                      # required, a word
//   description: "..."                # optional
//   duration_s: 12.0                  # required, > 0
//   interpolation: smooth             # optional: smooth (minimum jerk, default) or linear
//   hands:                            # at least one of right, left
//     right:
//       - {t: 0.0, position: [0.45, -0.25, -0.05], rpy: [0.0, 0.0, 0.0], fingers: 0.0}
//       - {t: 2.0, position: [...], rpy: [...], fingers: [0.2, 0.8, 0.8, 0.8, 0.8]}
//   objects:                          # optional: avatar-world objects, pose in the avatar torso
//     vase: {position: [0.55, -0.2, -0.35], rpy: [0, 0, 0]}
//
// rpy is the URDF fixed-axis convention, R = Rz(yaw) Ry(pitch) Rx(roll). fingers is one closure
// for all five fingers or five (thumb, index, middle, ring, pinky), 0 open .. 1 closed.
// Keyframe times increase strictly and lie in [0, duration_s]. Between keyframes the hand turns
// along the shorter arc, so consecutive orientations differ by at most kMaxKeyframeTurnRad
// (near 180 deg the arc has no defined direction). Before the first keyframe the
// hand holds the first pose; after the last one it holds the last pose. A hand that is not
// listed has no script (the simulated human leaves that hand relaxed where it is).
//
// Errors: ScenarioError whose message starts with "<source>:<line>:<column>: <field>: " naming
// the offending field (e.g. "hands.right[2].position") and saying what was expected.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/plant/side.h"

namespace avatar_telemanip {
namespace plant {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr int kNumFingers = 5;  // thumb, index, middle, ring, pinky
constexpr double kMaxKeyframeTurnRad = 150.0 * 3.14159265358979323846 / 180.0;
using FingerArray = std::array<double, kNumFingers>;

struct HandKeyframe {
  double time_s = 0.0;                                            // [s]
  Eigen::Vector3d position_torso_hand = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond orientation_torso_hand = Eigen::Quaterniond::Identity();
  FingerArray finger_closure{};  // [0, 1]
};

/// The intended state of one hand at one instant.
struct IntendedHand {
  bool scripted = false;  // false: no script for this hand
  Eigen::Isometry3d pose_torso_hand = Eigen::Isometry3d::Identity();
  Eigen::Vector3d linear_velocity_in_torso = Eigen::Vector3d::Zero();   // [m/s]
  Eigen::Vector3d angular_velocity_in_torso = Eigen::Vector3d::Zero();  // [rad/s]
  FingerArray finger_closure{};                                         // [0, 1]
};

struct ScenarioObject {
  std::string name;
  Eigen::Isometry3d pose_torso_object = Eigen::Isometry3d::Identity();
};

class Scenario {
 public:
  enum class Interpolation { kSmooth, kLinear };

  /// Parses YAML text; `source` names it in error messages (a file name).
  static Scenario fromYaml(const std::string& yaml_text, const std::string& source = "scenario");
  static Scenario fromFile(const std::string& path);

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  double durationS() const { return duration_s_; }
  Interpolation interpolation() const { return interpolation_; }
  const std::vector<HandKeyframe>& keyframes(Side side) const {
    return keyframes_[static_cast<int>(side)];
  }
  const std::vector<ScenarioObject>& objects() const { return objects_; }
  /// Pointer to the object of that name, nullptr when the scenario does not place it.
  const ScenarioObject* object(const std::string& name) const;

  /// Intended pose, velocity and finger closure of a hand at time t [s]. Allocates nothing.
  IntendedHand sample(Side side, double time_s) const;

 private:
  std::string name_;
  std::string description_;
  double duration_s_ = 0.0;
  Interpolation interpolation_ = Interpolation::kSmooth;
  std::array<std::vector<HandKeyframe>, kNumSides> keyframes_;
  std::vector<ScenarioObject> objects_;
};

/// URDF fixed-axis roll-pitch-yaw to a rotation: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond quaternionFromRpy(double roll, double pitch, double yaw);

}  // namespace plant
}  // namespace avatar_telemanip
