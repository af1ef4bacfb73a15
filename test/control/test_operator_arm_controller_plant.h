// A small deterministic operator station for the operator arm controller's tests: one Panda
// arm (gravity compensated by the robot, so gravity is left out), its wrist F/T sensor, and a
// human modelled as a 6-D spring-damper that pulls the hand frame toward an intended pose.
//
//   M(q) qdd = tau + J_b^T F_human - C(q, qd) qd,   semi-implicit Euler at 1 ms,
//
// J_b the body Jacobian at the hand frame, F_human the human's wrench on the hand (hand frame).
// The F/T sensor reads F_human sampled at 500 Hz and low-pass filtered at 15 Hz, as the real
// sensor. The full station simulator (contacts, hands, avatar) is another component.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/low_pass_filter.h"
#include "avatar_telemanip/control/operator_arm_controller.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace test {

inline std::string urdfPath(const std::string& name) {
  return std::string(AVATAR_TELEMANIP_URDF_DIR) + "/" + name;
}

/// Pose of link `link` in the frame of link `root`, both in the same URDF chain root -> tip.
inline Eigen::Isometry3d fixedPose(const plant::ArmModel& root_to_tip, const std::string& link) {
  const int index = root_to_tip.linkIndex(link);
  if (index < 0) {
    throw std::runtime_error("fixedPose: no link " + link);
  }
  return root_to_tip.linkPose(index);
}

/// The human: a spring-damper between the hand frame and an intended pose (both in the arm's
/// base frame), with an optional bound on the force and torque.
struct HumanParams {
  double stiffness_n_per_m = 400.0;   // [N/m]
  double damping_n_s_per_m = 25.0;    // [N s/m]
  double stiffness_nm_per_rad = 8.0;  // [Nm/rad]
  double damping_nm_s_per_rad = 0.4;  // [Nm s/rad]
  double max_force_n = 1e9;           // [N]
  double max_torque_nm = 1e9;         // [Nm]
};

class OperatorTestPlant {
 public:
  OperatorTestPlant(const plant::ArmModel& model, const Vector7d& q0_rad)
      : model_(model.clone()),
        q_(q0_rad),
        qd_(Vector7d::Zero()),
        sensor_filter_(15.0, kControlPeriodS),
        qx_(Eigen::VectorXd::Zero(7)),
        qdx_(Eigen::VectorXd::Zero(7)),
        vec_(Eigen::VectorXd::Zero(7)),
        mass_(Eigen::MatrixXd::Zero(7, 7)),
        jac_(Eigen::MatrixXd::Zero(6, 7)) {
    sensor_filter_.reset(Vector6d::Zero());
    realize();
  }

  /// Human wrench on the hand (hand frame) for an intended pose and twist in the base frame.
  Vector6d humanWrench(
      const HumanParams& h,
      const Eigen::Isometry3d& goal_in_base,
      const Eigen::Vector3d& goal_velocity_in_base = Eigen::Vector3d::Zero()) const {
    const Eigen::Isometry3d pose = model_->tipPose();
    const Eigen::Matrix3d r = pose.linear();
    Vector6d twist_in_base;
    twist_in_base.noalias() = zero_jacobian_ * qd_;
    Eigen::Vector3d force =
        h.stiffness_n_per_m * (goal_in_base.translation() - pose.translation()) +
        h.damping_n_s_per_m * (goal_velocity_in_base - twist_in_base.head<3>());
    const Eigen::AngleAxisd error(goal_in_base.linear() * r.transpose());
    Eigen::Vector3d torque = h.stiffness_nm_per_rad * error.angle() * error.axis() -
                             h.damping_nm_s_per_rad * twist_in_base.tail<3>();
    if (force.norm() > h.max_force_n)
      force *= h.max_force_n / force.norm();
    if (torque.norm() > h.max_torque_nm)
      torque *= h.max_torque_nm / torque.norm();
    Vector6d wrench;
    wrench << r.transpose() * force, r.transpose() * torque;
    return wrench;
  }

  /// One 1 ms step with the commanded torque and the human's wrench (hand frame).
  void step(const Vector7d& tau_nm, const Vector6d& human_wrench_in_hand) {
    // The sensor samples at 500 Hz (every other tick) and filters at 15 Hz.
    if (tick_ % 2 == 0)
      sample_ = human_wrench_in_hand;
    sensor_filter_.update(sample_);
    ++tick_;

    model_->massMatrix(mass_);
    model_->coriolisTorques(vec_);
    const Vector7d rhs =
        tau_nm + body_jacobian_.transpose() * human_wrench_in_hand - Vector7d(vec_);
    const Vector7d qdd = Matrix7d(mass_).ldlt().solve(rhs);
    qd_ += kControlPeriodS * qdd;
    q_ += kControlPeriodS * qd_;
    realize();
  }

  control::OperatorRobotState state() const {
    control::OperatorRobotState s;
    s.stamp_ns = tick_ * 1000000;
    s.q_rad = q_;
    s.qd_rad_per_s = qd_;
    s.ft_wrench_in_hand = sensor_filter_.value();
    s.mode = plant::ArmMode::kMoving;
    return s;
  }

  const Vector7d& q() const { return q_; }
  const Vector7d& qd() const { return qd_; }
  Eigen::Isometry3d tipPose() const { return model_->tipPose(); }
  const plant::ArmModel& model() const { return *model_; }
  std::int64_t tick() const { return tick_; }

 private:
  void realize() {
    qx_ = q_;
    qdx_ = qd_;
    model_->setState(qx_, qdx_, false);
    model_->bodyJacobian(jac_);
    body_jacobian_ = jac_;
    model_->zeroJacobian(jac_);
    zero_jacobian_ = jac_;
  }

  std::unique_ptr<plant::ArmModel> model_;
  Vector7d q_;
  Vector7d qd_;
  control::LowPassFilter<6> sensor_filter_;
  Vector6d sample_ = Vector6d::Zero();
  std::int64_t tick_ = 0;
  Jacobian6x7 body_jacobian_ = Jacobian6x7::Zero();
  Jacobian6x7 zero_jacobian_ = Jacobian6x7::Zero();
  Eigen::VectorXd qx_, qdx_, vec_;
  Eigen::MatrixXd mass_, jac_;
};

}  // namespace test
}  // namespace avatar_telemanip
