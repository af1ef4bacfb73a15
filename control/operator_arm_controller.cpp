#include "avatar_telemanip/control/operator_arm_controller.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

// Reduces the magnitude of v by deadband (zero inside it): continuous, direction kept; then
// bounds it to max_norm.
template <typename Derived>
void shrinkAndBound(Eigen::MatrixBase<Derived>&& v, double deadband, double max_norm) {
  const double norm = v.norm();
  if (norm <= deadband) {
    v.setZero();
    return;
  }
  const double shrunk = std::min(norm - deadband, max_norm);
  v *= shrunk / norm;
}

Vector7d fixedVector(const Eigen::VectorXd& v) {
  return Vector7d(v);
}

double smoothstep(double x) {
  return x * x * (3.0 - 2.0 * x);
}

}  // namespace

const char* toString(OperatorControllerStatus status) {
  static constexpr EnumName<OperatorControllerStatus> kNames[] = {
      {OperatorControllerStatus::kOk, "ok"},
      {OperatorControllerStatus::kRobotNotMoving,
       "robot not moving (ready or reflex): zero torque"},
      {OperatorControllerStatus::kBadState,
       "robot state refused: holding the last torque, decaying"},
      {OperatorControllerStatus::kNonFiniteTerm,
       "non-finite torque term: holding the last torque, decaying"},
  };
  return nameOf(status, kNames);
}

void OperatorArmTuning::validate(int dft_size) const {
  const char* o = "OperatorArmTuning";
  require(finiteIn(command_gain, 0.0, 10.0), o, "command_gain", "in [0, 10]");
  require(finiteIn(feedback_gain, 0.0, 10.0), o, "feedback_gain", "in [0, 10]");
  require(finiteIn(torque_feedback_scale, 0.0, 1.0), o, "torque_feedback_scale", "in [0, 1]");
  require(finiteIn(feedback_cutoff_hz, 0.0, 0.5 / kControlPeriodS) &&
              feedback_cutoff_hz < 0.5 / kControlPeriodS,
          o, "feedback_cutoff_hz", "0 (none) or in (0, 500) [Hz]");
  require(finiteIn(operator_position_threshold_rad, 1e-6, 0.5), o,
          "operator_position_threshold_rad", "in (0, 0.5] [rad]");
  require(finiteIn(operator_velocity_threshold_rad_per_s, 1e-6, 2.0), o,
          "operator_velocity_threshold_rad_per_s", "in (0, 2] [rad/s]");
  require(finiteIn(operator_limit_gain_scale, 0.0, 10.0), o, "operator_limit_gain_scale",
          "in [0, 10]");
  require(finiteIn(avatar_position_threshold_rad, 1e-6, 0.5), o, "avatar_position_threshold_rad",
          "in (0, 0.5] [rad]");
  require(finiteIn(avatar_velocity_threshold_rad_per_s, 1e-6, 2.0), o,
          "avatar_velocity_threshold_rad_per_s", "in (0, 2] [rad/s]");
  require(finiteIn(avatar_limit_gain_scale, 0.0, 10.0), o, "avatar_limit_gain_scale", "in [0, 10]");
  require(finiteIn(observer_amplitude_max, 0.0, 1e6), o, "observer_amplitude_max",
          "in (observer_amplitude_min, 1e6]");
  require(
      finiteIn(observer_amplitude_min, 0.0, 1e6) && observer_amplitude_min < observer_amplitude_max,
      o, "observer_amplitude_min", "in [0, observer_amplitude_max)");
  require(finiteIn(observer_fall_time_s, 1e-3, 60.0), o, "observer_fall_time_s", "in (0, 60] [s]");
  require(finiteIn(observer_rise_time_s, 1e-3, 60.0), o, "observer_rise_time_s", "in (0, 60] [s]");
  require(observer_bin >= 1 && observer_bin <= dft_size / 2 - 1, o, "observer_bin",
          "in [1, dft_size / 2 - 1]");
  require(finiteIn(null_space_stiffness_nm_per_rad, 0.0, 50.0), o,
          "null_space_stiffness_nm_per_rad", "in [0, 50] [Nm/rad]");
}

