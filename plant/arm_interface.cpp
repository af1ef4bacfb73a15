#include "avatar_telemanip/plant/arm_interface.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace plant {
namespace {

[[noreturn]] void invalid(const std::string& name, double value, const std::string& range) {
  throw std::invalid_argument("ArmInterfaceParameters." + name + " = " + std::to_string(value) +
                              " outside " + range);
}

template <typename Vector>
void requireEach(const Vector& v,
                 const std::string& name,
                 double lo,
                 double hi,
                 const std::string& range) {
  for (int i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi)
      invalid(name + "[" + std::to_string(i) + "]", v[i], range);
}

}  // namespace

const char* toString(ArmMode mode) {
  static constexpr EnumName<ArmMode> kNames[] = {
      {ArmMode::kIdle, "idle"},
      {ArmMode::kMoving, "moving"},
      {ArmMode::kReflex, "reflex"},
  };
  return nameOf(mode, kNames);
}

const char* toString(ReflexReason reason) {
  static constexpr EnumName<ReflexReason> kNames[] = {
      {ReflexReason::kNone, "none"},
      {ReflexReason::kCommunication, "communication_constraints_violation"},
      {ReflexReason::kJointPosition, "joint_position_limits_violation"},
      {ReflexReason::kJointVelocity, "joint_velocity_violation"},
      {ReflexReason::kJointTorque, "joint_reflex"},
      {ReflexReason::kCartesianForce, "cartesian_reflex_force"},
      {ReflexReason::kCartesianTorque, "cartesian_reflex_torque"},
  };
  return nameOf(reason, kNames);
}

const char* toString(TorqueCommandStatus status) {
  static constexpr EnumName<TorqueCommandStatus> kNames[] = {
      {TorqueCommandStatus::kAccepted, "accepted"},
      {TorqueCommandStatus::kWrongSize, "wrong_size"},
      {TorqueCommandStatus::kNonFinite, "non_finite"},
  };
  return nameOf(status, kNames);
}

Vector7d GazFriction::torque(const Vector7d& qd) const {
  Vector7d tau;
  for (int i = 0; i < kArmDof; ++i) {
    tau[i] = a_nm[i] / (1.0 + std::exp(-alpha_s_per_rad[i] * (qd[i] + qds_rad_per_s[i]))) -
             a_nm[i] / (1.0 + std::exp(-alpha_s_per_rad[i] * qds_rad_per_s[i]));
  }
  return tau;
}

void ArmInterfaceParameters::validate() const {
  if (!(period_s > 0.0 && period_s <= 0.01))
    invalid("period_s", period_s, "(0, 0.01] s");
  requireEach(torque_limit_nm, "torque_limit_nm", 1e-3, 1000.0, "[0.001, 1000] Nm");
  requireEach(torque_rate_limit_nm_per_s, "torque_rate_limit_nm_per_s", 1e-3, 1e6,
              "[0.001, 1e6] Nm/s");
  requireEach(velocity_limit_rad_per_s, "velocity_limit_rad_per_s", 1e-3, 100.0,
              "[0.001, 100] rad/s");
  requireEach(position_min_rad, "position_min_rad", -10.0, 10.0, "[-10, 10] rad");
  requireEach(position_max_rad, "position_max_rad", -10.0, 10.0, "[-10, 10] rad");
  for (int i = 0; i < kArmDof; ++i)
    if (position_max_rad[i] <= position_min_rad[i])
      invalid("position_max_rad[" + std::to_string(i) + "]", position_max_rad[i],
              "(position_min_rad[" + std::to_string(i) + "], 10] rad");
  requireEach(external_torque_threshold_nm, "external_torque_threshold_nm", 0.1, 1000.0,
              "[0.1, 1000] Nm");
  requireEach(external_force_threshold_n, "external_force_threshold_n", 0.1, 10000.0,
              "[0.1, 10000] N");
  requireEach(external_moment_threshold_nm, "external_moment_threshold_nm", 0.1, 1000.0,
              "[0.1, 1000] Nm");
  if (missed_command_limit < 1 || missed_command_limit > 100000)
    invalid("missed_command_limit", missed_command_limit, "[1, 100000] ticks");
  requireEach(friction.a_nm, "friction.a_nm", 0.0, 100.0, "[0, 100] Nm");
  requireEach(friction.alpha_s_per_rad, "friction.alpha_s_per_rad", 0.0, 1000.0, "[0, 1000] s/rad");
  requireEach(friction.qds_rad_per_s, "friction.qds_rad_per_s", -10.0, 10.0, "[-10, 10] rad/s");
  if (!std::isfinite(load_mass_kg) || load_mass_kg < 0.0 || load_mass_kg > 20.0)
    invalid("load_mass_kg", load_mass_kg, "[0, 20] kg");
  requireEach(load_com_in_sensor_m, "load_com_in_sensor_m", -1.0, 1.0, "[-1, 1] m");
  if (!(brake_frequency_hz >= 0.5 && brake_frequency_hz <= 50.0))
    invalid("brake_frequency_hz", brake_frequency_hz, "[0.5, 50] Hz");
  if (!(brake_damping_ratio >= 0.1 && brake_damping_ratio <= 5.0))
    invalid("brake_damping_ratio", brake_damping_ratio, "[0.1, 5]");
}

