// ArmInterface on its own (no physics): the robot's firmware between a controller's torques and
// the motors, tick by tick.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "avatar_telemanip/plant/arm_interface.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const Vector7d kGravity = (Vector7d() << 0.0, -20.0, 1.0, 15.0, 0.5, 2.0, 0.1).finished();

ArmMeasurement still() {
  ArmMeasurement m;
  m.q << 0.0, 0.3, 0.0, -2.0, 0.0, 2.0, 0.8;
  return m;
}

/// One tick with the arm still; returns the motor torque.
Vector7d tick(ArmInterface& arm, const ArmMeasurement& m = still()) {
  const Matrix7d mass = Matrix7d::Identity();
  const Vector7d tau = arm.beginTick(m.q, m.qd, kGravity, &mass);
  arm.endTick(m);
  return tau;
}

ArmInterface movingArm(const ArmInterfaceParameters& p = {}) {
  ArmInterface arm(p);
  arm.reset(still());
  EXPECT_EQ(arm.setTorqueCommand(Vector7d::Zero()), TorqueCommandStatus::kAccepted);
  tick(arm);
  EXPECT_EQ(arm.state().mode, ArmMode::kMoving);
  return arm;
}

TEST(ArmInterface, SaturationAndRateLimitHoldOnEveryTickOfATorqueStep) {
  ArmInterface arm = movingArm();
  const ArmInterfaceParameters& p = arm.parameters();
  const Vector7d step = (Vector7d() << 200, -200, 100, -100, 50, -50, 30).finished();
  Vector7d previous = arm.state().tau_commanded;
  double largest_change = 0.0;
  for (int k = 0; k < 200; ++k) {
    arm.setTorqueCommand(step);
    const Vector7d motor = tick(arm);
    const Vector7d commanded = arm.state().tau_commanded;
    for (int i = 0; i < kArmDof; ++i) {
      // <= 1000 Nm/s * 1 ms per tick, within 87 / 12 Nm, on every tick.
      ASSERT_LE(std::abs(commanded[i] - previous[i]), 1.0 + 1e-12)
          << "tick " << k << " joint " << i;
      ASSERT_LE(std::abs(commanded[i]), p.torque_limit_nm[i] + 1e-12) << "tick " << k;
      ASSERT_LE(std::abs(motor[i]), p.torque_limit_nm[i] + 1e-12) << "tick " << k;
      largest_change = std::max(largest_change, std::abs(commanded[i] - previous[i]));
    }
    previous = commanded;
  }
  EXPECT_NEAR(largest_change, 1.0, 1e-12);  // the limit is used, not undercut
  EXPECT_NEAR(previous[0], 87.0, 1e-12);    // saturated after 87 ticks
  EXPECT_NEAR(previous[4], 12.0, 1e-12);
  EXPECT_NEAR(previous[6], 12.0, 1e-12);
  EXPECT_EQ(arm.state().mode, ArmMode::kMoving);
}

TEST(ArmInterface, GravityCompensationIsAddedAndTheSumSaturates) {
  ArmInterface arm = movingArm();
  const Vector7d motor = tick(arm);
  EXPECT_TRUE(motor.isApprox(kGravity, 1e-12)) << motor.transpose();  // zero command: g only
  for (int k = 0; k < 100; ++k) {
    arm.setTorqueCommand(Vector7d::Constant(-87.0));
    tick(arm);
  }
  // Joint 2 (index 1): -87 command + (-20) gravity is cut at -87 Nm.
  EXPECT_NEAR(arm.state().tau_motor[1], -87.0, 1e-12);
}

TEST(ArmInterface, NineteenMissedCommandsKeepMovingAndTwentyStopTheArm) {
  ArmInterface arm = movingArm();
  const Vector7d command = Vector7d::Constant(0.5);
  arm.setTorqueCommand(command);
  tick(arm);
  for (int k = 0; k < 19; ++k) {
    const Vector7d motor = tick(arm);  // no command: the last one is reused
    EXPECT_TRUE(motor.isApprox(command + kGravity, 1e-12)) << "missed tick " << k;
  }
  EXPECT_EQ(arm.state().mode, ArmMode::kMoving);
  EXPECT_EQ(arm.state().consecutive_missed, 19);
  arm.setTorqueCommand(command);  // a fresh command resets the count
  tick(arm);
  EXPECT_EQ(arm.state().consecutive_missed, 0);
  for (int k = 0; k < 19; ++k)
    tick(arm);
  EXPECT_EQ(arm.state().mode, ArmMode::kMoving);
  tick(arm);  // the 20th missed tick in a row
  EXPECT_EQ(arm.state().mode, ArmMode::kReflex);
  EXPECT_EQ(arm.state().reflex_reason, ReflexReason::kCommunication);
  EXPECT_EQ(arm.state().missed_total, 39u);
}