OperatorArmTuning OperatorArmControllerParams::initialTuning() const {
  OperatorArmTuning t;
  t.command_gain = command_gain;
  t.feedback_gain = force_feedback.feedback_gain;
  t.torque_feedback_scale = force_feedback.torque_scale;
  t.feedback_cutoff_hz = force_feedback.sensor_cutoff_hz;
  t.operator_position_threshold_rad = operator_limits.position_threshold_rad;
  t.operator_velocity_threshold_rad_per_s = operator_limits.velocity_threshold_rad_per_s;
  t.operator_limit_gain_scale = 1.0;
  t.avatar_position_threshold_rad = avatar_model.limits.position_threshold_rad;
  t.avatar_velocity_threshold_rad_per_s = avatar_model.limits.velocity_threshold_rad_per_s;
  t.avatar_limit_gain_scale = 1.0;
  t.observer_amplitude_min = observer.amplitude_min;
  t.observer_amplitude_max = observer.amplitude_max;
  t.observer_fall_time_s = observer.fall_time_s;
  t.observer_rise_time_s = observer.rise_time_s;
  t.observer_bin = observer.bin;
  t.null_space_stiffness_nm_per_rad = null_space_stiffness_nm_per_rad;
  return t;
}

void OperatorArmControllerParams::validate() const {
  const char* o = "OperatorArmControllerParams";
  require(std::isfinite(period_s) && period_s > 0.0, o, "period_s", "finite and > 0 [s]");
  require(finiteIn(command_gain, 0.0, 10.0), o, "command_gain", "in [0, 10]");
  require(finiteIn(command_force_deadband_n, 0.0, 1e3), o, "command_force_deadband_n",
          "in [0, 1000] [N]");
  require(finiteIn(command_torque_deadband_nm, 0.0, 1e2), o, "command_torque_deadband_nm",
          "in [0, 100] [Nm]");
  require(finiteIn(max_command_force_n, 1e-6, 1e4), o, "max_command_force_n", "in (0, 1e4] [N]");
  require(finiteIn(max_command_torque_nm, 1e-6, 1e3), o, "max_command_torque_nm",
          "in (0, 1e3] [Nm]");
  force_feedback.validate();
  observer.validate();
  operator_limits.validate();
  avatar_model.validate();
  feedback_validator.validate();
  require(force_feedback.period_s == period_s && observer.period_s == period_s &&
              avatar_model.period_s == period_s,
          o, "period_s", "the same in force_feedback, observer and avatar_model");
  require(null_space_q_rad.allFinite(), o, "null_space_q_rad", "finite [rad]");
  require(finiteIn(null_space_stiffness_nm_per_rad, 0.0, 50.0), o,
          "null_space_stiffness_nm_per_rad", "in [0, 50] [Nm/rad]");
  require(finiteIn(null_space_damping_nm_s_per_rad, 0.0, 20.0), o,
          "null_space_damping_nm_s_per_rad", "in [0, 20] [Nm s/rad]");
  require(finiteIn(null_space_projector_damping, 1e-9, 1.0), o, "null_space_projector_damping",
          "in (0, 1]");
  require(finiteIn(sensor_hold_stiffness_nm_per_rad, 0.0, 200.0), o,
          "sensor_hold_stiffness_nm_per_rad", "in [0, 200] [Nm/rad]");
  require(finiteIn(sensor_hold_damping_nm_s_per_rad, 0.0, 20.0), o,
          "sensor_hold_damping_nm_s_per_rad", "in [0, 20] [Nm s/rad]");
  require(finiteIn(feedback_timeout_s, 1e-6, 10.0), o, "feedback_timeout_s", "in (0, 10] [s]");
  require(finiteIn(feedback_fade_time_s, 1e-6, 10.0), o, "feedback_fade_time_s", "in (0, 10] [s]");
  require(finiteIn(torque_rate_limit_nm_per_s, 1e-6, 1000.0), o, "torque_rate_limit_nm_per_s",
          "in (0, 1000] [Nm/s] (the robot contract's rate limit)");
  require(finiteIn(fault_decay_time_s, 1e-6, 10.0), o, "fault_decay_time_s", "in (0, 10] [s]");
  require(finiteIn(reflex_wait_s, 1e-3, 60.0), o, "reflex_wait_s", "in (0, 60] [s]");
  require(finiteIn(recover_retry_s, 1e-3, 60.0), o, "recover_retry_s", "in (0, 60] [s]");
  require(finiteIn(resume_time_s, 1e-3, 10.0), o, "resume_time_s", "in (0, 10] [s]");
  require(finiteIn(avatar_velocity_share_fall_s, 1e-3, 10.0), o, "avatar_velocity_share_fall_s",
          "in (0, 10] [s]");
  require(finiteIn(avatar_velocity_share_rise_s, 1e-3, 10.0), o, "avatar_velocity_share_rise_s",
          "in (0, 10] [s]");
  require(finiteIn(tuning_time_constant_s, 0.0, 10.0), o, "tuning_time_constant_s",
          "in [0, 10] [s]");
  require(!pose_frame_id.empty() && pose_frame_id.size() <= FixedName::kCapacity, o,
          "pose_frame_id", "1 to 63 characters");
  initialTuning().validate(observer.dft_size);
}

