#include "avatar_telemanip/control/cartesian_impedance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace avatar_telemanip {
namespace control {

namespace {

/// Inverse of a small symmetric positive definite matrix by Cholesky, in plain loops (Eigen's
/// blocked triangular solves cost more than the arithmetic at these sizes). Returns false when
/// the matrix is not positive definite.
template <int N>
bool inverseSpd(const Eigen::Matrix<double, N, N>& a, Eigen::Matrix<double, N, N>& inverse) {
  Eigen::Matrix<double, N, N> l = Eigen::Matrix<double, N, N>::Zero();  // a = l l^T
  for (int j = 0; j < N; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k)
      d -= l(j, k) * l(j, k);
    if (!(d > 0.0))
      return false;
    l(j, j) = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k)
        s -= l(i, k) * l(j, k);
      l(i, j) = s / l(j, j);
    }
  }
  Eigen::Matrix<double, N, N> l_inverse = Eigen::Matrix<double, N, N>::Zero();  // lower
  for (int j = 0; j < N; ++j) {
    l_inverse(j, j) = 1.0 / l(j, j);
    for (int i = j + 1; i < N; ++i) {
      double s = 0.0;
      for (int k = j; k < i; ++k)
        s -= l(i, k) * l_inverse(k, j);
      l_inverse(i, j) = s / l(i, i);
    }
  }
  // a^-1 = l^-T l^-1, symmetric.
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = 0.0;
      for (int k = i; k < N; ++k)
        s += l_inverse(k, i) * l_inverse(k, j);
      inverse(i, j) = s;
      inverse(j, i) = s;
    }
  }
  return true;
}

}  // namespace

CartesianImpedance::CartesianImpedance(double regularisation)
    : regularisation_(regularisation),
      max_position_error_m_(std::numeric_limits<double>::infinity()),
      max_orientation_error_rad_(std::numeric_limits<double>::infinity()) {
  if (!(regularisation >= 0.0 && std::isfinite(regularisation))) {
    throw std::invalid_argument("CartesianImpedance regularisation = " +
                                std::to_string(regularisation) + " must be finite and >= 0");
  }
}

void CartesianImpedance::setErrorLimits(double max_position_error_m,
                                        double max_orientation_error_rad) {
  if (!(max_position_error_m > 0.0) || !(max_orientation_error_rad > 0.0)) {
    throw std::invalid_argument("CartesianImpedance error limits " +
                                std::to_string(max_position_error_m) + " m, " +
                                std::to_string(max_orientation_error_rad) + " rad must be > 0");
  }
  max_position_error_m_ = max_position_error_m;
  max_orientation_error_rad_ = max_orientation_error_rad;
}

Eigen::Vector3d CartesianImpedance::orientationError(const Eigen::Quaterniond& current,
                                                     const Eigen::Quaterniond& goal) {
  Eigen::Quaterniond error = current * goal.conjugate();
  if (error.w() < 0.0) {
    error.coeffs() = -error.coeffs();
  }
  const double sin_half = error.vec().norm();
  if (sin_half < 1e-12) {
    return 2.0 * error.vec();
  }
  const double angle = 2.0 * std::atan2(sin_half, error.w());
  return (angle / sin_half) * error.vec();
}

bool CartesianImpedance::compute(const CartesianImpedanceInput& in,
                                 const CartesianImpedanceGains& gains) {
  tau_task_nm_.setZero();
  tau_null_nm_.setZero();
  wrench_.setZero();
  const bool inputs_finite =
      in.jacobian.allFinite() && in.mass.allFinite() && in.q_rad.allFinite() &&
      in.qd_rad_per_s.allFinite() && in.position_m.allFinite() &&
      in.orientation.coeffs().allFinite() && in.goal_position_m.allFinite() &&
      in.goal_orientation.coeffs().allFinite() && in.goal_twist.allFinite() &&
      in.goal_acceleration.allFinite() && in.hand_bias_acceleration.allFinite() &&
      in.nullspace_goal_rad.allFinite();
  if (!inputs_finite) {
    return false;
  }

  // Cartesian mass Lambda = (J M^-1 J^T)^-1. Both matrices are symmetric positive definite (a
  // failed factorisation means a mass matrix that is not).
  if (!inverseSpd<7>(in.mass, mass_inverse_)) {
    return false;
  }
  minv_jt_.noalias() = mass_inverse_ * in.jacobian.transpose();
  Matrix6d lambda_inverse;
  lambda_inverse.noalias() = in.jacobian * minv_jt_;
  lambda_inverse.diagonal().array() += regularisation_;
  if (!inverseSpd<6>(lambda_inverse, lambda_)) {
    return false;
  }

  pose_error_.head<3>() = in.position_m - in.goal_position_m;
  pose_error_.tail<3>() = orientationError(in.orientation, in.goal_orientation);
  twist_.noalias() = in.jacobian * in.qd_rad_per_s;

  Vector6d stiffness;
  stiffness.head<3>().setConstant(gains.translational_stiffness_n_per_m);
  stiffness.tail<3>().setConstant(gains.rotational_stiffness_nm_per_rad);
  for (int i = 0; i < 6; ++i) {
    // The mass a force along axis i alone accelerates: 1 / (J M^-1 J^T)_ii.
    const double axis_mass = 1.0 / lambda_inverse(i, i);
    damping_[i] = 2.0 * gains.damping_ratio * std::sqrt(std::max(0.0, stiffness[i] * axis_mass));
  }

  // The error the stiffness acts on, each part shortened to its limit.
  Vector6d spring_error = pose_error_;
  error_saturated_ = false;
  const double position_error = pose_error_.head<3>().norm();
  if (position_error > max_position_error_m_) {
    spring_error.head<3>() *= max_position_error_m_ / position_error;
    error_saturated_ = true;
  }
  const double orientation_error = pose_error_.tail<3>().norm();
  if (orientation_error > max_orientation_error_rad_) {
    spring_error.tail<3>() *= max_orientation_error_rad_ / orientation_error;
    error_saturated_ = true;
  }

  // Eq. (10), with the goal's motion fed forward.
  wrench_ = -stiffness.cwiseProduct(spring_error) - damping_.cwiseProduct(twist_ - in.goal_twist);
  wrench_.noalias() += lambda_ * (in.goal_acceleration - in.hand_bias_acceleration);
  tau_task_nm_.noalias() = in.jacobian.transpose() * wrench_;

  // Posture torque, projected so that it does not accelerate the hand.
  Vector7d tau_posture;
  for (int j = 0; j < kArmDof; ++j) {
    const double joint_damping =
        2.0 * gains.nullspace_damping_ratio *
        std::sqrt(std::max(0.0, gains.nullspace_stiffness_nm_per_rad * in.mass(j, j)));
    tau_posture[j] =
        -gains.nullspace_stiffness_nm_per_rad * (in.q_rad[j] - in.nullspace_goal_rad[j]) -
        joint_damping * in.qd_rad_per_s[j];
  }
  Vector7d minv_tau;
  minv_tau.noalias() = mass_inverse_ * tau_posture;
  Vector6d task_part;
  task_part.noalias() = lambda_ * (in.jacobian * minv_tau);
  tau_null_nm_ = tau_posture;
  tau_null_nm_.noalias() -= in.jacobian.transpose() * task_part;

  if (!tau_task_nm_.allFinite() || !tau_null_nm_.allFinite() || !wrench_.allFinite()) {
    tau_task_nm_.setZero();
    tau_null_nm_.setZero();
    wrench_.setZero();
    return false;
  }
  return true;
}

}  // namespace control
}  // namespace avatar_telemanip
