// Predictive avatar limit avoidance, Eq. (8) (ROS-free).
//
// The avatar executes the operator's hand pose with a Cartesian impedance controller and the
// network in between, so its measured joints arrive up to ~200 ms late. This model predicts
// where the avatar arm will be: inverse kinematics of the operator's current hand pose on a
// model of the avatar arm, joint velocities from a low-pass filtered derivative of the
// predicted joints, Eq. (5)-(7) on the predicted joints against the avatar's limits, and the
// resulting avatar joint torques carried to the operator arm through the common hand frame:
//   tau_la = J_O^T (J_A^T)^+ tau_la_model                                     // Eq. (8)
// with J_O, J_A the body Jacobians at the hand frames (so the wrench in between is in the hand
// frame) and a damped pseudo-inverse that fades in as J_A approaches a singularity.
//
// Seeding. When new avatar joints have arrived, the IK starts from them, not from the model's
// own last solution. The avatar arm is redundant (7 joints for a 6-D pose): the IK result
// depends on its seed along the self-motion of the elbow. Chaining the model's own solutions
// lets that free elbow angle drift away from the real arm's (the real arm's elbow is set by its
// own null-space controller, contacts and reflexes), and joint-limit distances are then
// computed for an arm that is not there. Seeding from the measurement re-anchors the prediction
// on the real arm's branch every time it arrives, so the prediction only adds the motion the
// avatar has not yet made; the model's own solution seeds only the ticks without new joints.
//
// Frames: the operator hand pose comes in the operator torso frame and is the goal of the
// avatar hand in the avatar torso frame; pose_torso_base (avatar torso -> the avatar arm
// model's base link, from the avatar description) carries it into the model's base frame.
//
// Real time: update() allocates nothing (the IK works on preallocated storage).
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/limit_avoidance.h"
#include "avatar_telemanip/control/low_pass_filter.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

/// Eq. (5)-(7)'s parameters for the predicted avatar: the operator's (t_p = 10 deg, the gains),
/// except the velocity threshold t_v = 1.0 rad/s (57 deg/s, the operator's 40 deg/s). The avatar
/// reaches the operator's motion through its impedance controller, a few ms late and overshooting
/// a reversal of the motion: waving (config/scenarios/waving.yaml), its joint 1 went from -0.3
/// to -2.15 rad/s in 35 ms while the prediction, at the operator's threshold, had 10 ms of the
/// zone to slow the hand; with 57 deg/s one velocity stop remains where there were two
/// (teleop_sim --scenarios waving, with and without --no-avatar-prediction; the same from 0.9
/// to 1.1 rad/s).
inline LimitAvoidanceParams avatarLimitDefaults() {
  LimitAvoidanceParams p;
  p.velocity_threshold_rad_per_s = 1.0;
  return p;
}

struct PredictiveAvatarModelParams {
  LimitAvoidanceParams limits = avatarLimitDefaults();  // Eq. (5)-(7) on the avatar joints
  /// Cut-off of the filtered derivative giving the predicted joint velocities [Hz],
  /// (0, 0.5/period).
  double velocity_cutoff_hz = 20.0;
  /// A predicted joint that moves by more than this times its velocity limit in one tick has
  /// switched IK solution (the redundant arm's self-motion), it did not move: the derivative
  /// restarts from the new solution, keeping its rate, instead of reporting a velocity spike
  /// [-], >= 1.
  double jump_velocity_factor = 2.0;
  /// IK per tick: iteration budget (> 0) and tolerances (> 0) [m], [rad]. Tight tolerances: a
  /// loose one leaves the solution anywhere along a poorly conditioned direction, and its
  /// tick-to-tick wander becomes a false velocity.
  int ik_max_iterations = 30;
  double ik_position_tolerance_m = 1e-6;
  double ik_orientation_tolerance_rad = 1e-6;
  /// Damped pseudo-inverse of J_A^T: damping starts when the smallest singular value of J_A
  /// falls below singular_threshold and reaches max_damping at a singularity [-], > 0.
  double singular_threshold = 0.05;
  double max_damping = 0.05;
  /// Bounds on the hand-frame wrench handed to the operator [N], [Nm], > 0.
  double max_force_n = 40.0;
  double max_torque_nm = 5.0;
  double period_s = kControlPeriodS;  // [s], > 0