ArmInterface::ArmInterface(const ArmInterfaceParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

void ArmInterface::setLoad(double mass_kg, const Eigen::Vector3d& com_in_sensor_m) {
  ArmInterfaceParameters p = parameters_;
  p.load_mass_kg = mass_kg;
  p.load_com_in_sensor_m = com_in_sensor_m;
  p.validate();
  parameters_ = p;
}

void ArmInterface::reset(const ArmMeasurement& m) {
  state_ = ArmState();
  state_.q = m.q;
  state_.qd = m.qd;
  state_.tau_external = m.tau_external;
  state_.wrench_external_in_hand = m.wrench_external_in_hand;
  state_.wrench_external_in_base = m.wrench_external_in_base;
  state_.pose_base_hand = m.pose_base_hand;
  command_.setZero();
  rate_limited_.setZero();
  q_hold_ = m.q;
  fresh_ = false;
}

TorqueCommandStatus ArmInterface::setTorqueCommand(const Eigen::Ref<const Eigen::VectorXd>& tau_nm) {
  if (tau_nm.size() != kArmDof) {
    ++state_.refused_total;
    return TorqueCommandStatus::kWrongSize;
  }
  if (!tau_nm.allFinite()) {
    ++state_.refused_total;
    return TorqueCommandStatus::kNonFinite;
  }
  command_ = tau_nm;
  fresh_ = true;
  return TorqueCommandStatus::kAccepted;
}

bool ArmInterface::recover() {
  if (state_.mode != ArmMode::kReflex)
    return false;
  state_.mode = ArmMode::kIdle;
  state_.reflex_reason = ReflexReason::kNone;
  state_.reflex_joint = -1;
  state_.reflex_value = 0.0;
  state_.reflex_limit = 0.0;
  state_.consecutive_missed = 0;
  fresh_ = false;
  return true;
}

void ArmInterface::enterReflex(ReflexReason reason, int index, double value, double limit) {
  state_.mode = ArmMode::kReflex;
  state_.reflex_reason = reason;
  state_.reflex_joint = index;
  state_.reflex_value = value;
  state_.reflex_limit = limit;
  ++state_.reflex_count;
  q_hold_ = state_.q;
  command_.setZero();
  rate_limited_.setZero();
}

const Vector7d& ArmInterface::beginTick(const Vector7d& q,
                                        const Vector7d& qd,
                                        const Vector7d& gravity_nm,
                                        const Matrix7d* mass_matrix) {
  const Vector7d& limit = parameters_.torque_limit_nm;
  if (state_.mode == ArmMode::kIdle && fresh_) {
    // The first valid command starts torque control; the rate limiter starts from zero.
    state_.mode = ArmMode::kMoving;
    rate_limited_.setZero();
    state_.consecutive_missed = 0;
  }
  if (state_.mode == ArmMode::kMoving) {
    if (fresh_) {
      state_.consecutive_missed = 0;
    } else if (excused_) {
      ++state_.missed_total;
      ++state_.missed_excused_total;
    } else {
      ++state_.consecutive_missed;
      ++state_.missed_total;
    }
  }
  fresh_ = false;
  excused_ = false;
  if (state_.mode == ArmMode::kMoving &&
      state_.consecutive_missed >= parameters_.missed_command_limit) {
    state_.q = q;
    enterReflex(ReflexReason::kCommunication, -1);
  }

  if (state_.mode == ArmMode::kMoving) {
    const Vector7d max_step = parameters_.torque_rate_limit_nm_per_s * parameters_.period_s;
    for (int i = 0; i < kArmDof; ++i) {
      const double saturated = std::max(-limit[i], std::min(limit[i], command_[i]));
      const double step =
          std::max(-max_step[i], std::min(max_step[i], saturated - rate_limited_[i]));
      rate_limited_[i] += step;
    }
    state_.tau_commanded = rate_limited_;
    state_.tau_motor = rate_limited_ + gravity_nm;
  } else {
    // Brakes: hold q_hold_ with a mass-scaled joint-space spring-damper.
    const double w = 2.0 * M_PI * parameters_.brake_frequency_hz;
    const Vector7d acceleration =
        w * w * (q_hold_ - q) - 2.0 * parameters_.brake_damping_ratio * w * qd;
    state_.tau_commanded.setZero();
    state_.tau_motor = gravity_nm;
    if (mass_matrix != nullptr)
      state_.tau_motor.noalias() += (*mass_matrix) * acceleration;
  }
  for (int i = 0; i < kArmDof; ++i)
    state_.tau_motor[i] = std::max(-limit[i], std::min(limit[i], state_.tau_motor[i]));
  return state_.tau_motor;
}

void ArmInterface::endTick(const ArmMeasurement& m) {
  ++state_.tick;
  state_.q = m.q;
  state_.qd = m.qd;
  state_.tau_measured = state_.tau_motor - m.tau_friction;
  state_.tau_external = m.tau_external;
  state_.wrench_external_in_hand = m.wrench_external_in_hand;
  state_.wrench_external_in_base = m.wrench_external_in_base;
  state_.pose_base_hand = m.pose_base_hand;
  if (state_.mode != ArmMode::kMoving)
    return;

  const ArmInterfaceParameters& p = parameters_;
  if (p.joint_position_reflex) {
    for (int i = 0; i < kArmDof; ++i)
      if (m.q[i] < p.position_min_rad[i] || m.q[i] > p.position_max_rad[i])
        return enterReflex(ReflexReason::kJointPosition, i, m.q[i],
                           m.q[i] < p.position_min_rad[i] ? p.position_min_rad[i]
                                                          : p.position_max_rad[i]);
  }
  if (p.joint_velocity_reflex) {
    for (int i = 0; i < kArmDof; ++i)
      if (std::abs(m.qd[i]) > p.velocity_limit_rad_per_s[i])
        return enterReflex(ReflexReason::kJointVelocity, i, m.qd[i],
                           p.velocity_limit_rad_per_s[i]);
  }
  for (int i = 0; i < kArmDof; ++i)
    if (std::abs(m.tau_external[i]) > p.external_torque_threshold_nm[i])
      return enterReflex(ReflexReason::kJointTorque, i, m.tau_external[i],
                         p.external_torque_threshold_nm[i]);
  for (int i = 0; i < 3; ++i)
    if (std::abs(m.wrench_external_in_base[i]) > p.external_force_threshold_n[i])
      return enterReflex(ReflexReason::kCartesianForce, i, m.wrench_external_in_base[i],
                         p.external_force_threshold_n[i]);
  for (int i = 0; i < 3; ++i)
    if (std::abs(m.wrench_external_in_base[3 + i]) > p.external_moment_threshold_nm[i])
      return enterReflex(ReflexReason::kCartesianTorque, i, m.wrench_external_in_base[3 + i],
                         p.external_moment_threshold_nm[i]);
}

}  // namespace plant
}  // namespace avatar_telemanip
