// The simulated 1 kHz torque interface of one Panda-like arm (ROS-free): what the robot does
// between the controller's torque and the motors, and what it reports back (DESIGN.md, the robot
// contract, robot_contract.h). The physics lives in StationSimulator; this class is the robot's
// firmware.
//
// Each tick, in this order:
//  1. The controller hands over 7 joint torques (gravity excluded) with setTorqueCommand(). A
//     vector of the wrong size or with a NaN/Inf is refused and counts as missed. A tick without
//     a fresh valid command reuses the last one; missed_command_limit (20) missed ticks in a row
//     stop the arm with the communication reflex. A tick the robot itself gave the controller no
//     time to answer (excuseMissedCommand(): a simulator on a shared machine catching up on its
//     own lateness, publishing states faster than one per period) still reuses the last torque
//     but does not count toward that limit (counted apart): the Panda's loop is hard real time,
//     so its check judges only the controller.
//  2. beginTick() turns the command into motor torques: saturation at the torque limit, rate
//     limit (1000 Nm/s, so at most 1 Nm per 1 ms tick) against the previous tick's command,
//     then gravity compensation for the arm's links and the configured end-effector load, then
//     the torque limit once more on the sum. While idle (no command yet, or after recover())
//     and in a reflex stop, the brakes hold the arm where it stopped instead: a stiff joint hold
//     scaled by the mass matrix, within the torque limits.
//  3. The simulator advances 1 ms, with the friction torque of the joints (Gaz et al., when on).
//  4. endTick() takes the new joint state and the residual-based external torque estimate and
//     checks the reflexes in a fixed order (communication, joint position, joint velocity,
//     external joint torque, Cartesian force, Cartesian torque): the first threshold exceeded
//     on this tick stops the arm on this tick, and the mode says why.
// recover() leaves a reflex stop: the arm stays braked (idle) until the next valid command.
//
// Real time: every method allocates nothing and builds no string.
#pragma once

#include <cstdint>

#include "avatar_telemanip/plant/robot_contract.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace plant {


/// Joint friction identified by Gaz et al. 2019 (panda.yaml):
/// tau_f,i = A_i / (1 + exp(-alpha_i (qd_i + qds_i))) - A_i / (1 + exp(-alpha_i qds_i)),
/// the torque the motor spends on friction (it opposes the motion).
struct GazFriction {
  Vector7d a_nm = (Vector7d() << 0.54615,
                   0.87224,
                   0.64068,
                   1.2794,
                   0.83904,
                   0.30301,
                   0.56489)
                      .finished();  // [Nm]
  Vector7d alpha_s_per_rad = (Vector7d() << 5.1181,
                              9.0657,
                              10.136,
                              5.5903,
                              8.3469,
                              17.133,
                              10.336)
                                 .finished();  // [s/rad]
  Vector7d qds_rad_per_s =
      (Vector7d() << 0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526)
          .finished();  // [rad/s]

  /// tau_f(qd) [Nm].
  Vector7d torque(const Vector7d& qd_rad_per_s) const;
};