OperatorArmController::TunedVector OperatorArmController::packTuning(const OperatorArmTuning& t) {
  TunedVector v;
  v << t.command_gain, t.feedback_gain, t.operator_position_threshold_rad,
      t.operator_velocity_threshold_rad_per_s, t.operator_limit_gain_scale,
      t.avatar_position_threshold_rad, t.avatar_velocity_threshold_rad_per_s,
      t.avatar_limit_gain_scale, t.observer_amplitude_min, t.observer_amplitude_max,
      t.null_space_stiffness_nm_per_rad, t.torque_feedback_scale;
  return v;
}

OperatorArmController::OperatorArmController(const plant::ArmModel& operator_model,
                                             const Eigen::Isometry3d& pose_torso_operator_base,
                                             const plant::ArmModel& avatar_model,
                                             const Eigen::Isometry3d& pose_torso_avatar_base,
                                             const Vector7d& avatar_home_q_rad,
                                             const OperatorArmControllerParams& params)
    : params_(validated(params)),
      pose_torso_base_(pose_torso_operator_base),
      observer_(params.observer),
      force_feedback_(params.force_feedback),
      feedback_validator_(params.feedback_validator,
                          fixedVector(avatar_model.dof() == kArmDof ? avatar_model.lowerLimits()
                                                                    : Eigen::VectorXd::Zero(7)),
                          fixedVector(avatar_model.dof() == kArmDof ? avatar_model.upperLimits()
                                                                    : Eigen::VectorXd::Ones(7))),
      tuning_target_(params.initialTuning()),
      tuning_applied_(params.initialTuning()),
      tuning_smoother_(params.tuning_time_constant_s,
                       params.period_s,
                       packTuning(params.initialTuning())),
      force_feedback_params_(params.force_feedback),
      observer_params_(params.observer),
      operator_limit_params_(params.operator_limits),
      avatar_params_(params.avatar_model),
      avatar_velocity_share_(
          ScalarRateLimiter::ratePerTick(1.0, params.avatar_velocity_share_rise_s, params.period_s),
          ScalarRateLimiter::ratePerTick(1.0,
                                         params.avatar_velocity_share_fall_s,
                                         params.period_s)),
      recovery_(params.reflex_wait_s, params.recover_retry_s),
      q_(Eigen::VectorXd::Zero(kArmDof)),
      qd_(Eigen::VectorXd::Zero(kArmDof)),
      coriolis_(Eigen::VectorXd::Zero(kArmDof)),
      jacobian_(Eigen::MatrixXd::Zero(6, kArmDof)),
      body_jacobian_(Jacobian6x7::Zero()) {
  if (operator_model.dof() != kArmDof || avatar_model.dof() != kArmDof) {
    throw std::invalid_argument("OperatorArmController: both arm models must have 7 joints");
  }
  if (!pose_torso_operator_base.matrix().allFinite()) {
    throw std::invalid_argument("OperatorArmController: pose_torso_operator_base must be finite");
  }
  model_ = operator_model.clone();
  avatar_ = std::make_unique<PredictiveAvatarModel>(avatar_model, pose_torso_avatar_base,
                                                    avatar_home_q_rad, params_.avatar_model);
  limits_ = std::make_unique<LimitAvoidance>(
      params_.operator_limits, fixedVector(model_->lowerLimits()),
      fixedVector(model_->upperLimits()), fixedVector(model_->velocityLimits()));
  const Vector7d effort_limit_nm = fixedVector(model_->effortLimits());
  if (!(effort_limit_nm.array() > 0.0).all() || !effort_limit_nm.allFinite()) {
    throw std::invalid_argument(
        "OperatorArmController: the operator model needs finite, "
        "positive effort limits");
  }
  output_stage_.emplace(effort_limit_nm, params_.torque_rate_limit_nm_per_s * params_.period_s,
                        params_.fault_decay_time_s, params_.period_s);
  out_.pose_command.frame_id = FixedName(params_.pose_frame_id);
  out_.telemetry.tuning = tuning_applied_;
  out_.telemetry.feedback_age_s = std::numeric_limits<double>::infinity();
}

