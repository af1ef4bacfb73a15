#include "avatar_telemanip/control/avatar_arm_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

using TuningVector = Eigen::Matrix<double, 8, 1>;

TuningVector toVector(const AvatarArmTuning& t) {
  TuningVector v;
  v << t.translational_stiffness_n_per_m, t.rotational_stiffness_nm_per_rad, t.damping_ratio,
      t.nullspace_stiffness_nm_per_rad, t.command_timeout_s, t.fade_time_s, t.jump_threshold_m,
      t.jump_threshold_rad;
  return v;
}

AvatarArmTuning fromVector(const TuningVector& v) {
  AvatarArmTuning t;
  t.translational_stiffness_n_per_m = v[0];
  t.rotational_stiffness_nm_per_rad = v[1];
  t.damping_ratio = v[2];
  t.nullspace_stiffness_nm_per_rad = v[3];
  t.command_timeout_s = v[4];
  t.fade_time_s = v[5];
  t.jump_threshold_m = v[6];
  t.jump_threshold_rad = v[7];
  return t;
}

void requireRange(const char* name, double value, double lo, double hi, const char* unit) {
  if (!(value >= lo && value <= hi))
    valueOutside(name, value, "[" + std::to_string(lo) + ", " + std::to_string(hi) + "] " + unit);
}

