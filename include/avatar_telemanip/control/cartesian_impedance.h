// Cartesian impedance of a 7-joint arm toward a 6-D goal, with a null-space posture term
// (ROS-free, model-free: the caller hands in the model quantities of the tick).
//
//   tau_task = J^T (-S dp - D (J qd - v_goal) + Lambda (a_goal - Jdot qd))   Eq. (10), with
//                                                                           feed-forward
//   tau_null = N^T (-K_n (q - q_n) - D_n qd),  N^T = I - J^T Lambda J M^-1
//
//  - J: zero Jacobian of the hand frame (rows: linear, angular; base frame), M: joint mass matrix.
//  - dp = [p - p_goal; log(R R_goal^T)]: position error and rotation vector, base frame.
//  - S = diag(k_t, k_t, k_t, k_r, k_r, k_r). S acts on dp saturated (its translation and its
//    rotation each shortened to at most the error limits, setErrorLimits(); none by default):
//    a goal far from the hand pulls with at most S times the limit.
//  - Lambda = (J M^-1 J^T)^-1, the Cartesian mass (a small diagonal regularisation keeps it finite
//    near a singularity).
//  - D: per Cartesian axis, the critical damping of that axis' mass-spring pair scaled by the
//    damping ratio, D_ii = 2 zeta sqrt(S_ii m_i), with m_i = 1 / (J M^-1 J^T)_ii the mass that a
//    force along axis i alone accelerates (the other axes free, as the damping force of that
//    axis acts). The full design (D from Lambda^1/2 and S^1/2) costs an eigen-decomposition per
//    tick; Lambda_ii in place of m_i (m_i <= Lambda_ii) over-damps the axes coupled to light ones:
//    on the avatar arm it doubled the largest eigenvalue of M^-1 J^T D J dt (0.31 -> 0.62 at 100
//    Nm/rad) and made 200 Nm/rad chatter at the 1 Nm-per-tick limit.
//  - v_goal, a_goal: the goal's twist and acceleration (base frame); Jdot qd: the hand's bias
//    acceleration (what the hand accelerates by at qdd = 0). With the three zero the task term
//    is exactly Eq. (10), the impedance about a resting goal; fed forward, they make the error
//    dynamics Lambda e'' + D e' + S e = 0 about a moving goal (with the joint-space Coriolis term
//    tau_ca added by the caller), so the hand does not lag the goal by D v / S.
//  - N^T: the dynamically consistent null-space projector (J^{T+} = Lambda J M^-1), so the
//    posture torque creates no hand acceleration. D_n per joint: 2 zeta_n sqrt(K_n M_jj).
//
// Real time: compute() allocates nothing (fixed-size Eigen only). A non-finite input or result is
// reported by the return value; the torques are then zero.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {

struct CartesianImpedanceGains {
  double translational_stiffness_n_per_m = 0.0;  // [N/m]
  double rotational_stiffness_nm_per_rad = 0.0;  // [Nm/rad]
  double damping_ratio = 1.0;                    // [1] Cartesian
  double nullspace_stiffness_nm_per_rad = 0.0;   // [Nm/rad]
  double nullspace_damping_ratio = 1.0;          // [1]
};

/// Everything compute() reads for one tick. The caller fills it in place.
struct CartesianImpedanceInput {
  Jacobian6x7 jacobian = Jacobian6x7::Zero();            // zero Jacobian at the hand, base frame
  Matrix7d mass = Matrix7d::Identity();                  // joint-space mass matrix [kg m^2]
  Vector7d q_rad = Vector7d::Zero();                     // [rad]
  Vector7d qd_rad_per_s = Vector7d::Zero();              // [rad/s]
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // hand in base [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d goal_position_m = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond goal_orientation = Eigen::Quaterniond::Identity();
  Vector6d goal_twist = Vector6d::Zero();              // [m/s; rad/s] base frame
  Vector6d goal_acceleration = Vector6d::Zero();       // [m/s^2; rad/s^2] base frame
  Vector6d hand_bias_acceleration = Vector6d::Zero();  // Jdot qd [m/s^2; rad/s^2] base frame
  Vector7d nullspace_goal_rad = Vector7d::Zero();      // [rad] posture the null space pulls toward
};

class CartesianImpedance {
 public:
  /// regularisation: added to the diagonal of J M^-1 J^T before inverting it [1/kg, 1/(kg m^2)],
  /// >= 0 and finite; throws std::invalid_argument otherwise.
  explicit CartesianImpedance(double regularisation = 1e-6);

  /// The largest position error [m] and rotation error [rad] the stiffness acts on, both > 0
  /// (infinity: none); throws std::invalid_argument otherwise.
  void setErrorLimits(double max_position_error_m, double max_orientation_error_rad);

  /// One tick. Returns false (all outputs zero) when an input or a result is not finite.
  bool compute(const CartesianImpedanceInput& input, const CartesianImpedanceGains& gains);

  /// Rotation vector of R_current R_goal^T (base frame) [rad], along the shorter arc.
  static Eigen::Vector3d orientationError(const Eigen::Quaterniond& current,
                                          const Eigen::Quaterniond& goal);

  const Vector7d& taskTorque() const { return tau_task_nm_; }       // J^T F [Nm]
  const Vector7d& nullspaceTorque() const { return tau_null_nm_; }  // [Nm]
  const Vector6d& poseError() const { return pose_error_; }         // dp [m; rad]
  bool errorSaturated() const { return error_saturated_; }  // dp was shortened this tick
  const Vector6d& wrench() const { return wrench_; }                // F [N; Nm], base frame
  const Vector6d& twist() const { return twist_; }                  // J qd [m/s; rad/s]
  const Matrix6d& cartesianMass() const { return lambda_; }         // Lambda
  const Vector6d& damping() const { return damping_; }              // diag(D)

 private:
  double regularisation_;
  double max_position_error_m_;
  double max_orientation_error_rad_;
  bool error_saturated_ = false;
  Matrix7d mass_inverse_ = Matrix7d::Identity();
  Eigen::Matrix<double, 7, 6> minv_jt_ = Eigen::Matrix<double, 7, 6>::Zero();
  Matrix6d lambda_ = Matrix6d::Zero();
  Vector6d pose_error_ = Vector6d::Zero();
  Vector6d wrench_ = Vector6d::Zero();
  Vector6d twist_ = Vector6d::Zero();
  Vector6d damping_ = Vector6d::Zero();
  Vector7d tau_task_nm_ = Vector7d::Zero();
  Vector7d tau_null_nm_ = Vector7d::Zero();
};

}  // namespace control
}  // namespace avatar_telemanip
