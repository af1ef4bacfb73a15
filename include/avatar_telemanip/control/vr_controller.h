// "VR controller" operator mode (the paper's user study, mode 3; ROS-free): a hand-held
// controller per hand, whose pose drives the avatar hand through a clutch, and a button that
// toggles between a set open and a set closed hand pose.
//
// Clutch: while the trigger is held, the commanded hand pose follows the controller's motion
// relative to where the trigger was pressed,
//
//   p_hand = p_hand_at_press + scale (p_controller - p_controller_at_press)
//   R_hand = (R_controller R_controller_at_press^T) R_hand_at_press
//
// (all in the operator torso frame, the frame of the station contract); while it is released
// the hand holds and the controller may move freely, so pressing again re-anchors (the offset
// between controller and hand accumulates, as with a VR clutch). The target is clamped to a
// workspace box, and the command moves toward it at bounded linear speed and acceleration and
// bounded angular speed (a jump of the controller never steps the avatar's goal; with the speed
// bound alone, an rviz marker dragged at 30 Hz made the command a 30 Hz train of full-speed
// dashes and stops, which shook a pinched bar out of the avatar's hand).
//
// Hand: each toggle swaps the goal between the open and the closed set pose; the 20 glove-like
// readings (the layout of the operator's glove, hand_mapping.h) move from one pose to the other
// in hand_transition_s, as a human hand closes, so the avatar hand cannot tell them from a glove.
//
// Inputs arrive either as events (pressTrigger(), moveController(), releaseTrigger(),
// toggleHand()) or as a snapshot (apply()) that a user-interface thread hands to the control
// loop through a RealtimeBuffer: the snapshot counts presses and toggles, so a press, a drag and
// a release that all arrive between two control ticks still move the hand by the whole drag.
//
// Threading: one thread calls everything. Real time: no call allocates, locks or logs.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/hand_mapping.h"

namespace avatar_telemanip {
namespace control {

struct VrControllerParameters {
  double translation_scale = 1.0;               // [1] hand motion per controller motion, (0, 10]
  double max_linear_velocity_m_per_s = 0.5;     // [m/s] command speed, (0, 5]
  double max_angular_velocity_rad_per_s = 2.0;  // [rad/s] command turn rate, (0, 20]
  /// [m/s^2] command acceleration, (0, 50]: it brakes to stop at a still target.
  double max_linear_acceleration_m_per_s2 = 2.0;
  double quaternion_norm_tolerance = 1e-3;  // [1] |norm - 1| up to this is normalised, (0, 0.5]
  double hand_transition_s = 0.5;           // [s] open <-> closed, (0, 10]
  // Workspace of the commanded hand position in the torso frame [m], min < max per axis.
  Eigen::Vector3d workspace_min_m{-0.2, -0.9, -0.6};
  Eigen::Vector3d workspace_max_m{1.0, 0.9, 0.6};
  // The set hand poses as glove readings [rad] (finite, in [-pi, pi]).
  GloveVector open_glove_rad = GloveVector::Zero();
  GloveVector closed_glove_rad = defaultClosedGlove();

  /// A grip: the fingers and thumb flexed to 0.8 of a fist (the scenarios' grasp closure).
  static GloveVector defaultClosedGlove();
  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/// Verdict on one controller pose; every value but kAccepted leaves the controller unchanged.
enum class VrInputStatus : std::uint8_t {
  kAccepted = 0,
  kNonFinite,          // a NaN or inf in the position or quaternion
  kQuaternionNotUnit,  // |norm - 1| above quaternion_norm_tolerance
};
constexpr int kVrInputStatusCount = 3;
const char* toString(VrInputStatus status);

/// What a user interface knows of one controller, as a whole (see apply()).
struct VrControllerInput {
  bool trigger_held = false;
  std::uint64_t presses = 0;  // trigger presses so far
  std::uint64_t toggles = 0;  // hand toggles so far
  // The controller pose at the last press, and the latest one, in the torso frame.
  Eigen::Vector3d position_at_press_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation_at_press = Eigen::Quaterniond::Identity();
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

class VrController {
 public:
  /// Starts released, the hand open, the command at the given hand pose (torso frame; clamped to
  /// the workspace). Throws std::invalid_argument for invalid parameters or a non-finite or
  /// non-unit initial pose.
  VrController(const VrControllerParameters& parameters,
               const Eigen::Vector3d& initial_position_torso_hand_m,
               const Eigen::Quaterniond& initial_orientation_torso_hand);

  // --- events ------------------------------------------------------------------------------
  /// Trigger pressed with the controller at this pose: the clutch engages (anchors) here.
  VrInputStatus pressTrigger(const Eigen::Vector3d& position_torso_controller_m,
                             const Eigen::Quaterniond& orientation_torso_controller);
  /// The controller moved: while engaged the target follows, otherwise nothing changes.
  VrInputStatus moveController(const Eigen::Vector3d& position_torso_controller_m,
                               const Eigen::Quaterniond& orientation_torso_controller);
  /// Trigger released: the target holds where it is (the command still reaches it).
  void releaseTrigger();
  /// Swaps the hand goal between open and closed.
  void toggleHand();

  /// Applies a snapshot: new presses engage at position_at_press, the latest pose moves the
  /// target, new toggles swap the hand goal (an even number of them cancels), and a released
  /// trigger disengages after that last motion. Returns the worst verdict of the poses used.
  VrInputStatus apply(const VrControllerInput& input);

  /// One control tick of dt_s [s] (> 0, finite; otherwise nothing moves): the command moves
  /// toward the target at bounded speed, the readings toward the hand goal.
  void update(double dt_s);

  // --- outputs -----------------------------------------------------------------------------
  const Eigen::Vector3d& positionTorsoHandM() const { return command_position_m_; }
  const Eigen::Quaterniond& orientationTorsoHand() const { return command_orientation_; }
  const Eigen::Vector3d& targetPositionTorsoHandM() const { return target_position_m_; }
  const Eigen::Quaterniond& targetOrientationTorsoHand() const { return target_orientation_; }
  /// Glove-like readings of the hand [rad] (layout of hand_mapping.h).
  const GloveVector& gloveRad() const { return glove_rad_; }
  /// 0 open .. 1 closed, the readings' place between the two set poses.
  double closure() const { return closure_; }
  bool engaged() const { return engaged_; }
  bool handClosed() const { return closed_goal_; }
  std::uint64_t rejectedInputs() const { return rejected_; }
  const VrControllerParameters& parameters() const { return parameters_; }

 private:
  VrInputStatus check(const Eigen::Vector3d& position,
                      const Eigen::Quaterniond& orientation,
                      Eigen::Quaterniond& normalised);
  void clampTarget();

  VrControllerParameters parameters_;
  bool engaged_ = false;
  bool closed_goal_ = false;
  double closure_ = 0.0;
  std::uint64_t rejected_ = 0;
  std::uint64_t applied_presses_ = 0;
  std::uint64_t applied_toggles_ = 0;
  // Clutch anchors (torso frame).
  Eigen::Vector3d controller_at_press_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond controller_orientation_at_press_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d hand_at_press_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond hand_orientation_at_press_ = Eigen::Quaterniond::Identity();
  // Target (clutch output) and command (speed-limited toward the target).
  Eigen::Vector3d target_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond target_orientation_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d command_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d command_velocity_m_per_s_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond command_orientation_ = Eigen::Quaterniond::Identity();
  GloveVector glove_rad_ = GloveVector::Zero();
};

}  // namespace control
}  // namespace avatar_telemanip