TEST(ArmInterface, ExcusedTicksReuseTheTorqueButDoNotCountTowardTheCommunicationReflex) {
  ArmInterface arm = movingArm();
  const Vector7d command = Vector7d::Constant(0.5);
  arm.setTorqueCommand(command);
  tick(arm);
  for (int k = 0; k < 19; ++k)
    tick(arm);  // 19 missed ticks in a row: one short of the reflex
  for (int k = 0; k < 50; ++k) {
    arm.excuseMissedCommand();  // the robot was late: the controller had no time to answer
    const Vector7d motor = tick(arm);
    EXPECT_TRUE(motor.isApprox(command + kGravity, 1e-12)) << "excused tick " << k;
  }
  EXPECT_EQ(arm.state().mode, ArmMode::kMoving);
  EXPECT_EQ(arm.state().consecutive_missed, 19);
  EXPECT_EQ(arm.state().missed_total, 69u);
  EXPECT_EQ(arm.state().missed_excused_total, 50u);
  arm.excuseMissedCommand();  // an excuse is for one tick only ...
  arm.setTorqueCommand(command);
  tick(arm);  // ... and a fresh command is not an excused miss
  EXPECT_EQ(arm.state().missed_excused_total, 50u);
  EXPECT_EQ(arm.state().consecutive_missed, 0);
  for (int k = 0; k < 20; ++k)
    tick(arm);  // not excused: the 20th stops the arm
  EXPECT_EQ(arm.state().mode, ArmMode::kReflex);
  EXPECT_EQ(arm.state().reflex_reason, ReflexReason::kCommunication);
}