void requirePose(const char* name, const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  if (!pose.matrix().allFinite() ||
      !(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || r.determinant() < 0.0) {
    throw std::invalid_argument(std::string(name) +
                                " must be a finite rigid transform (orthonormal rotation)");
  }
}

std::int64_t toNs(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

}  // namespace

const char* toString(AvatarArmState state) {
  static constexpr EnumName<AvatarArmState> kNames[] = {
      {AvatarArmState::kHolding, "holding"},
      {AvatarArmState::kFadingIn, "fading in"},
      {AvatarArmState::kFollowing, "following"},
      {AvatarArmState::kStopped, "stopped"},
  };
  return nameOf(state, kNames);
}

SafetyStopKind safetyStopKind(plant::ReflexReason reason) {
  switch (reason) {
    case plant::ReflexReason::kJointTorque:
      return SafetyStopKind::kTorque;
    case plant::ReflexReason::kJointVelocity:
      return SafetyStopKind::kVelocity;
    case plant::ReflexReason::kCartesianForce:
    case plant::ReflexReason::kCartesianTorque:
      return SafetyStopKind::kForce;
    case plant::ReflexReason::kCommunication:
      return SafetyStopKind::kCommunication;
    default:
      return SafetyStopKind::kOther;
  }
}

const char* toString(SafetyStopKind kind) {
  static constexpr EnumName<SafetyStopKind> kNames[] = {
      {SafetyStopKind::kTorque, "torque"}, {SafetyStopKind::kVelocity, "velocity"},
      {SafetyStopKind::kForce, "force"},   {SafetyStopKind::kCommunication, "communication"},
      {SafetyStopKind::kOther, "other"},
  };
  return nameOf(kind, kNames);
}

std::uint64_t SafetyStopCounters::total() const {
  std::uint64_t sum = 0;
  for (const auto count : by_kind) {
    sum += count;
  }
  return sum;
}

const char* toString(AvatarArmStatus status) {
  static constexpr EnumName<AvatarArmStatus> kNames[] = {
      {AvatarArmStatus::kOk, "ok"},
      {AvatarArmStatus::kInvalidRobotState, "invalid robot state"},
      {AvatarArmStatus::kModelRefused, "model refused the joint state"},
      {AvatarArmStatus::kNonFiniteTerm, "non-finite control term"},
  };
  return nameOf(status, kNames);
}

void AvatarArmTuning::validate() const {
  requireRange("translational_stiffness_n_per_m", translational_stiffness_n_per_m, 0.0, 6000.0,
               "N/m");
  requireRange("rotational_stiffness_nm_per_rad", rotational_stiffness_nm_per_rad, 0.0, 500.0,
               "Nm/rad");
  requireRange("damping_ratio", damping_ratio, 0.1, 2.0, "");
  requireRange("nullspace_stiffness_nm_per_rad", nullspace_stiffness_nm_per_rad, 0.0, 100.0,
               "Nm/rad");
  requireRange("command_timeout_s", command_timeout_s, 0.01, 1.0, "s");
  requireRange("fade_time_s", fade_time_s, 0.5, 10.0, "s");
  requireRange("jump_threshold_m", jump_threshold_m, 0.005, 0.5, "m");
  requireRange("jump_threshold_rad", jump_threshold_rad, 0.05, 3.15, "rad");
}

void AvatarArmParameters::validate() const {
  tuning.validate();
  command.validate();
  requirePose("pose_torso_base", pose_torso_base);
  requirePose("pose_hand_sensor", pose_hand_sensor);
  if (!nullspace_posture_rad.allFinite()) {
    throw std::invalid_argument("nullspace_posture_rad must be finite");
  }
  requireRange("nullspace_damping_ratio", nullspace_damping_ratio, 0.0, 2.0, "");
  requireRange("velocity_feedforward", velocity_feedforward, 0.0, 1.0, "");
  requireRange("acceleration_feedforward", acceleration_feedforward, 0.0, 1.0, "");
  requireRange("goal_velocity_cutoff_hz", goal_velocity_cutoff_hz, 1.0, 200.0, "Hz");
  requireRange("max_command_speed_m_per_s", max_command_speed_m_per_s, 0.1, 100.0, "m/s");
  requireRange("max_command_angular_speed_rad_per_s", max_command_angular_speed_rad_per_s, 0.1,
               1000.0, "rad/s");
  requireRange("goal_acceleration_cutoff_hz", goal_acceleration_cutoff_hz, 1.0, 200.0, "Hz");
  goal_limits.validate();
  for (int i = 0; i < 3; ++i) {
    requireRange("workspace_min_m", workspace_min_m[i], -10.0, 10.0, "m");
    requireRange("workspace_max_m", workspace_max_m[i], workspace_min_m[i] + 0.01, 10.0,
                 "m (and at least 1 cm above workspace_min_m)");
  }
  requireRange("max_position_error_m", max_position_error_m, 1e-3, 1.0, "m");
  requireRange("max_orientation_error_rad", max_orientation_error_rad, 1e-3, M_PI, "rad");
  requireRange("extrapolation_time_constant_s", extrapolation_time_constant_s, 0.002, 0.1, "s");
  requireRange("extrapolation_coast_s", extrapolation_coast_s, 0.0, 0.05, "s");
  requireRange("cartesian_mass_regularisation", cartesian_mass_regularisation, 0.0, 1e-2, "");
  requireRange("tuning_time_constant_s", tuning_time_constant_s, 0.0, 5.0, "s");
  // Never above the robot contract's rate limit (1000 Nm/s).
  requireRange("max_torque_step_nm", max_torque_step_nm, 0.01, 1000.0 * control_period_s,
               "Nm per tick");
  requireRange("effort_limit_fraction", effort_limit_fraction, 0.1, 1.0, "");
  requireRange("reflex_wait_s", reflex_wait_s, 0.0, 60.0, "s");
  requireRange("recover_retry_s", recover_retry_s, 0.1, 60.0, "s");
  requireRange("max_contact_stops", max_contact_stops, 0, ReflexRecovery::kMaxCap, "");
  requireRange("contact_stop_window_s", contact_stop_window_s, 1e-3, 3600.0, "s");
  requireRange("engage_time_s", engage_time_s, 0.0, 10.0, "s");
  requireRange("fault_decay_time_s", fault_decay_time_s, 0.001, 10.0, "s");
  requireRange("control_period_s", control_period_s, 1e-4, 0.01, "s");
  requireRange("sensor_filter_cutoff_hz", sensor_filter_cutoff_hz, 0.1, 0.49 / control_period_s,
               "Hz");
}

AvatarArmController::AvatarArmController(const plant::ArmModel& model,
                                         const AvatarArmParameters& parameters)
    : parameters_(validated(parameters)),
      model_(model.clone()),
      pose_base_torso_(parameters.pose_torso_base.inverse()),
      validator_(parameters.command),
      impedance_(parameters.cartesian_mass_regularisation),
      limiter_(parameters.goal_limits),
      local_clock_(toNs(parameters.control_period_s)),
      tuning_(parameters.tuning_time_constant_s,
              parameters.control_period_s,
              toVector(parameters.tuning)),
      command_twist_filter_(parameters.goal_velocity_cutoff_hz, parameters.control_period_s),
      command_acceleration_filter_(parameters.goal_acceleration_cutoff_hz,
                                   parameters.control_period_s),
      derivative_lag_s_(1.0 / (2.0 * M_PI * parameters.goal_velocity_cutoff_hz)),
      hand_acceleration_filter_(parameters.sensor_filter_cutoff_hz, parameters.control_period_s),
      recovery_(parameters.reflex_wait_s, parameters.recover_retry_s, parameters.max_contact_stops,
                parameters.contact_stop_window_s) {
  if (model_->dof() != kArmDof) {
    throw std::invalid_argument("AvatarArmController: the model has " +
                                std::to_string(model_->dof()) + " joints, expected " +
                                std::to_string(kArmDof));
  }
  const Eigen::VectorXd& limits = model_->effortLimits();
  for (int j = 0; j < kArmDof; ++j) {
    if (!(limits[j] > 0.0 && std::isfinite(limits[j]))) {
      throw std::invalid_argument("AvatarArmController: effort limit of joint " +
                                  model_->joints()[static_cast<std::size_t>(j)].name +
                                  " must be finite and > 0");
    }
    effort_limit_nm_[j] = parameters_.effort_limit_fraction * limits[j];
    const double lo = model_->lowerLimits()[j];
    const double hi = model_->upperLimits()[j];
    if (!(parameters_.nullspace_posture_rad[j] >= lo &&
          parameters_.nullspace_posture_rad[j] <= hi)) {
      throw std::invalid_argument("nullspace_posture_rad[" + std::to_string(j) +
                                  "] = " + std::to_string(parameters_.nullspace_posture_rad[j]) +
                                  " is outside the joint limits [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "] rad");
    }
  }
  impedance_.setErrorLimits(parameters_.max_position_error_m,
                            parameters_.max_orientation_error_rad);
  output_stage_.emplace(effort_limit_nm_, parameters_.max_torque_step_nm,
                        parameters_.fault_decay_time_s, parameters_.control_period_s);
  law_input_.nullspace_goal_rad = parameters_.nullspace_posture_rad;
  resetCommandDerivatives();
  diagnostics_.tuning_applied = parameters_.tuning;
  diagnostics_.tuning_target = parameters_.tuning;
  applyTuningStep();
  diagnostics_.tunings_applied = 0;
}

AvatarArmController::~AvatarArmController() = default;

void AvatarArmController::setForceTorqueCalibration(const FtCalibrationResult& calibration) {
  calibration_ = calibration;
}

void AvatarArmController::setTuning(const AvatarArmTuning& tuning) {
  tuning.validate();
  tuning_buffer_.write(tuning);
}

bool AvatarArmController::validState(const plant::RobotState& state) const {
  if (!state.q_rad.allFinite() || !state.qd_rad_per_s.allFinite()) {
    return false;
  }
  if (static_cast<int>(state.mode) < 0 ||
      static_cast<int>(state.mode) > static_cast<int>(plant::ArmMode::kReflex) ||
      static_cast<int>(state.reflex) < 0 ||
      static_cast<int>(state.reflex) > static_cast<int>(plant::ReflexReason::kCartesianTorque)) {
    return false;
  }
  return local_clock_.follows(state.stamp_ns, state.tick);
}

void AvatarArmController::applyTuningStep() {
  AvatarArmTuning target;
  if (tuning_buffer_.read(target)) {
    tuning_.setTarget(toVector(target));
    diagnostics_.tuning_target = target;
    ++diagnostics_.tunings_applied;
  }
  const TuningVector& v = tuning_.update();
  diagnostics_.tuning_applied = fromVector(v);
  gains_.translational_stiffness_n_per_m = v[0];
  gains_.rotational_stiffness_nm_per_rad = v[1];
  gains_.damping_ratio = v[2];
  gains_.nullspace_stiffness_nm_per_rad = v[3] * engagement_;
  gains_.nullspace_damping_ratio = parameters_.nullspace_damping_ratio;
}

const AvatarArmOutput& AvatarArmController::update(const plant::RobotState& state) {
  out_.request_recover = false;
  ++diagnostics_.ticks;
  diagnostics_.model_queries_per_tick = 0;

  if (!validState(state)) {
    ++diagnostics_.invalid_robot_states;
    holdDecaying(AvatarArmStatus::kInvalidRobotState);
    publishDiagnostics();
    return out_;
  }
  // now_ns: the stations' clock, against which the commands' stamps are checked; local_ns: this
  // controller's own time (LocalClock: the stamps, or the robot's ticks where the clock stepped),
  // which times its timeouts, recovery and dt.
  const std::int64_t now_ns = state.stamp_ns;
  const std::int64_t local_ns = local_clock_.update(state.stamp_ns, state.tick);
  double dt_s = parameters_.control_period_s;
  if (started_) {
    // A missed robot tick lets real time pass; a gap of more than 0.1 s counts as 0.1 s.
    dt_s = std::max(0.0, std::min(0.1, static_cast<double>(local_ns - last_local_ns_) * 1e-9));
  }
  last_local_ns_ = local_ns;
  diagnostics_.state_clock_steps = local_clock_.steps();

  // Model quantities of this tick: one realize, then the queries of the law.
  if (model_->setState(state.q_rad, state.qd_rad_per_s, false) != plant::StateStatus::kOk) {
    ++diagnostics_.model_refusals;
    diagnostics_.model_queries_per_tick = 1;
    holdDecaying(AvatarArmStatus::kModelRefused);
    publishDiagnostics();
    return out_;
  }
  pose_base_hand_ = model_->tipPose();
  model_->zeroJacobian(law_input_.jacobian);
  model_->massMatrix(law_input_.mass);
  model_->coriolisTorques(coriolis_nm_);
  diagnostics_.model_queries_per_tick = 5;
  law_input_.q_rad = state.q_rad;
  law_input_.qd_rad_per_s = state.qd_rad_per_s;
  law_input_.position_m = pose_base_hand_.translation();
  law_input_.orientation = Eigen::Quaterniond(pose_base_hand_.linear());

  const bool restart = !started_ || output_stage_->inFault();
  started_ = true;
  if (restart) {
    engagement_ = 0.0;
    has_previous_jacobian_ = false;
    has_previous_hand_velocity_ = false;
    hand_acceleration_filter_.reset();
    // A fault in the middle of a reflex stop does not end the stop (it would count it again and
    // restart its wait): the stopped branch below holds the pose it finds when the robot runs.
    if (state_ != AvatarArmState::kStopped)
      enterHolding(law_input_.position_m, law_input_.orientation);
  }

  // The hand's linear acceleration as the sensor sees it (its low-pass), for the inertial force
  // of the end-effector.
  const Eigen::Vector3d hand_velocity_m_per_s =
      law_input_.jacobian.topRows<3>() * state.qd_rad_per_s;
  if (has_previous_hand_velocity_ && dt_s > 0.0)
    hand_acceleration_filter_.update((hand_velocity_m_per_s - previous_hand_velocity_m_per_s_) /
                                     dt_s);
  previous_hand_velocity_m_per_s_ = hand_velocity_m_per_s;
  has_previous_hand_velocity_ = true;

  applyTuningStep();
  takeCommands(now_ns, local_ns);
  if (has_command_ && !command_new_ && parameters_.goal_extrapolation) {
    extrapolateCommand(dt_s);
  }
  takeSensorSample();

  if (state.mode == plant::ArmMode::kReflex) {
    if (state_ != AvatarArmState::kStopped) {
      state_ = AvatarArmState::kStopped;
      const SafetyStopKind kind = safetyStopKind(state.reflex);
      ++feedback_.safety_stops.by_kind[static_cast<std::size_t>(kind)];
      feedback_.last_stop_reason = state.reflex;
      recovery_.begin(local_ns,
                      kind == SafetyStopKind::kForce || kind == SafetyStopKind::kTorque);
    }
    if (release_requested_.exchange(false, std::memory_order_acq_rel))
      recovery_.release();
    if (recovery_.due(local_ns)) {
      out_.request_recover = true;
      ++diagnostics_.recover_requests;
    }
    diagnostics_.recovery_capped = recovery_.capped();
    // Nothing pending while stopped: the goal is where the hand is.
    goal_position_m_ = law_input_.position_m;
    goal_orientation_ = law_input_.orientation;
    out_.goal_position_in_base_m = goal_position_m_;
    out_.goal_orientation_in_base = goal_orientation_;
    has_previous_jacobian_ = false;
    out_.tau_cmd_nm.setZero();
    out_.tau_init_nm.setZero();
    out_.tau_na_nm.setZero();
    out_.tau_ca_nm.setZero();
    out_.pose_error.setZero();
    out_.status = AvatarArmStatus::kOk;
    finish(Vector7d::Zero());
    fillFeedback(state);
    publishDiagnostics();
    return out_;
  }
  if (state_ == AvatarArmState::kStopped) {
    // The robot runs again: hold what it holds, then fade in as after a command loss.
    engagement_ = 0.0;
    enterHolding(law_input_.position_m, law_input_.orientation);
  }

  updateGoal(local_ns, dt_s);
  fillFeedForward(dt_s);
  if (parameters_.engage_time_s > 0.0) {
    engagement_ = std::min(1.0, engagement_ + dt_s / parameters_.engage_time_s);
  } else {
    engagement_ = 1.0;
  }

  law_input_.goal_position_m = goal_position_m_;
  law_input_.goal_orientation = goal_orientation_;
  if (!impedance_.compute(law_input_, gains_)) {
    ++diagnostics_.non_finite_terms;
    holdDecaying(AvatarArmStatus::kNonFiniteTerm);
    fillFeedback(state);
    publishDiagnostics();
    return out_;
  }
  Vector7d tau_nm = impedance_.taskTorque() + impedance_.nullspaceTorque() + coriolis_nm_;
  if (!tau_nm.allFinite()) {
    ++diagnostics_.non_finite_terms;
    holdDecaying(AvatarArmStatus::kNonFiniteTerm);
    fillFeedback(state);
    publishDiagnostics();
    return out_;
  }
  if (state_ == AvatarArmState::kFollowing) {
    out_.tau_cmd_nm = impedance_.taskTorque();
    out_.tau_init_nm.setZero();
  } else {
    out_.tau_cmd_nm.setZero();
    out_.tau_init_nm = impedance_.taskTorque();
  }
  out_.tau_na_nm = impedance_.nullspaceTorque();
  out_.tau_ca_nm = coriolis_nm_;
  out_.pose_error = impedance_.poseError();
  if (impedance_.errorSaturated())
    ++diagnostics_.error_saturated_ticks;
  out_.status = AvatarArmStatus::kOk;
  finish(tau_nm);
  fillFeedback(state);
  publishDiagnostics();
  return out_;
}

void AvatarArmController::takeSensorSample() {
  if (!sensor_buffer_.read(sensor_scratch_)) {
    return;
  }
  if (!sensor_scratch_.wrench_in_sensor.allFinite()) {
    ++diagnostics_.sensor_samples_rejected;
    return;
  }
  const Eigen::Matrix3d& r_hand_sensor = parameters_.pose_hand_sensor.linear();
  const Eigen::Matrix3d r_base_sensor = pose_base_hand_.linear() * r_hand_sensor;
  // The load's weight and, with sensor_inertia_compensation, its inertial force: a load
  // accelerating with a reads as if gravity were g - a.
  Eigen::Vector3d apparent_gravity_in_base = model_->gravityInBase();
  if (parameters_.sensor_inertia_compensation)
    apparent_gravity_in_base -= hand_acceleration_filter_.value();
  const Eigen::Vector3d gravity_in_sensor = r_base_sensor.transpose() * apparent_gravity_in_base;
  Vector6d corrected_in_sensor = sensor_scratch_.wrench_in_sensor;
  if (calibration_) {
    corrected_in_sensor =
        calibration_->correct(sensor_scratch_.wrench_in_sensor, gravity_in_sensor);
  }
  // Into the hand frame, about the hand origin.
  const Vector6d in_hand = wrenchAtFrame(parameters_.pose_hand_sensor, corrected_in_sensor);
  if (!in_hand.allFinite()) {
    ++diagnostics_.sensor_samples_rejected;
    return;
  }
  feedback_.sensor_wrench_in_hand = in_hand;
  feedback_.sensor_wrench_valid = true;
  feedback_.sensor_stamp_ns = sensor_scratch_.stamp_ns;
}

void AvatarArmController::enterHolding(const Eigen::Vector3d& position_m,
                                       const Eigen::Quaterniond& orientation) {
  state_ = AvatarArmState::kHolding;
  hold_feedforward_scale_ = 0.0;
  goal_position_m_ = position_m;
  goal_orientation_ = orientation;
  limiter_.reset(position_m, orientation);
}

void AvatarArmController::enterFade(const Eigen::Vector3d& position_m,
                                    const Eigen::Quaterniond& orientation) {
  state_ = AvatarArmState::kFadingIn;
  fade_.start(position_m, orientation);
  goal_position_m_ = position_m;
  goal_orientation_ = orientation;
  limiter_.reset(position_m, orientation);
  ++diagnostics_.fades_started;
}

bool AvatarArmController::leaveForStaleOrJump(bool fresh, bool conflict) {
  if (!fresh) {
    if (!conflict) {
      ++diagnostics_.command_timeouts;
    }
    enterHolding(law_input_.position_m, law_input_.orientation);
    hold_feedforward_scale_ = feedforward_scale_;
    return true;
  }
  if (command_jumped_) {
    ++diagnostics_.goal_jumps;
    enterFade(goal_position_m_, goal_orientation_);
    return true;
  }
  return false;
}

void AvatarArmController::updateGoal(std::int64_t local_ns, double dt_s) {
  const AvatarArmTuning& tuning = diagnostics_.tuning_applied;
  // A publisher conflict or the station stop holds the arm (neither is a command timeout).
  diagnostics_.station_stopped = station_stop_.load(std::memory_order_acquire);
  const bool conflict = validator_.publisherConflict() || diagnostics_.station_stopped;
  const bool fresh = has_command_ && !conflict &&
                     local_ns - command_arrival_ns_ <= toNs(tuning.command_timeout_s);
  switch (state_) {
    case AvatarArmState::kHolding:
      if (fresh) {
        enterFade(goal_position_m_, goal_orientation_);  // from the held pose, s = 0 this tick
      }
      break;
    case AvatarArmState::kFadingIn:
      // A jump during a fade would move the goal by s times the jump: start again from here.
      if (leaveForStaleOrJump(fresh, conflict))
        break;
      fade_.advance(dt_s, tuning.fade_time_s);
      fade_.interpolate(target_position_m_, target_orientation_, goal_position_m_,
                        goal_orientation_);
      if (fade_.finished()) {
        state_ = AvatarArmState::kFollowing;
      }
      break;
    case AvatarArmState::kFollowing:
      if (leaveForStaleOrJump(fresh, conflict))  // a jump fades in from the last tick's goal
        break;
      goal_position_m_ = target_position_m_;
      goal_orientation_ = target_orientation_;
      break;
    case AvatarArmState::kStopped:
      break;
  }
  const bool was_limited = limited_;
  limited_ = false;
  if (state_ == AvatarArmState::kFollowing) {
    // The goal's own motion as the commands give it (zero for steps faster than a hand).
    const Vector6d commanded_twist =
        extrapolating_ ? extrapolated_twist_
                       : Vector6d(command_twist_filter_.value() +
                                  derivative_lag_s_ * command_acceleration_filter_.value());
    limited_ = limiter_.update(goal_position_m_, goal_orientation_, commanded_twist, dt_s);
    goal_position_m_ = limiter_.position();
    goal_orientation_ = limiter_.orientation();
    if (limited_) {
      ++diagnostics_.goal_limited_ticks;
      if (!was_limited)
        ++diagnostics_.goal_limit_episodes;
    }
  } else {
    // Holding, or fading in: the fade is its own bounded path (from the held pose to the
    // target over fade_time_s); the limiter starts from its goal when following begins. (Limiting
    // the fade too held back the fade after a reflex while the operator waved, the target
    // turning at over 2.5 rad/s, and cost the prediction its effect: test_teleop_operator.)
    limiter_.reset(goal_position_m_, goal_orientation_);
  }
  if (state_ == AvatarArmState::kFadingIn || state_ == AvatarArmState::kFollowing) {
    feedback_.has_applied_command = true;
    feedback_.last_command_stamp_ns = command_stamp_ns_;
    feedback_.last_command_sequence = command_sequence_;
  }
  out_.fade_progress = state_ == AvatarArmState::kFadingIn ? fade_.progress() : 1.0;
  out_.goal_position_in_base_m = goal_position_m_;
  out_.goal_orientation_in_base = goal_orientation_;
}

void AvatarArmController::fillFeedForward(double dt_s) {
  switch (state_) {
    case AvatarArmState::kFollowing:
      feedforward_scale_ = 1.0;
      break;
    case AvatarArmState::kFadingIn:
      feedforward_scale_ = fade_.progress();
      break;
    case AvatarArmState::kHolding:
      // Held after a timeout: the stopping goal's twist, nearly at rest by now, decays to zero
      // instead of vanishing in one tick.
      feedforward_scale_ = extrapolating_ ? hold_feedforward_scale_ : 0.0;
      break;
    default:
      feedforward_scale_ = 0.0;
      break;
  }
  Vector6d twist;
  Vector6d acceleration;
  if (extrapolating_) {
    twist = extrapolated_twist_;
    acceleration = extrapolated_acceleration_;
  } else {
    // v_f + tau a_f undoes the first-order lag of the filter: (1 + 2 s tau) / (1 + s tau)^2 is
    // 1 up to second order in s tau.
    acceleration = command_acceleration_filter_.value();
    twist = command_twist_filter_.value() + derivative_lag_s_ * acceleration;
  }
  // Where the limiter holds the goal back, the goal's motion is its path's. (Elsewhere the
  // commands' twist is bounded by max_command_speed_m_per_s and ..._angular_speed; bounding it and
  // its acceleration also by the limiter's passing bounds cost accuracy in contact and at the
  // avatar's velocity limits: main job 1.420 -> 1.432 mm, waving at 1 ms each way 1 -> 2 avatar
  // velocity reflexes with the prediction, test_teleop_operator.)
  if (limited_ && limiter_.translationLimited()) {
    twist.head<3>() = limiter_.twist().head<3>();
    acceleration.head<3>() = limiter_.acceleration().head<3>();
  }
  if (limited_ && limiter_.rotationLimited()) {
    twist.tail<3>() = limiter_.twist().tail<3>();
    acceleration.tail<3>() = limiter_.acceleration().tail<3>();
  }
  law_input_.goal_twist = (feedforward_scale_ * parameters_.velocity_feedforward) * twist;
  law_input_.goal_acceleration =
      (feedforward_scale_ * parameters_.acceleration_feedforward) * acceleration;
  if (has_previous_jacobian_ && dt_s > 0.0) {
    law_input_.hand_bias_acceleration.noalias() =
        ((law_input_.jacobian - previous_jacobian_) / dt_s) * law_input_.qd_rad_per_s;
    law_input_.hand_bias_acceleration *= parameters_.acceleration_feedforward;
  } else {
    law_input_.hand_bias_acceleration.setZero();
  }
  previous_jacobian_ = law_input_.jacobian;
  has_previous_jacobian_ = true;
}

void AvatarArmController::holdDecaying(AvatarArmStatus status) {
  out_.status = status;
  diagnostics_.last_status = status;
  out_.tau_cmd_nm.setZero();
  out_.tau_init_nm.setZero();
  out_.tau_na_nm.setZero();
  out_.tau_ca_nm.setZero();
  publish(output_stage_->hold());
}

void AvatarArmController::finish(const Vector7d& target_nm) {
  publish(output_stage_->apply(target_nm));
}

void AvatarArmController::publish(const Vector7d& tau_nm) {
  diagnostics_.torque_rate_limited_ticks = output_stage_->limitedTicks();
  out_.tau_nm = tau_nm;
  out_.state = state_;
  if (out_.status == AvatarArmStatus::kOk) {
    diagnostics_.last_status = AvatarArmStatus::kOk;
  }
}

void AvatarArmController::fillFeedback(const plant::RobotState& state) {
  feedback_.stamp_ns = state.stamp_ns;
  feedback_.q_rad = state.q_rad;
  if (state.external_wrench_in_hand.allFinite()) {
    feedback_.external_wrench_in_hand = state.external_wrench_in_hand;
  }
  const Eigen::Isometry3d pose_torso_hand = parameters_.pose_torso_base * pose_base_hand_;
  feedback_.hand_position_in_torso_m = pose_torso_hand.translation();
  feedback_.hand_orientation_in_torso = Eigen::Quaterniond(pose_torso_hand.linear());
  feedback_.state = state_;
}

void AvatarArmController::publishDiagnostics() {
  diagnostics_.state = state_;
  diagnostics_.commands = validator_.counters();
  diagnostics_.publisher_conflict = validator_.publisherConflict();
  diagnostics_.active_publisher = validator_.activePublisher();
  diagnostics_.other_publisher = validator_.otherPublisher();
  diagnostics_.safety_stops = feedback_.safety_stops;
  diagnostics_.last_stop_reason = feedback_.last_stop_reason;
  diagnostics_buffer_.write(diagnostics_);
}

}  // namespace control
}  // namespace avatar_telemanip
