#include "avatar_telemanip/control/predictive_avatar_model.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

plant::IkOptions ikOptions(const PredictiveAvatarModelParams& params) {
  plant::IkOptions options;
  options.position_tolerance_m = params.ik_position_tolerance_m;
  options.orientation_tolerance_rad = params.ik_orientation_tolerance_rad;
  options.max_iterations = params.ik_max_iterations;
  options.max_restarts = 0;
  return options;
}

Vector7d fixedVector(const Eigen::VectorXd& v) {
  return Vector7d(v);
}

}  // namespace

const char* toString(PredictionStatus status) {
  static constexpr EnumName<PredictionStatus> kNames[] = {
      {PredictionStatus::kOk, "ok"},
      {PredictionStatus::kIkNotConverged, "IK not converged (best solution used)"},
      {PredictionStatus::kNonFinite, "non-finite prediction (tau_la = 0)"},
  };
  return nameOf(status, kNames);
}

void PredictiveAvatarModelParams::validate() const {
  limits.validate();
  const char* o = "PredictiveAvatarModelParams";
  require(finitePositive(period_s), o, "period_s", "finite and > 0 [s]");
  require(finitePositive(velocity_cutoff_hz) && velocity_cutoff_hz < 0.5 / period_s, o,
          "velocity_cutoff_hz", "in (0, 0.5 / period_s) [Hz]");
  require(std::isfinite(jump_velocity_factor) && jump_velocity_factor >= 1.0, o,
          "jump_velocity_factor", "finite and >= 1");
  require(ik_max_iterations > 0 && ik_max_iterations <= 1000, o, "ik_max_iterations",
          "in [1, 1000]");
  require(finitePositive(ik_position_tolerance_m), o, "ik_position_tolerance_m",
          "finite and > 0 [m]");
  require(finitePositive(ik_orientation_tolerance_rad), o, "ik_orientation_tolerance_rad",
          "finite and > 0 [rad]");
  require(finitePositive(singular_threshold), o, "singular_threshold", "finite and > 0");
  require(finitePositive(max_damping), o, "max_damping", "finite and > 0");
  require(finitePositive(max_force_n), o, "max_force_n", "finite and > 0 [N]");
  require(finitePositive(max_torque_nm), o, "max_torque_nm", "finite and > 0 [Nm]");
}

PredictiveAvatarModel::PredictiveAvatarModel(const plant::ArmModel& avatar_model,
                                             const Eigen::Isometry3d& pose_torso_base,
                                             const Vector7d& initial_q_rad,
                                             const PredictiveAvatarModelParams& params)
    : params_(validated(params)),
      velocity_filter_(params.velocity_cutoff_hz, params.period_s),
      pose_torso_base_(pose_torso_base),
      pose_base_torso_(pose_torso_base.inverse()),
      seed_q_(Eigen::VectorXd::Zero(kArmDof)),
      solution_q_(Eigen::VectorXd::Zero(kArmDof)),
      velocity_q_(Eigen::VectorXd::Zero(kArmDof)),
      jacobian_(Eigen::MatrixXd::Zero(6, kArmDof)) {
  if (avatar_model.dof() != kArmDof) {
    throw std::invalid_argument("PredictiveAvatarModel: the avatar model must have 7 joints");
  }
  if (!pose_torso_base.matrix().allFinite() || !initial_q_rad.allFinite()) {
    throw std::invalid_argument(
        "PredictiveAvatarModel: pose_torso_base and initial_q_rad must be "
        "finite");
  }
  model_ = avatar_model.clone();
  ik_ = std::make_unique<plant::InverseKinematics>(*model_, ikOptions(params_));
  velocity_limit_ = fixedVector(model_->velocityLimits());
  limits_ = std::make_unique<LimitAvoidance>(params_.limits, fixedVector(model_->lowerLimits()),
                                             fixedVector(model_->upperLimits()),
                                             fixedVector(model_->velocityLimits()));
  reset(initial_q_rad);
}

PredictiveAvatarModel::~PredictiveAvatarModel() = default;

void PredictiveAvatarModel::setParams(const PredictiveAvatarModelParams& params) {
  params.validate();
  if (params.period_s != params_.period_s) {
    throw std::invalid_argument(
        "PredictiveAvatarModelParams.period_s cannot change after construction");
  }
  velocity_filter_.setCutoff(params.velocity_cutoff_hz);
  ik_->setOptions(ikOptions(params));
  limits_->setParams(params.limits);
  params_ = params;
}

void PredictiveAvatarModel::reset(const Vector7d& q_rad) {
  // The IK wants a seed within the limits.
  seed_q_ = q_rad.cwiseMax(fixedVector(model_->lowerLimits()))
                .cwiseMin(fixedVector(model_->upperLimits()));
  solution_q_ = seed_q_;
  has_history_ = false;
  velocity_filter_.reset();
}