TEST(ArmInterface, BadCommandsAreRefusedAndCountAsMissed) {
  ArmInterface arm = movingArm();
  arm.setTorqueCommand(Vector7d::Constant(1.0));
  tick(arm);
  Vector7d bad = Vector7d::Constant(2.0);
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(arm.setTorqueCommand(bad), TorqueCommandStatus::kNonFinite);
  Vector7d motor = tick(arm);
  EXPECT_TRUE(motor.allFinite());
  EXPECT_TRUE(motor.isApprox(Vector7d::Constant(1.0) + kGravity, 1e-12));  // last good command
  EXPECT_EQ(arm.state().consecutive_missed, 1);
  bad[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(arm.setTorqueCommand(bad), TorqueCommandStatus::kNonFinite);
  tick(arm);
  EXPECT_EQ(arm.setTorqueCommand(Eigen::VectorXd::Zero(6)), TorqueCommandStatus::kWrongSize);
  tick(arm);
  EXPECT_EQ(arm.state().refused_total, 3u);
  EXPECT_EQ(arm.state().consecutive_missed, 3);
  for (int k = 0; k < 17; ++k) {
    arm.setTorqueCommand(Eigen::VectorXd::Zero(8));
    tick(arm);
  }
  EXPECT_EQ(arm.state().mode, ArmMode::kReflex);
  EXPECT_EQ(arm.state().reflex_reason, ReflexReason::kCommunication);
}

/// Runs ticks with a measurement that ramps a quantity through its threshold; returns the tick
/// at which the reflex fired and the first tick the quantity was above the threshold.
struct Crossing {
  int first_above = -1;
  int reflex = -1;
};

template <typename Set>
Crossing ramp(ArmInterface& arm, double threshold, Set set) {
  Crossing c;
  for (int k = 0; k < 400; ++k) {
    const double value = threshold * (0.9 + 0.001 * k);  // passes the threshold at k = 100
    ArmMeasurement m = still();
    set(m, value);
    arm.setTorqueCommand(Vector7d::Zero());
    const Matrix7d mass = Matrix7d::Identity();
    arm.beginTick(m.q, m.qd, kGravity, &mass);
    arm.endTick(m);
    if (c.first_above < 0 && value > threshold)
      c.first_above = k;
    if (arm.state().mode == ArmMode::kReflex) {
      c.reflex = k;
      break;
    }
  }
  return c;
}

TEST(ArmInterface, ReflexFiresOnTheTickEachThresholdIsCrossed) {
  const ArmInterfaceParameters p;
  struct Case {
    ReflexReason reason;
    int index;
    double threshold;
    void (*set)(ArmMeasurement&, double);
  };
  const Case cases[] = {
      {ReflexReason::kJointVelocity, 4, p.velocity_limit_rad_per_s[4],
       [](ArmMeasurement& m, double v) { m.qd[4] = -v; }},
      {ReflexReason::kJointTorque, 1, p.external_torque_threshold_nm[1],
       [](ArmMeasurement& m, double v) { m.tau_external[1] = v; }},
      {ReflexReason::kCartesianForce, 2, p.external_force_threshold_n[2],
       [](ArmMeasurement& m, double v) { m.wrench_external_in_base[2] = -v; }},
      {ReflexReason::kCartesianTorque, 0, p.external_moment_threshold_nm[0],
       [](ArmMeasurement& m, double v) { m.wrench_external_in_base[3] = v; }},
      // q4 = -2 * 0.0698 + v rises through its upper limit -0.0698 as v passes 0.0698.
      {ReflexReason::kJointPosition, 3, -p.position_max_rad[3],
       [](ArmMeasurement& m, double v) { m.q[3] = -2.0 * 0.0698 + v; }},
  };
  for (const Case& c : cases) {
    ArmInterface arm = movingArm();
    const Crossing x = ramp(arm, c.threshold, c.set);
    ASSERT_GE(x.reflex, 0) << toString(c.reason) << " never fired";
    EXPECT_EQ(x.reflex, x.first_above) << toString(c.reason);  // on the same tick
    EXPECT_EQ(arm.state().reflex_reason, c.reason);
    EXPECT_EQ(arm.state().reflex_joint, c.index) << toString(c.reason);
    // The record names what tripped it: the measured value beyond the limit it passed.
    if (c.reason == ReflexReason::kJointPosition) {
      EXPECT_DOUBLE_EQ(arm.state().reflex_limit, p.position_max_rad[3]);
      EXPECT_GT(arm.state().reflex_value, arm.state().reflex_limit);
    } else {
      EXPECT_DOUBLE_EQ(arm.state().reflex_limit, c.threshold) << toString(c.reason);
      EXPECT_GT(std::abs(arm.state().reflex_value), c.threshold) << toString(c.reason);
    }
    // recover() resumes: idle (braked) until the next command, then moving again.
    EXPECT_TRUE(arm.recover());
    EXPECT_EQ(arm.state().mode, ArmMode::kIdle);
    EXPECT_EQ(arm.state().reflex_reason, ReflexReason::kNone);
    arm.setTorqueCommand(Vector7d::Constant(0.2));
    tick(arm);
    EXPECT_EQ(arm.state().mode, ArmMode::kMoving) << toString(c.reason);
    EXPECT_NEAR(arm.state().tau_commanded[0], 0.2, 1e-12);
  }
}

TEST(ArmInterface, ReflexIgnoresCommandsUntilRecoverAndBrakesHold) {
  ArmInterface arm = movingArm();
  ArmMeasurement fast = still();
  fast.qd[0] = 3.0;  // above 2.175 rad/s
  arm.setTorqueCommand(Vector7d::Constant(5.0));
  tick(arm, fast);
  ASSERT_EQ(arm.state().mode, ArmMode::kReflex);
  arm.setTorqueCommand(Vector7d::Constant(5.0));
  // Braking: tau = g + M (w^2 (q_hold - q) - 2 zeta w qd); with qd = 3 rad/s on joint 1 it
  // opposes the motion (and saturates).
  const Matrix7d mass = Matrix7d::Identity();
  const Vector7d motor = arm.beginTick(fast.q, fast.qd, kGravity, &mass);
  EXPECT_NEAR(motor[0], -87.0, 1e-9);
  EXPECT_TRUE(arm.state().tau_commanded.isZero());
  arm.endTick(still());
  EXPECT_FALSE(ArmInterface(ArmInterfaceParameters()).recover());  // nothing to recover from
}

TEST(ArmInterface, GazFrictionOpposesMotionAndVanishesAtRest) {
  const GazFriction f;
  EXPECT_LT(f.torque(Vector7d::Zero()).cwiseAbs().maxCoeff(), 1e-15);
  const Vector7d fast = f.torque(Vector7d::Constant(1.0));
  const Vector7d back = f.torque(Vector7d::Constant(-1.0));
  for (int i = 0; i < kArmDof; ++i) {
    EXPECT_GT(fast[i], 0.0);
    EXPECT_LT(back[i], 0.0);
    EXPECT_LT(fast[i], f.a_nm[i]);  // bounded by A
  }
}

TEST(ArmInterface, ParameterValidationNamesTheParameterAndItsRange) {
  ArmInterfaceParameters p;
  p.torque_rate_limit_nm_per_s[2] = -1.0;
  try {
    ArmInterface arm(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("torque_rate_limit_nm_per_s[2]"), std::string::npos) << what;
    EXPECT_NE(what.find("Nm/s"), std::string::npos) << what;
  }
  ArmInterfaceParameters q;
  q.missed_command_limit = 0;
  EXPECT_THROW(ArmInterface{q}, std::invalid_argument);
  ArmInterface arm;
  EXPECT_THROW(arm.setLoad(-1.0, Eigen::Vector3d::Zero()), std::invalid_argument);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