struct ArmInterfaceParameters {
  double period_s = kControlPeriodS;  // [s]
  // Panda limits (FCI specification, panda.yaml).
  Vector7d torque_limit_nm = (Vector7d() << 87, 87, 87, 87, 12, 12, 12).finished();  // [Nm]
  Vector7d torque_rate_limit_nm_per_s = Vector7d::Constant(1000.0);                  // [Nm/s]
  Vector7d velocity_limit_rad_per_s =
      (Vector7d() << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61).finished();  // [rad/s]
  Vector7d position_min_rad =
      (Vector7d() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
  Vector7d position_max_rad =
      (Vector7d() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
  // Reflex thresholds on the estimated external torques and wrench; defaults: the "nominal"
  // collision thresholds of franka_ros' franka_control (collision_config).
  Vector7d external_torque_threshold_nm =
      (Vector7d() << 20, 20, 18, 18, 16, 14, 12).finished();       // [Nm]
  Eigen::Vector3d external_force_threshold_n{20.0, 20.0, 20.0};    // [N] per base axis
  Eigen::Vector3d external_moment_threshold_nm{25.0, 25.0, 25.0};  // [Nm] per base axis
  bool joint_position_reflex = true;  // stop when a joint leaves [position_min, position_max]
  bool joint_velocity_reflex = true;  // stop when |qd_i| > velocity_limit
  int missed_command_limit = 20;      // [ticks] missed in a row -> communication reflex
  bool friction_enabled = true;       // Gaz friction in the simulated joints
  GazFriction friction;
  // The end-effector load the robot's gravity compensation assumes (as Panda's setLoad, set by
  // the F/T calibration): everything mounted distal of the F/T sensor.
  double load_mass_kg = 0.0;                                       // [kg]
  Eigen::Vector3d load_com_in_sensor_m = Eigen::Vector3d::Zero();  // [m] sensor frame
  // Brake hold while idle or stopped: joint-space hold of this natural frequency and damping
  // ratio, tau = g + M (w^2 (q_hold - q) - 2 zeta w qd), limited to the torque limits.
  double brake_frequency_hz = 8.0;  // [Hz]
  double brake_damping_ratio = 1.0;

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/// What the robot reports every tick.
struct ArmState {
  std::int64_t tick = 0;                      // ticks done since start
  Vector7d q = Vector7d::Zero();              // [rad]
  Vector7d qd = Vector7d::Zero();             // [rad/s]
  Vector7d tau_measured = Vector7d::Zero();   // [Nm] link-side joint torque (gravity incl.)
  Vector7d tau_commanded = Vector7d::Zero();  // [Nm] command after saturation and rate limit
  Vector7d tau_motor = Vector7d::Zero();      // [Nm] motor torque applied (gravity incl.)
  Vector7d tau_external = Vector7d::Zero();   // [Nm] estimated external joint torque
  Vector6d wrench_external_in_hand = Vector6d::Zero();  // [N, Nm] at the hand frame origin
  Vector6d wrench_external_in_base = Vector6d::Zero();  // [N, Nm] at the hand origin, base axes
  Eigen::Isometry3d pose_base_hand = Eigen::Isometry3d::Identity();
  ArmMode mode = ArmMode::kIdle;
  ReflexReason reflex_reason = ReflexReason::kNone;
  int reflex_joint = -1;            // joint or axis that tripped the reflex, -1 if none
  double reflex_value = 0.0;        // what tripped it: the joint's or axis' measured value
  double reflex_limit = 0.0;        // and the limit it passed (0 for the communication reflex)
  int consecutive_missed = 0;       // [ticks]
  std::uint64_t missed_total = 0;   // ticks without a fresh valid command while moving
  std::uint64_t missed_excused_total = 0;  // of those, ticks excused (excuseMissedCommand)
  std::uint64_t refused_total = 0;  // commands refused (wrong size, non-finite)
  std::uint64_t reflex_count = 0;

  /// The robot contract's measured torque (DESIGN.md): link side, without the robot's own gravity
  /// compensation (the motor torque above the command is that compensation) [Nm].
  Vector7d tauMeasuredWithoutGravity() const { return tau_measured - (tau_motor - tau_commanded); }

  /// What a controller reads of this state (the robot contract), stamped stamp_ns.
  RobotState robotState(std::int64_t stamp_ns) const {
    RobotState s;
    s.stamp_ns = stamp_ns;
    s.tick = tick;
    s.q_rad = q;
    s.qd_rad_per_s = qd;
    s.tau_measured_nm = tauMeasuredWithoutGravity();
    s.external_wrench_in_hand = wrench_external_in_hand;
    s.mode = mode;
    s.reflex = reflex_reason;
    return s;
  }
};

/// What the simulator measures at the end of a tick.
struct ArmMeasurement {
  Vector7d q = Vector7d::Zero();             // [rad]
  Vector7d qd = Vector7d::Zero();            // [rad/s]
  Vector7d tau_friction = Vector7d::Zero();  // [Nm] friction spent by the motors (Gaz)
  Vector7d tau_external = Vector7d::Zero();  // [Nm] residual-based external torque estimate
  Vector6d wrench_external_in_hand = Vector6d::Zero();
  Vector6d wrench_external_in_base = Vector6d::Zero();
  Eigen::Isometry3d pose_base_hand = Eigen::Isometry3d::Identity();
};

class ArmInterface {
 public:
  explicit ArmInterface(const ArmInterfaceParameters& parameters = {});

  const ArmInterfaceParameters& parameters() const { return parameters_; }
  /// Changes the end-effector load used by the gravity compensation (as Panda's setLoad).
  void setLoad(double mass_kg, const Eigen::Vector3d& com_in_sensor_m);
  void setFrictionEnabled(bool enabled) { parameters_.friction_enabled = enabled; }

  // --- controller side -------------------------------------------------------------------
  /// The command for the coming tick [Nm] (gravity excluded). Refused commands count as missed.
  TorqueCommandStatus setTorqueCommand(const Eigen::Ref<const Eigen::VectorXd>& tau_nm);
  /// Leaves a reflex stop (the arm stays braked until the next valid command). Returns false
  /// when the arm was not stopped by a reflex.
  bool recover();

  // --- plant side ------------------------------------------------------------------------
  /// The coming tick follows the last state too soon for the controller to answer (the robot's
  /// own lateness): without a fresh command it is not counted toward missed_command_limit.
  void excuseMissedCommand() { excused_ = true; }
  /// Starts the arm braked where it is measured (no command yet).
  void reset(const ArmMeasurement& measurement);
  /// True when beginTick() needs the mass matrix (brakes holding).
  bool braking() const { return state_.mode != ArmMode::kMoving; }
  /// Motor torques for the coming tick [Nm]. gravity_nm: torques that hold the arm's links and
  /// the configured load against gravity at the current q; mass_matrix: used only while
  /// braking() (may be nullptr otherwise).
  const Vector7d& beginTick(const Vector7d& q,
                            const Vector7d& qd,
                            const Vector7d& gravity_nm,
                            const Matrix7d* mass_matrix);
  /// Ends the tick with the new joint state and estimates; checks the reflexes.
  void endTick(const ArmMeasurement& measurement);

  const ArmState& state() const { return state_; }

 private:
  void enterReflex(ReflexReason reason, int index, double value = 0.0, double limit = 0.0);

  ArmInterfaceParameters parameters_;
  ArmState state_;
  Vector7d command_ = Vector7d::Zero();       // last valid command [Nm]
  Vector7d rate_limited_ = Vector7d::Zero();  // previous tick's command after the limits [Nm]
  Vector7d q_hold_ = Vector7d::Zero();        // brake hold position [rad]
  bool fresh_ = false;                        // a valid command arrived for this tick
  bool excused_ = false;                      // excuseMissedCommand() for this tick
};

}  // namespace plant
}  // namespace avatar_telemanip