PredictionStatus PredictiveAvatarModel::update(const Eigen::Isometry3d& pose_torso_hand,
                                               const Vector7d* measured_q_rad,
                                               const Jacobian6x7& operator_body_jacobian,
                                               PredictiveAvatarModelOutput& out,
                                               double velocity_share) {
  // Seed: the newest measured avatar joints when they arrived, else the last prediction.
  out.seeded_from_measurement = measured_q_rad != nullptr && measured_q_rad->allFinite();
  if (out.seeded_from_measurement) {
    seed_q_ = measured_q_rad->cwiseMax(fixedVector(model_->lowerLimits()))
                  .cwiseMin(fixedVector(model_->upperLimits()));
  } else {
    seed_q_ = solution_q_;
  }

  const Eigen::Isometry3d goal_in_base = pose_base_torso_ * pose_torso_hand;
  out.ik = ik_->solve(goal_in_base, seed_q_, solution_q_);
  if (!solution_q_.allFinite()) {
    solution_q_ = seed_q_;
    has_history_ = false;
    velocity_filter_.reset();
    out.tau_model_nm.setZero();
    out.alpha.setOnes();
    out.wrench_in_hand.setZero();
    out.tau_la_nm.setZero();
    out.status = PredictionStatus::kNonFinite;
    return out.status;
  }
  out.q_rad = solution_q_;
  out.solution_jumped = false;
  if (!has_history_) {
    velocity_filter_.reset(out.q_rad);
    has_history_ = true;
  } else {
    const double max_step = params_.jump_velocity_factor * params_.period_s;
    const Vector7d step = out.q_rad - velocity_filter_.lastPosition();
    if ((step.cwiseAbs().array() > max_step * velocity_limit_.array()).any()) {
      out.solution_jumped = true;
      velocity_filter_.reset(out.q_rad, velocity_filter_.value());
    }
  }
  out.qd_rad_per_s = velocity_filter_.update(out.q_rad);

  // Eq. (5)-(7) on the predicted avatar joints.
  limits_->compute(out.q_rad, out.qd_rad_per_s, limit_out_, velocity_share);
  out.tau_model_nm = limit_out_.torque_nm;
  out.alpha = limit_out_.alpha;

  // Eq. (8): hand-frame wrench that produces tau_model on the avatar (least squares, damped near
  // singularities), felt by the operator through J_O^T.
  velocity_q_ = out.qd_rad_per_s;
  model_->setState(solution_q_, velocity_q_, false);
  model_->bodyJacobian(jacobian_);
  const Jacobian6x7 jacobian_avatar = jacobian_;
  Matrix6d jjt;
  jjt.noalias() = jacobian_avatar * jacobian_avatar.transpose();
  Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(jjt);
  const Vector6d eigenvalues = eigen.eigenvalues().cwiseMax(0.0);
  out.min_singular_value = std::sqrt(eigenvalues.minCoeff());
  double damping_sq = 0.0;
  if (out.min_singular_value < params_.singular_threshold) {
    const double ratio = out.min_singular_value / params_.singular_threshold;
    damping_sq = (1.0 - ratio * ratio) * params_.max_damping * params_.max_damping;
  }
  out.damping = std::sqrt(damping_sq);
  Vector6d jt_tau;
  jt_tau.noalias() = jacobian_avatar * out.tau_model_nm;
  Vector6d projected;
  projected.noalias() = eigen.eigenvectors().transpose() * jt_tau;
  for (int i = 0; i < 6; ++i) {
    const double denominator = eigenvalues[i] + damping_sq;
    projected[i] = denominator > 1e-12 ? projected[i] / denominator : 0.0;
  }
  out.wrench_in_hand.noalias() = eigen.eigenvectors() * projected;
  const double force_norm = out.wrench_in_hand.head<3>().norm();
  if (force_norm > params_.max_force_n) {
    out.wrench_in_hand.head<3>() *= params_.max_force_n / force_norm;
  }
  const double torque_norm = out.wrench_in_hand.tail<3>().norm();
  if (torque_norm > params_.max_torque_nm) {
    out.wrench_in_hand.tail<3>() *= params_.max_torque_nm / torque_norm;
  }
  out.tau_la_nm.noalias() = operator_body_jacobian.transpose() * out.wrench_in_hand;

  if (!out.tau_la_nm.allFinite() || !out.qd_rad_per_s.allFinite()) {
    has_history_ = false;
    velocity_filter_.reset();
    out.tau_la_nm.setZero();
    out.wrench_in_hand.setZero();
    out.status = PredictionStatus::kNonFinite;
    return out.status;
  }
  out.status = out.ik.converged ? PredictionStatus::kOk : PredictionStatus::kIkNotConverged;
  return out.status;
}

}  // namespace control
}  // namespace avatar_telemanip
