// GoalLimiter: the operator's motion passes bit for bit; steps and streams faster than the bound
// are followed within the speed and acceleration bounds, and caught.
#include <cmath>

#include <gtest/gtest.h>

#include "avatar_telemanip/control/cartesian_impedance.h"
#include "avatar_telemanip/control/goal_limiter.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kDt = 0.001;

struct Trace {
  double max_speed = 0.0;
  double max_acceleration = 0.0;
  double max_overshoot = 0.0;  // beyond the target along the step [m]
  int caught_tick = -1;        // first tick with the goal at the target and passing
};

TEST(GoalLimiter, MotionWithinTheBoundsPassesBitForBit) {
  GoalLimiter limiter{GoalLimiterParameters{}};
  const Eigen::Vector3d centre(0.4, 0.2, -0.27);
  limiter.reset(centre, Eigen::Quaterniond::Identity());
  // The tracking tests' acceptance motion: 0.15 m at 1 Hz (0.94 m/s peak), +-0.3 rad at 1 Hz.
  for (int k = 1; k <= 3000; ++k) {
    const double t = k * kDt;
    const Eigen::Vector3d p = centre + Eigen::Vector3d(0.15 * std::sin(2 * M_PI * t), 0.0, 0.0);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * std::sin(2 * M_PI * t),
                                                 Eigen::Vector3d::UnitZ()));
    ASSERT_FALSE(limiter.update(p, q, Vector6d::Zero(), kDt)) << "tick " << k;
    ASSERT_EQ(limiter.position(), p) << "tick " << k;
    ASSERT_EQ(limiter.orientation().coeffs(), q.coeffs()) << "tick " << k;
  }
}

Trace stepResponse(const GoalLimiterParameters& p, const Eigen::Vector3d& step, int ticks) {
  GoalLimiter limiter{p};
  limiter.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  Trace trace;
  Eigen::Vector3d previous_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  const Eigen::Vector3d direction = step.normalized();
  for (int k = 1; k <= ticks; ++k) {
    const bool limited = limiter.update(step, Eigen::Quaterniond::Identity(), Vector6d::Zero(), kDt);
    const Eigen::Vector3d v = (limiter.position() - previous) / kDt;
    if (limited) {
      trace.max_speed = std::max(trace.max_speed, v.norm());
      trace.max_acceleration =
          std::max(trace.max_acceleration, (v - previous_velocity).norm() / kDt);
    }
    trace.max_overshoot =
        std::max(trace.max_overshoot, (limiter.position() - step).dot(direction));
    if (!limited && trace.caught_tick < 0)
      trace.caught_tick = k;
    previous_velocity = v;
    previous = limiter.position();
  }
  return trace;
}

TEST(GoalLimiter, AStepIsFollowedWithinTheBoundsAndCaught) {
  GoalLimiterParameters p;
  const Trace trace = stepResponse(p, Eigen::Vector3d(0.0, 0.0, 0.2), 1000);
  EXPECT_LE(trace.max_speed, p.catch_up_speed_m_per_s * (1 + 1e-9));
  EXPECT_LE(trace.max_acceleration, p.catch_up_acceleration_m_per_s2 * (1 + 1e-6));
  EXPECT_LE(trace.max_overshoot, p.catch_tolerance_m);
  // 0.2 m at 5 m/s^2 and 0.5 m/s: 0.1 s up and 0.1 s down (25 mm each), 0.15 m cruising:
  // 0.5 s (the last tick takes the catch tolerance).
  EXPECT_GE(trace.caught_tick, 490);
  EXPECT_LE(trace.caught_tick, 530);
}

TEST(GoalLimiter, AFarStepCruisesAtTheSpeedBound) {
  GoalLimiterParameters p;
  const Trace trace = stepResponse(p, Eigen::Vector3d(1.0, 0.0, 0.0), 3000);
  EXPECT_NEAR(trace.max_speed, p.catch_up_speed_m_per_s, 1e-6);
  // 1 m: 0.1 s accelerating, 0.1 s braking (0.05 m), 0.95 m at 0.5 m/s: 2.1 s.
  EXPECT_GE(trace.caught_tick, 2090);
  EXPECT_LE(trace.caught_tick, 2130);
}

TEST(GoalLimiter, AStreamOfStepsBelowAJumpThresholdIsNotFollowedAsMotion) {
  // 4.9 cm per tick (49 m/s), for 20 ticks: the goal moves at most at the speed bound.
  GoalLimiterParameters p;
  GoalLimiter limiter{p};
  limiter.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  double max_speed = 0.0;
  for (int k = 1; k <= 3000; ++k) {  // 0.98 m at 0.5 m/s: 2.1 s
    if (k <= 20)
      target.x() += 0.049;
    limiter.update(target, Eigen::Quaterniond::Identity(), Vector6d::Zero(), kDt);
    max_speed = std::max(max_speed, (limiter.position() - previous).norm() / kDt);
    previous = limiter.position();
    if (k == 20) {
      EXPECT_LE(limiter.position().x(), 0.00105 + 1e-12);  // a ramp of 5 m/s^2 for 20 ms
    }
  }
  EXPECT_LE(max_speed, p.catch_up_speed_m_per_s * (1 + 1e-9));
  EXPECT_FALSE(limiter.translationLimited());
  EXPECT_EQ(limiter.position(), target);
}