OperatorArmController::~OperatorArmController() = default;

void OperatorArmController::submitTuning(const OperatorArmTuning& tuning) {
  tuning.validate(params_.observer.dft_size);
  tuning_buffer_.write(tuning);
}

bool OperatorArmController::validState(const OperatorRobotState& state) const {
  if (!state.q_rad.allFinite() || !state.qd_rad_per_s.allFinite() ||
      !state.ft_wrench_in_hand.allFinite()) {
    return false;
  }
  return local_clock_.follows(state.stamp_ns, state.tick);
}

void OperatorArmController::applyTuning(const OperatorArmTuning& t) {
  // The values were validated in submitTuning() and are convex combinations of valid ones, so
  // none of these throws; a throw would leave the previous parameters in place.
  force_feedback_params_.feedback_gain = t.feedback_gain;
  force_feedback_params_.torque_scale = t.torque_feedback_scale;
  force_feedback_params_.sensor_cutoff_hz = t.feedback_cutoff_hz;
  operator_limit_params_.position_threshold_rad = t.operator_position_threshold_rad;
  operator_limit_params_.velocity_threshold_rad_per_s = t.operator_velocity_threshold_rad_per_s;
  operator_limit_params_.position_gain =
      t.operator_limit_gain_scale * params_.operator_limits.position_gain;
  operator_limit_params_.velocity_gain =
      t.operator_limit_gain_scale * params_.operator_limits.velocity_gain;
  avatar_params_.limits.position_threshold_rad = t.avatar_position_threshold_rad;
  avatar_params_.limits.velocity_threshold_rad_per_s = t.avatar_velocity_threshold_rad_per_s;
  avatar_params_.limits.position_gain =
      t.avatar_limit_gain_scale * params_.avatar_model.limits.position_gain;
  avatar_params_.limits.velocity_gain =
      t.avatar_limit_gain_scale * params_.avatar_model.limits.velocity_gain;
  observer_params_.amplitude_min = t.observer_amplitude_min;
  observer_params_.amplitude_max = t.observer_amplitude_max;
  observer_params_.fall_time_s = t.observer_fall_time_s;
  observer_params_.rise_time_s = t.observer_rise_time_s;
  observer_params_.bin = t.observer_bin;
  try {
    force_feedback_.setParams(force_feedback_params_);
    limits_->setParams(operator_limit_params_);
    avatar_->setParams(avatar_params_);
    observer_.setParams(observer_params_);
  } catch (const std::invalid_argument&) {
    // Unreachable for validated tunings; the components keep what they had.
  }
  tuning_applied_ = t;
}

