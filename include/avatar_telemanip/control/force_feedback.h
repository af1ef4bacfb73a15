// Force feedback term of the operator arm controller, Eq. (3) and (4) (ROS-free).
//
// The avatar reports two wrenches in the common hand frame (centre of the palm, x along the
// middle finger, z out of the palm), both as the wrench the environment exerts ON the avatar
// hand, about the hand origin, rows [force (3); torque (3)]:
//  - the wrist F/T sensor wrench, bias- and load-corrected (the primary feedback source);
//  - the arm's own external-wrench estimate f_panda, which also sees contacts of the lower arm
//    that the wrist sensor cannot see.
// The operator feels what the avatar hand feels: the displayed wrench is applied by the
// operator arm to the operator's hand in the same hand-frame direction (a force pushing the
// avatar hand back pushes the operator's hand back), tau = J_O^T W with J_O the operator's body
// Jacobian at its hand frame.
//
// Real time: update() allocates nothing.
#pragma once

#include <Eigen/Core>

#include "avatar_telemanip/control/low_pass_filter.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

struct ForceFeedbackParams {
  /// Gain on the displayed wrench (1 = the operator feels the avatar's wrench) [-], [0, 10].
  double feedback_gain = 1.0;
  /// Scale on the displayed torque, on top of feedback_gain [-], [0, 1]. The wrist loop is the
  /// stiff one: a hand held in contact turns back with the avatar's rotational stiffness
  /// (150 Nm/rad) on the operator's wrist, whose human side holds with about 3 Nm/rad, so the
  /// displayed torque sets the operator's wrist ringing at 25-28 Hz (through the F/T sensor's
  /// 15 Hz low-pass), above the observer's bin; in the whole system (tools/teleop_sim, puzzle and
  /// handshake) that ended in joint-velocity stops of the avatar's wrist at 1.0, and none at 0.3.
  /// The force is displayed in full.
  double torque_scale = 0.3;
  /// Cut-off of the low-pass filters on f_panda and f_sensor in Eq. (3) [Hz], (0, 0.5/period).
  /// It bounds the bandwidth of the lower-arm loop: a forearm resting on the table, displayed
  /// through f_diff, chatters at 17 Hz (on and off every 58 ms, up to 128 N) with 5 Hz, and
  /// still with 3 Hz (120 N); with 2 Hz it rests at up to 19 N and the operator feels it (the
  /// lower_arm_rest scenario in the whole system, `teleop_sim --diff-cutoff-hz`; with 30 ms
  /// each way 22 N). The wrist sensor's own feedback does not pass these filters.
  double diff_cutoff_hz = 2.0;
  /// Cut-off of a first-order low-pass on the displayed sensor wrench [Hz], 0 (none) or
  /// (0, 0.5/period). It bounds the bandwidth of the hand loop: what the avatar hand holds swings
  /// with it, and fed back unfiltered its inertia closed a loop through the operator's light,
  /// weightless-moving wrist that rang at 17.6 Hz. Lifting the 1 kg vase (vase_place_harsh) the
  /// operator's joint 6 swung at +-2 rad/s and the avatar's wrist met its velocity limit 0.4-0.7
  /// s into the lift; with 10 Hz the vase is lifted and carried without a stop (also with 6 Hz;
  /// `teleop_sim --feedback-cutoff-hz`). The observer watches the unfiltered force.
  double sensor_cutoff_hz = 10.0;
  /// f_diff magnitudes below this are not displayed (the arm's estimate carries model errors of a
  /// few newtons); above it the magnitude is reduced by it, so the term is continuous [N], >= 0.
  double diff_deadband_n = 1.0;
  /// Display f_diff at all (false: the sensor wrench only).
  bool diff_enabled = true;
  /// Bounds on the displayed force and torque (before the Jacobian) [N], [Nm], > 0.
  double max_force_n = 100.0;
  double max_torque_nm = 10.0;
  double period_s = kControlPeriodS;  // [s], > 0

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

struct ForceFeedbackOutput {
  Eigen::Vector3d f_diff_n = Eigen::Vector3d::Zero();  // Eq. (3) after the deadband [N], hand
  /// Force watched by the oscillation observer: sensor force + f_diff, before the gain [N], hand.
  Eigen::Vector3d observed_force_n = Eigen::Vector3d::Zero();
  Vector6d wrench_in_hand = Vector6d::Zero();  // displayed wrench (gain applied, bounded)
  Vector7d tau_sensor_nm = Vector7d::Zero();   // J_O^T (gain * sensor wrench)
  Vector7d tau_diff_nm = Vector7d::Zero();     // J_O^T (gain * [f_diff; 0])
  Vector7d tau_f_nm = Vector7d::Zero();        // Eq. (4): tau_sensor + tau_diff
};

class ForceFeedback {
 public:
  explicit ForceFeedback(const ForceFeedbackParams& params = {});

  /// Takes new parameters (validated; throws std::invalid_argument). Filter states are kept.
  void setParams(const ForceFeedbackParams& params);
  const ForceFeedbackParams& params() const { return params_; }

  /// Starts the filters at the given wrenches (no transient from zero).
  void reset(const Vector6d& sensor_wrench_in_hand, const Vector6d& panda_wrench_in_hand);

  /// One tick. body_jacobian: operator body Jacobian at the hand frame (rows linear, angular).
  /// Inputs must be finite (the caller validates them).
  void update(const Vector6d& sensor_wrench_in_hand,
              const Vector6d& panda_wrench_in_hand,
              const Jacobian6x7& body_jacobian,
              ForceFeedbackOutput& out);

 private:
  ForceFeedbackParams params_;
  LowPassFilter<3> panda_force_filter_;
  LowPassFilter<3> sensor_force_filter_;
  LowPassFilter<6> display_filter_;  // sensor wrench as displayed (sensor_cutoff_hz)
  bool initialised_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
