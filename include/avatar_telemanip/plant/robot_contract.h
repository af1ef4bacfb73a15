// The robot contract (DESIGN.md), per arm, as the Panda's 1 kHz torque interface: what a robot
// (the simulated plant::ArmInterface, or a hardware driver) reports each tick and what a
// controller answers. ROS-free; the messages ArmState.msg and ArmCommand.msg carry the same.
//
// Each 1 ms the robot reports its state: joint positions and velocities, the measured joint
// torques without its own gravity compensation, its estimate of the external wrench at the hand
// frame, and its mode (ready, moving, reflex stop, with the reason). The controller answers with
// 7 joint torques for that tick, gravity excluded; the robot adds gravity compensation, saturates
// torques and their rate (1000 Nm/s), and stops with a reflex when a threshold is exceeded, until
// told to recover.
#pragma once

#include <cstdint>

#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace plant {

enum class ArmMode {
  kIdle,    // brakes hold; waiting for the first command (at start and after recover())
  kMoving,  // torque control: commands reach the motors
  kReflex,  // stopped by a reflex; brakes hold until recover()
};

enum class ReflexReason {
  kNone,
  kCommunication,    // too many missed commands in a row
  kJointPosition,    // a joint left its position range
  kJointVelocity,    // |qd_i| above its velocity limit
  kJointTorque,      // |estimated external joint torque_i| above its threshold
  kCartesianForce,   // |estimated external force| (one axis, base frame) above threshold
  kCartesianTorque,  // |estimated external torque| (one axis, base frame) above threshold
};

/// What the robot does with a torque command.
enum class TorqueCommandStatus { kAccepted, kWrongSize, kNonFinite };

const char* toString(ArmMode mode);
const char* toString(ReflexReason reason);
const char* toString(TorqueCommandStatus status);

/// One tick's robot state, as a controller reads it.
struct RobotState {
  /// [ns] the sample time on the station's clock (ROS time: what commands and feedback are
  /// stamped with, so it may step with the clock).
  std::int64_t stamp_ns = 0;
  /// The robot's own control tick counter (1 ms per tick, increasing, never stepped; libfranka's
  /// robot time), -1 where the robot gives none. The controllers order states and time their own
  /// timeouts by it, so a step of the station's clock changes neither.
  std::int64_t tick = -1;
  Vector7d q_rad = Vector7d::Zero();                    // [rad]
  Vector7d qd_rad_per_s = Vector7d::Zero();             // [rad/s]
  Vector7d tau_measured_nm = Vector7d::Zero();          // [Nm] gravity excluded
  Vector6d external_wrench_in_hand = Vector6d::Zero();  // robot's estimate [N; Nm], hand frame
  ArmMode mode = ArmMode::kMoving;
  ReflexReason reflex = ReflexReason::kNone;  // why, while mode is kReflex
};

}  // namespace plant
}  // namespace avatar_telemanip