void OperatorArmController::stepTuning() {
  if (tuning_buffer_.pull()) {
    tuning_target_ = tuning_buffer_.latest();
    tuning_smoother_.setTarget(packTuning(tuning_target_));
    ++out_.telemetry.tunings_applied;
  }
  const bool discrete_changed =
      tuning_target_.observer_bin != tuning_applied_.observer_bin ||
      tuning_target_.observer_fall_time_s != tuning_applied_.observer_fall_time_s ||
      tuning_target_.observer_rise_time_s != tuning_applied_.observer_rise_time_s ||
      tuning_target_.feedback_cutoff_hz != tuning_applied_.feedback_cutoff_hz;
  if (tuning_smoother_.settled() && !discrete_changed) {
    return;
  }
  const TunedVector& v = tuning_smoother_.update();
  OperatorArmTuning t = tuning_target_;  // discrete fields at once
  t.command_gain = v[0];
  t.feedback_gain = v[1];
  t.operator_position_threshold_rad = v[2];
  t.operator_velocity_threshold_rad_per_s = v[3];
  t.operator_limit_gain_scale = v[4];
  t.avatar_position_threshold_rad = v[5];
  t.avatar_velocity_threshold_rad_per_s = v[6];
  t.avatar_limit_gain_scale = v[7];
  t.observer_amplitude_min = v[8];
  t.observer_amplitude_max = v[9];
  t.null_space_stiffness_nm_per_rad = v[10];
  t.torque_feedback_scale = v[11];
  applyTuning(t);
}

void OperatorArmController::takeFeedback(std::int64_t local_ns) {
  OperatorArmTelemetry& tm = out_.telemetry;
  new_feedback_joints_ = false;
  if (feedback_buffer_.pull()) {
    const AvatarFeedback& sample = feedback_buffer_.latest();
    tm.last_feedback_status = feedback_validator_.check(sample);
    if (tm.last_feedback_status == FeedbackStatus::kOk) {
      const bool was_fresh = feedback_was_fresh_;
      feedback_ = sample;
      feedback_time_ns_ = local_ns;
      new_feedback_joints_ = true;
      ++tm.feedback_accepted;
      if (!has_feedback_ || !was_fresh) {
        // Restart the f_diff filters at the returning values (the fade covers the rest).
        force_feedback_.reset(feedback_.sensor_wrench_in_hand, feedback_.panda_wrench_in_hand);
      }
      has_feedback_ = true;
    } else {
      ++tm.feedback_rejected;
    }
  }
  tm.feedback_age_s = has_feedback_ ? 1e-9 * static_cast<double>(local_ns - feedback_time_ns_)
                                    : std::numeric_limits<double>::infinity();
  tm.feedback_fresh = has_feedback_ && tm.feedback_age_s <= params_.feedback_timeout_s;
  if (feedback_was_fresh_ && !tm.feedback_fresh) {
    ++tm.feedback_timeouts;
  }
  feedback_was_fresh_ = tm.feedback_fresh;
}

void OperatorArmController::holdDecaying(OperatorControllerStatus status) {
  out_.status = status;
  out_.tau_nm = output_stage_->hold();
}

