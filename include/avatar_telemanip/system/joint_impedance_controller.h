// Joint-space impedance with minimum-jerk moves between joint poses (ROS-free), for procedures
// that move an arm through a list of poses on its own, such as the F/T calibration.
//
// Law, per tick (the robot adds its own gravity compensation, so none here):
//   tau = M(q) (w^2 (q_d - q) + 2 zeta w (qd_d - qd) + qdd_d) + C(q, qd) qd
// with (q_d, qd_d, qdd_d) on a minimum-jerk joint trajectory (Flash and Hogan) from where the
// move starts to its goal, M and C from the arm model, w = 2 pi frequency_hz. Scaling by the
// mass matrix gives every joint the same closed-loop frequency however light its link is, so
// the wrist is as stable as the shoulder at 1 kHz. The torque is limited per joint and its rate
// per tick before it leaves. A move lasts long enough that no joint's peak speed exceeds
// max_joint_speed_rad_per_s (a minimum-jerk move of length d in time T peaks at 1.875 d / T).
//
// Goals must lie joint_limit_margin_rad inside the model's joint limits; moveTo() refuses others.
// Real time: update() allocates nothing; a non-finite state is refused (status, no torque).
#pragma once

#include <memory>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace system {

struct JointImpedanceParams {
  double frequency_hz = 3.0;                // closed-loop natural frequency [Hz], (0, 20]
  double damping_ratio = 1.0;               // [0.3, 3]
  double max_joint_speed_rad_per_s = 1.0;   // peak speed of a move [rad/s], (0, 2]
  double min_move_duration_s = 0.5;         // [s], > 0
  double torque_rate_limit_nm_per_s = 400;  // [Nm/s], (0, 1000] (below the Panda's 1000)
  Vector7d torque_limit_nm =
      (Vector7d() << 60, 60, 60, 60, 10, 10, 10).finished();  // [Nm], each in (0, 87]
  double joint_limit_margin_rad = 0.2;                        // goals inside the limits [rad]
  double period_s = kControlPeriodS;                          // [s]

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

enum class JointControlStatus { kOk, kNonFiniteState, kWrongSize };

class JointImpedanceController {
 public:
  /// `model`: the arm chain (base to hand), cloned; a 7-joint chain is required.
  JointImpedanceController(const plant::ArmModel& model, const JointImpedanceParams& params);

  /// Starts a move from `q_start` (the measured joints) to `q_goal`. Returns false (and keeps
  /// the current trajectory) when the goal is non-finite or not joint_limit_margin_rad inside
  /// the limits. Not for the 1 kHz loop's hot path of another controller: no allocation, but it
  /// replans.
  bool moveTo(const Vector7d& q_start, const Vector7d& q_goal);
  /// As moveTo() with a given duration [s] (at least the speed-limited one).
  bool moveTo(const Vector7d& q_start, const Vector7d& q_goal, double min_duration_s);
  /// Holds `q` (a move of zero length).
  void hold(const Vector7d& q);

  /// One tick with the measured state; writes the torque command [Nm] (gravity excluded).
  JointControlStatus update(const Vector7d& q, const Vector7d& qd, Vector7d& tau_nm);

  /// True while the trajectory has not reached its goal (the arm itself may still settle).
  bool moving() const { return time_s_ < duration_s_; }
  double moveDurationS() const { return duration_s_; }
  const Vector7d& goal() const { return q_goal_; }
  /// Desired joints of the last update() [rad].
  const Vector7d& desired() const { return q_desired_; }
  /// True when q lies joint_limit_margin_rad inside the limits.
  bool withinMargin(const Vector7d& q) const;

  /// The model, set to the state of the last update() (kinematics for the caller).
  const plant::ArmModel& model() const { return *model_; }
  const JointImpedanceParams& params() const { return params_; }

 private:
  std::unique_ptr<plant::ArmModel> model_;
  JointImpedanceParams params_;
  Vector7d q_start_ = Vector7d::Zero();
  Vector7d q_goal_ = Vector7d::Zero();
  Vector7d q_desired_ = Vector7d::Zero();
  double duration_s_ = 0.0;
  double time_s_ = 0.0;
  bool started_ = false;  // a move or hold was given; before it update() holds the measured q
  Vector7d tau_previous_ = Vector7d::Zero();
  Eigen::MatrixXd mass_;      // preallocated (7 x 7)
  Eigen::VectorXd coriolis_;  // preallocated (7)
};

}  // namespace system
}  // namespace avatar_telemanip