  void validate() const;
};

enum class PredictionStatus {
  kOk,
  kIkNotConverged,  // best IK solution used (within limits); the goal may be out of reach
  kNonFinite,       // no usable prediction this tick: tau_la = 0
};
const char* toString(PredictionStatus status);

struct PredictiveAvatarModelOutput {
  Vector7d q_rad = Vector7d::Zero();           // predicted avatar joints
  Vector7d qd_rad_per_s = Vector7d::Zero();    // predicted avatar joint velocities
  Vector7d tau_model_nm = Vector7d::Zero();    // Eq. (6) on the predicted avatar joints
  Vector7d alpha = Vector7d::Ones();           // Eq. (7) on the predicted avatar joints
  Vector6d wrench_in_hand = Vector6d::Zero();  // (J_A^T)^+ tau_model, bounded
  Vector7d tau_la_nm = Vector7d::Zero();       // Eq. (8), operator joints
  double min_singular_value = 0.0;             // of J_A [-]
  double damping = 0.0;                        // of the pseudo-inverse [-]
  bool seeded_from_measurement = false;
  bool solution_jumped = false;  // IK switched solution this tick (see jump_velocity_factor)
  plant::IkResult ik;
  PredictionStatus status = PredictionStatus::kOk;
};

class PredictiveAvatarModel {
 public:
  /// avatar_model: a 7-joint model of the avatar arm (cloned; the caller's model is untouched).
  /// pose_torso_base: avatar torso -> avatar arm model base. initial_q_rad: seed until avatar
  /// joints arrive (the avatar's home configuration). Throws std::invalid_argument.
  PredictiveAvatarModel(const plant::ArmModel& avatar_model,
                        const Eigen::Isometry3d& pose_torso_base,
                        const Vector7d& initial_q_rad,
                        const PredictiveAvatarModelParams& params = {});
  ~PredictiveAvatarModel();

  /// Takes new parameters (validated; throws std::invalid_argument); filter states are kept.
  void setParams(const PredictiveAvatarModelParams& params);
  const PredictiveAvatarModelParams& params() const { return params_; }

  /// Forgets the motion history and seeds the next IK from q_rad.
  void reset(const Vector7d& q_rad);

  /// One tick. pose_torso_hand: the operator hand pose in the operator torso frame (= the avatar
  /// hand's goal in the avatar torso frame). measured_q_rad: new avatar joints received since
  /// the last tick, or nullptr. operator_body_jacobian: J_O at the operator hand frame.
  /// velocity_share in [0, 1]: the weight of Eq. (5)-(7)'s velocity part
  /// (LimitAvoidance::compute); below 1 while the avatar does not follow the commands (stopped,
  /// holding, fading in), when the predicted velocities are not the arm's.
  PredictionStatus update(const Eigen::Isometry3d& pose_torso_hand,
                          const Vector7d* measured_q_rad,
                          const Jacobian6x7& operator_body_jacobian,
                          PredictiveAvatarModelOutput& out,
                          double velocity_share = 1.0);

  const Eigen::Isometry3d& poseTorsoBase() const { return pose_torso_base_; }
  const plant::ArmModel& model() const { return *model_; }

 private:
  PredictiveAvatarModelParams params_;
  std::unique_ptr<plant::ArmModel> model_;
  std::unique_ptr<plant::InverseKinematics> ik_;
  std::unique_ptr<LimitAvoidance> limits_;
  FilteredDerivative<7> velocity_filter_;
  LimitAvoidanceOutput limit_out_;
  Vector7d velocity_limit_ = Vector7d::Zero();  // avatar joints [rad/s]
  Eigen::Isometry3d pose_torso_base_;
  Eigen::Isometry3d pose_base_torso_;
  Eigen::VectorXd seed_q_;      // preallocated, 7
  Eigen::VectorXd solution_q_;  // preallocated, 7
  Eigen::VectorXd velocity_q_;  // preallocated, 7
  Eigen::MatrixXd jacobian_;    // preallocated, 6 x 7
  bool has_history_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