TEST(GoalLimiter, AMovingTargetIsCaughtNotOnlyTrailed) {
  // A 5 cm step, then the target moves on at 0.2 m/s: the goal is back on it.
  GoalLimiter limiter{GoalLimiterParameters{}};
  limiter.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  Eigen::Vector3d target(0.05, 0.0, 0.0);
  int caught = -1;
  for (int k = 1; k <= 1000; ++k) {
    target.y() += 0.2 * kDt;
    const Vector6d twist = (Vector6d() << 0.0, 0.2, 0.0, 0.0, 0.0, 0.0).finished();
    const bool limited = limiter.update(target, Eigen::Quaterniond::Identity(), twist, kDt);
    if (!limited && caught < 0)
      caught = k;
  }
  EXPECT_GT(caught, 0);
  EXPECT_LT(caught, 400);
  EXPECT_EQ(limiter.position(), target);
}

TEST(GoalLimiter, ATargetFasterThanTheCatchUpSpeedIsMatchedAtItsOwnVelocity) {
  // 1 m/s (between the 0.5 m/s catch-up speed and the 1.5 m/s passing bound) after a 5 cm step:
  // the path matches the target's velocity and catches it.
  GoalLimiter limiter{GoalLimiterParameters{}};
  limiter.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  Eigen::Vector3d target(0.05, 0.0, 0.0);
  const Vector6d twist = (Vector6d() << 0.0, 1.0, 0.0, 0.0, 0.0, 0.0).finished();
  int caught = -1;
  for (int k = 1; k <= 1000 && caught < 0; ++k) {
    target.y() += 1.0 * kDt;
    if (!limiter.update(target, Eigen::Quaterniond::Identity(), twist, kDt))
      caught = k;
  }
  EXPECT_GT(caught, 0);
  EXPECT_LT(caught, 600);
}

TEST(GoalLimiter, ARotationStepIsBoundedAndCaught) {
  GoalLimiterParameters p;
  GoalLimiter limiter{p};
  limiter.reset(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  const Eigen::Quaterniond target(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY()));
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  double max_rate = 0.0;
  int caught = -1;
  for (int k = 1; k <= 2000; ++k) {
    const bool limited = limiter.update(Eigen::Vector3d::Zero(), target, Vector6d::Zero(), kDt);
    max_rate = std::max(
        max_rate, CartesianImpedance::orientationError(limiter.orientation(), previous).norm() /
                      kDt);
    previous = limiter.orientation();
    if (!limited && caught < 0)
      caught = k;
    EXPECT_FALSE(limiter.translationLimited());
  }
  EXPECT_LE(max_rate, p.catch_up_angular_speed_rad_per_s * (1 + 1e-6));
  // 1 rad at 10 rad/s^2, 1 rad/s: 0.1 s up, 0.1 s down, 0.9 rad cruising: 1.1 s.
  EXPECT_GE(caught, 1090);
  EXPECT_LE(caught, 1130);
  EXPECT_EQ(limiter.orientation().coeffs(), target.coeffs());
}

TEST(GoalLimiter, NonFiniteTargetsLeaveTheGoalWhereItWas) {
  GoalLimiter limiter{GoalLimiterParameters{}};
  const Eigen::Vector3d p(0.1, 0.2, 0.3);
  limiter.reset(p, Eigen::Quaterniond::Identity());
  limiter.update(Eigen::Vector3d(NAN, 0.0, 0.0), Eigen::Quaterniond::Identity(), Vector6d::Zero(), kDt);
  EXPECT_EQ(limiter.position(), p);
  limiter.update(p, Eigen::Quaterniond(NAN, 0.0, 0.0, 0.0), Vector6d::Zero(), kDt);
  EXPECT_TRUE(limiter.orientation().coeffs().allFinite());
}

TEST(GoalLimiter, BoundsAboveThePandasCartesianLimitsAreRefusedByName) {
  GoalLimiterParameters p;
  p.max_speed_m_per_s = 2.0;
  try {
    GoalLimiter limiter{p};
    FAIL() << "accepted 2 m/s";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_speed_m_per_s"), std::string::npos) << e.what();
  }
  p = GoalLimiterParameters{};
  p.max_angular_acceleration_rad_per_s2 = NAN;
  EXPECT_THROW(GoalLimiter{p}, std::invalid_argument);
  p = GoalLimiterParameters{};
  p.catch_up_speed_m_per_s = 1.6;  // above max_speed_m_per_s
  EXPECT_THROW(GoalLimiter{p}, std::invalid_argument);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