const OperatorArmOutput& OperatorArmController::update(const OperatorRobotState& state) {
  OperatorArmTelemetry& tm = out_.telemetry;
  stepTuning();
  tm.tuning = tuning_applied_;
  tm.force_feedback_enabled = force_feedback_enabled_.load(std::memory_order_relaxed);

  if (!validState(state)) {
    ++tm.bad_states;
    out_.pose_command_valid = false;
    holdDecaying(OperatorControllerStatus::kBadState);
    return out_;
  }
  // This controller's own time (LocalClock: the stamps, or the robot's ticks where the clock
  // stepped) times its timeouts and recovery; the stamps go into the pose commands, on the
  // stations' clock.
  const std::int64_t local_ns = local_clock_.update(state.stamp_ns, state.tick);
  // Reflex stop: wait, then ask for recovery (repeated while it lasts).
  out_.request_recover = false;
  if (state.mode == plant::ArmMode::kReflex) {
    if (!in_reflex_) {
      in_reflex_ = true;
      ++tm.reflex_stops;
      recovery_.begin(local_ns);
    }
    if (recovery_.due(local_ns)) {
      out_.request_recover = true;
      ++tm.recover_requests;
    }
    resume_share_ = 0.0;
  } else {
    in_reflex_ = false;
    resume_share_ = std::min(1.0, resume_share_ + params_.period_s / params_.resume_time_s);
  }

  q_ = state.q_rad;
  qd_ = state.qd_rad_per_s;
  if (model_->setState(q_, qd_, false) != plant::StateStatus::kOk) {
    ++tm.bad_states;
    out_.pose_command_valid = false;
    holdDecaying(OperatorControllerStatus::kBadState);
    return out_;
  }
  model_->bodyJacobian(jacobian_);
  body_jacobian_ = jacobian_;
  const Eigen::Isometry3d pose_torso_hand = pose_torso_base_ * model_->tipPose();

  // The pose for the avatar.
  out_.pose_command_valid = pose_torso_hand.matrix().allFinite();
  if (out_.pose_command_valid) {
    out_.pose_command.position_torso_hand_m = pose_torso_hand.translation();
    out_.pose_command.orientation_torso_hand = Eigen::Quaterniond(pose_torso_hand.linear());
    out_.pose_command.orientation_torso_hand.normalize();
    out_.pose_command.stamp_ns = state.stamp_ns;
    out_.pose_command.sequence = ++pose_sequence_;
  }

  // tau_lo and alpha, Eq. (5)-(7).
  limits_->compute(state.q_rad, state.qd_rad_per_s, operator_limit_out_);
  tm.alpha = operator_limit_out_.alpha;
  tm.tau_lo_nm = operator_limit_out_.torque_nm;

  // alpha * tau_cmd, Eq. (2): the operator's wrench, past a deadband, moves the arm along.
  Vector6d wrench = state.ft_wrench_in_hand;
  shrinkAndBound(wrench.head<3>(), params_.command_force_deadband_n, params_.max_command_force_n);
  shrinkAndBound(wrench.tail<3>(), params_.command_torque_deadband_nm,
                 params_.max_command_torque_nm);
  Vector7d tau_cmd;
  tau_cmd.noalias() = body_jacobian_.transpose() * wrench;
  tm.tau_cmd_nm = (resume_share_ * tuning_applied_.command_gain) * tm.alpha.cwiseProduct(tau_cmd);

  // beta * tau_f, Eq. (3), (4), with the fade for missing or disabled feedback.
  takeFeedback(local_ns);
  const bool show_feedback = tm.feedback_fresh && tm.force_feedback_enabled;
  const double fade_step = params_.period_s / params_.feedback_fade_time_s;
  fade_ramp_ =
      show_feedback ? std::min(1.0, fade_ramp_ + fade_step) : std::max(0.0, fade_ramp_ - fade_step);
  tm.feedback_fade = smoothstep(fade_ramp_);
  if (has_feedback_) {
    force_feedback_.update(feedback_.sensor_wrench_in_hand, feedback_.panda_wrench_in_hand,
                           body_jacobian_, feedback_out_);
  } else {
    feedback_out_ = ForceFeedbackOutput();
  }
  observer_.update(feedback_out_.observed_force_n);
  tm.observer_input_n = feedback_out_.observed_force_n;
  tm.bin_amplitudes = observer_.binAmplitudes();
  tm.amplitude_norm = observer_.amplitudeNorm();
  tm.v = observer_.v();
  tm.beta = observer_.beta();
  tm.f_diff_n = feedback_out_.f_diff_n;
  tm.tau_sensor_nm = feedback_out_.tau_sensor_nm;
  tm.tau_diff_nm = feedback_out_.tau_diff_nm;
  tm.tau_f_nm = (tm.beta * tm.feedback_fade) * feedback_out_.tau_f_nm;
  if (has_feedback_) {
    tm.q_avatar_measured_rad = feedback_.q_rad;
  }

  // tau_la, Eq. (8).
  tm.tau_la_nm.setZero();
  if (params_.avatar_limit_avoidance_enabled) {
    const Vector7d* measured = new_feedback_joints_ ? &feedback_.q_rad : nullptr;
    const bool avatar_follows = has_feedback_ && tm.feedback_fresh &&
                                (feedback_.state == AvatarArmState::kFollowing ||
                                 feedback_.state == AvatarArmState::kFadingIn);
    tm.avatar_velocity_share = avatar_velocity_share_.update(avatar_follows ? 1.0 : 0.0);
    tm.prediction_status = avatar_->update(pose_torso_hand, measured, body_jacobian_,
                                           prediction_out_, tm.avatar_velocity_share);
    if (tm.prediction_status == PredictionStatus::kIkNotConverged) {
      ++tm.ik_not_converged;
    }
    if (prediction_out_.solution_jumped) {
      ++tm.ik_solution_jumps;
    }
    if (tm.prediction_status != PredictionStatus::kNonFinite) {
      tm.tau_la_nm = prediction_out_.tau_la_nm;
    }
    tm.q_avatar_predicted_rad = prediction_out_.q_rad;
    tm.qd_avatar_predicted_rad_per_s = prediction_out_.qd_rad_per_s;
    tm.alpha_avatar = prediction_out_.alpha;
    if (params_.avatar_alpha_scales_command &&
        tm.prediction_status != PredictionStatus::kNonFinite) {
      tm.alpha_avatar_command = prediction_out_.alpha.minCoeff();
      tm.tau_cmd_nm *= tm.alpha_avatar_command;
    }
    tm.ik_iterations = prediction_out_.ik.iterations;
  }

  // tau_no: stiffness and damping toward the convenient pose, in the null space of the hand.
  Matrix6d jjt;
  jjt.noalias() = body_jacobian_ * body_jacobian_.transpose();
  jjt.diagonal().array() +=
      params_.null_space_projector_damping * params_.null_space_projector_damping;
  const Eigen::LDLT<Matrix6d> jjt_ldlt(jjt);
  const Vector7d tau_pose =
      tuning_applied_.null_space_stiffness_nm_per_rad * (params_.null_space_q_rad - state.q_rad) -
      params_.null_space_damping_nm_s_per_rad * state.qd_rad_per_s;
  Vector6d jt_tau;
  jt_tau.noalias() = body_jacobian_ * tau_pose;
  const Vector6d wrench_pose = jjt_ldlt.solve(jt_tau);
  tm.tau_no_nm = tau_pose;
  tm.tau_no_nm.noalias() -= body_jacobian_.transpose() * wrench_pose;

  // tau_co.
  tm.tau_co_nm.setZero();
  if (params_.coriolis_enabled) {
    model_->coriolisTorques(coriolis_);
    tm.tau_co_nm = coriolis_;
  }

  // The sensor hold: the wrench is faded out (a stale sensor), so the arm holds where it was.
  const double hold_share = 1.0 - std::clamp(state.ft_share, 0.0, 1.0);
  tm.tau_hold_nm.setZero();
  if (hold_share > 0.0) {
    if (!sensor_holding_) {
      sensor_holding_ = true;
      sensor_hold_q_ = state.q_rad;
    }
    tm.tau_hold_nm = hold_share * (params_.sensor_hold_stiffness_nm_per_rad *
                                       (sensor_hold_q_ - state.q_rad) -
                                   params_.sensor_hold_damping_nm_s_per_rad * state.qd_rad_per_s);
  } else {
    sensor_holding_ = false;
  }

  // Eq. (1), with the sensor hold.
  tm.tau_sum_nm = tm.tau_cmd_nm + tm.tau_f_nm + tm.tau_lo_nm + tm.tau_la_nm + tm.tau_no_nm +
                  tm.tau_co_nm + tm.tau_hold_nm;
  if (!tm.tau_sum_nm.allFinite()) {
    ++tm.non_finite_terms;
    holdDecaying(OperatorControllerStatus::kNonFiniteTerm);
    return out_;
  }
  if (state.mode != plant::ArmMode::kMoving) {
    // The robot does not take torques now: restart from zero when it moves again.
    out_.status = OperatorControllerStatus::kRobotNotMoving;
    output_stage_->reset();
    out_.tau_nm.setZero();
    return out_;
  }
  out_.status = OperatorControllerStatus::kOk;
  out_.tau_nm = output_stage_->apply(tm.tau_sum_nm);
  return out_;
}

}  // namespace control
}  // namespace avatar_telemanip
