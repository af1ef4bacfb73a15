// Limit avoidance, Eq. (5)-(7), at and around the thresholds.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "allocation_counter.h"
#include "avatar_telemanip/control/limit_avoidance.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The Panda's limits (shared/reference/panda.yaml).
const Vector7d kLower =
    (Vector7d() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
const Vector7d kUpper =
    (Vector7d() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
const Vector7d kMaxVelocity =
    (Vector7d() << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61).finished();

Vector7d middle() {
  return 0.5 * (kLower + kUpper);
}

LimitAvoidanceOutput computeAt(const LimitAvoidance& la, const Vector7d& q, const Vector7d& qd) {
  LimitAvoidanceOutput out;
  EXPECT_TRUE(la.compute(q, qd, out));
  return out;
}

TEST(LimitAvoidance, NoTorqueAndFullAlphaAwayFromLimits) {
  const LimitAvoidance la(LimitAvoidanceParams(), kLower, kUpper, kMaxVelocity);
  const LimitAvoidanceOutput out = computeAt(la, middle(), Vector7d::Constant(0.5));
  EXPECT_EQ(out.torque_nm, Vector7d::Zero());
  EXPECT_EQ(out.alpha, Vector7d::Ones());
  EXPECT_NEAR(out.position_distance_rad[0], 2.8973, 1e-12);
  EXPECT_NEAR(out.velocity_distance_rad_per_s[0], 2.175 - 0.5, 1e-12);
}

TEST(LimitAvoidance, PositionTermIsZeroBeyondAndContinuousAtTheThreshold) {
  const LimitAvoidanceParams p;
  const LimitAvoidance la(p, kLower, kUpper, kMaxVelocity);
  const double t_p = p.position_threshold_rad;
  for (int joint = 0; joint < 7; ++joint) {
    for (const bool lower : {true, false}) {
      auto torqueAt = [&](double distance) {
        Vector7d q = middle();
        q[joint] = lower ? kLower[joint] + distance : kUpper[joint] - distance;
        return computeAt(la, q, Vector7d::Zero()).torque_nm[joint];
      };
      EXPECT_EQ(torqueAt(t_p + 1e-9), 0.0);
      EXPECT_NEAR(torqueAt(t_p), 0.0, 1e-12);  // up to the rounding of q - limit
      // Continuity: just inside, the torque is gamma (1/d - 1/t) ~ gamma eps / t^2.
      const double eps = 1e-6;
      EXPECT_NEAR(std::abs(torqueAt(t_p - eps)), p.position_gain[joint] * eps / (t_p * t_p),
                  1e-3 * p.position_gain[joint] * eps / (t_p * t_p));
      // Sign: pushes away from the nearer limit.
      const double at_half = torqueAt(0.5 * t_p);
      EXPECT_NEAR(std::abs(at_half), p.position_gain[joint] / t_p, 1e-9);  // gamma (2/t - 1/t)
      EXPECT_EQ(at_half > 0.0, lower) << "joint " << joint + 1;
    }
  }
}

TEST(LimitAvoidance, PositionTermGrowsHyperbolicallyAndClampsAtAndBeyondTheLimit) {
  LimitAvoidanceParams p;
  p.max_torque_nm = 8.0;
  const LimitAvoidance la(p, kLower, kUpper, kMaxVelocity);
  auto torqueNearLower = [&](double distance) {
    Vector7d q = middle();
    q[1] = kLower[1] + distance;
    return computeAt(la, q, Vector7d::Zero()).torque_nm[1];
  };
  const double gamma = p.position_gain[1];
  const double t_p = p.position_threshold_rad;
  EXPECT_NEAR(torqueNearLower(3.0 * kDeg), gamma * (1.0 / (3.0 * kDeg) - 1.0 / t_p), 1e-9);
  EXPECT_GT(torqueNearLower(2.0 * kDeg), torqueNearLower(3.0 * kDeg));
  EXPECT_EQ(torqueNearLower(0.5 * kDeg), 8.0);  // 0.5 (114.6 - 5.7) = 54 Nm -> clamp
  EXPECT_EQ(torqueNearLower(0.0), 8.0);         // at the limit: the clamp, not inf
  EXPECT_EQ(torqueNearLower(-0.1), 8.0);        // beyond it: still pushes back
  EXPECT_EQ(torqueNearLower(1e-300), 8.0);
}

TEST(LimitAvoidance, VelocityTermOpposesMotionOnlyWithinItsThreshold) {
  const LimitAvoidanceParams p;
  const LimitAvoidance la(p, kLower, kUpper, kMaxVelocity);
  const double t_v = p.velocity_threshold_rad_per_s;
  auto torqueAtSpeed = [&](int joint, double qd) {
    Vector7d v = Vector7d::Zero();
    v[joint] = qd;
    return computeAt(la, middle(), v).torque_nm[joint];
  };
  for (int joint = 0; joint < 7; ++joint) {
    const double v_max = kMaxVelocity[joint];
    EXPECT_EQ(torqueAtSpeed(joint, v_max - t_v - 1e-9), 0.0);
    EXPECT_EQ(torqueAtSpeed(joint, -(v_max - t_v)), 0.0);
    EXPECT_NEAR(torqueAtSpeed(joint, v_max - 0.5 * t_v), -p.velocity_gain[joint] / t_v, 1e-9);
    EXPECT_NEAR(torqueAtSpeed(joint, -(v_max - 0.5 * t_v)), p.velocity_gain[joint] / t_v, 1e-9);
    EXPECT_EQ(torqueAtSpeed(joint, v_max + 1.0), -p.max_torque_nm);
    EXPECT_EQ(torqueAtSpeed(joint, -v_max), p.max_torque_nm);
  }
}

TEST(LimitAvoidance, AlphaIsOneAtTheThresholdZeroExactlyHalfwayAndLinearBetween) {
  LimitAvoidanceParams p;
  // Limits at 0 and 2 make the distances exact binary fractions of t_p.
  const Vector7d lower = Vector7d::Zero();
  const Vector7d upper = Vector7d::Constant(2.0);
  const LimitAvoidance la(p, lower, upper, kMaxVelocity);
  const double t_p = p.position_threshold_rad;
  auto alphaAt = [&](double q) {
    return computeAt(la, Vector7d::Constant(q), Vector7d::Zero()).alpha[0];
  };
  EXPECT_EQ(alphaAt(0.5 * t_p), 0.0);  // exactly halfway
  EXPECT_EQ(alphaAt(0.25 * t_p), 0.0);
  EXPECT_EQ(alphaAt(0.0), 0.0);
  EXPECT_EQ(alphaAt(-0.1), 0.0);
  EXPECT_EQ(alphaAt(t_p), 1.0);
  EXPECT_EQ(alphaAt(2.0 * t_p), 1.0);
  EXPECT_NEAR(alphaAt(0.75 * t_p), 0.5, 1e-12);
  EXPECT_NEAR(alphaAt(0.6 * t_p), 0.2, 1e-12);
  EXPECT_NEAR(computeAt(la, Vector7d::Constant(2.0 - 0.6 * t_p), Vector7d::Zero()).alpha[3], 0.2,
              1e-12);
  // Velocity: halfway into the velocity zone alpha is 0, at its threshold 1.
  const double t_v = p.velocity_threshold_rad_per_s;
  auto alphaAtSpeed = [&](double qd) {
    return computeAt(la, Vector7d::Constant(1.0), Vector7d::Constant(qd)).alpha[0];
  };
  EXPECT_NEAR(alphaAtSpeed(kMaxVelocity[0] - 0.5 * t_v), 0.0, 1e-12);
  EXPECT_NEAR(alphaAtSpeed(-(kMaxVelocity[0] - 0.75 * t_v)), 0.5, 1e-12);
  EXPECT_EQ(alphaAtSpeed(kMaxVelocity[0] - t_v - 1e-6), 1.0);
  // The smaller of the two distances decides.
  LimitAvoidanceOutput out = computeAt(la, Vector7d::Constant(0.75 * t_p),
                                       Vector7d::Constant(kMaxVelocity[0] - 0.6 * t_v));
  EXPECT_NEAR(out.alpha[0], 0.2, 1e-12);
}

TEST(LimitAvoidance, PositionAndVelocityTermsAddAndTheSumIsClamped) {
  const LimitAvoidanceParams p;
  const LimitAvoidance la(p, kLower, kUpper, kMaxVelocity);
  const double t_p = p.position_threshold_rad;
  const double t_v = p.velocity_threshold_rad_per_s;
  Vector7d q = middle();
  q[0] = kLower[0] + 0.5 * t_p;
  Vector7d qd = Vector7d::Zero();
  qd[0] = -(kMaxVelocity[0] - 0.5 * t_v);  // moving toward the lower limit, fast
  const LimitAvoidanceOutput out = computeAt(la, q, qd);
  EXPECT_NEAR(out.torque_nm[0], p.position_gain[0] / t_p + p.velocity_gain[0] / t_v, 1e-9);
  q[0] = kLower[0] + 0.01 * kDeg;
  EXPECT_EQ(computeAt(la, q, qd).torque_nm[0], p.max_torque_nm);
}

// The velocity share weighs the velocity part (for a predicted arm that is not moving with the
// prediction): 0 leaves the position part alone, 1 is Eq. (5)-(7), between scales the torque
// and moves the velocity distance toward the threshold in Eq. (7).
TEST(LimitAvoidance, VelocityShareWeighsOnlyTheVelocityPart) {
  const LimitAvoidanceParams p;
  const LimitAvoidance la(p, kLower, kUpper, kMaxVelocity);
  Vector7d q = middle();
  q[1] = kUpper[1] - 0.5 * p.position_threshold_rad;  // joint 2 halfway into its position zone
  Vector7d qd = Vector7d::Zero();
  qd[0] = kMaxVelocity[0] - 0.25 * p.velocity_threshold_rad_per_s;  // joint 1 deep in its zone
  LimitAvoidanceOutput full, none, half;
  ASSERT_TRUE(la.compute(q, qd, full, 1.0));
  ASSERT_TRUE(la.compute(q, qd, none, 0.0));
  ASSERT_TRUE(la.compute(q, qd, half, 0.5));
  LimitAvoidanceOutput plain;
  ASSERT_TRUE(la.compute(q, qd, plain));
  EXPECT_EQ(plain.torque_nm, full.torque_nm);  // the default share is 1
  EXPECT_LT(full.torque_nm[0], -0.1);          // the velocity part opposes joint 1's motion
  EXPECT_EQ(full.alpha[0], 0.0);               // a quarter of t_v left: alpha 2 * 0.25 - 1 < 0
  EXPECT_EQ(none.torque_nm[0], 0.0);
  EXPECT_EQ(none.alpha[0], 1.0);
  EXPECT_NEAR(half.torque_nm[0], 0.5 * full.torque_nm[0], 1e-12);
  EXPECT_NEAR(half.alpha[0], 2.0 * (0.5 * 0.25 + 0.5) - 1.0, 1e-12);  // d_v/t_v weighed: 0.625
  // The position part is untouched by the share.
  for (const LimitAvoidanceOutput* o : {&full, &none, &half}) {
    EXPECT_EQ(o->torque_nm[1], full.torque_nm[1]);
    EXPECT_EQ(o->alpha[1], 0.0);
  }
  EXPECT_LT(full.torque_nm[1], 0.0);  // away from the upper limit
  // Out-of-range and non-finite shares: clamped, non-finite counts as the full part.
  LimitAvoidanceOutput over, nan_share;
  ASSERT_TRUE(la.compute(q, qd, over, 3.0));
  ASSERT_TRUE(la.compute(q, qd, nan_share, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(over.torque_nm, full.torque_nm);
  EXPECT_EQ(nan_share.torque_nm, full.torque_nm);
}

TEST(LimitAvoidance, NonFiniteInputGivesZeroTorqueAndZeroAlpha) {
  const LimitAvoidance la(LimitAvoidanceParams(), kLower, kUpper, kMaxVelocity);
  Vector7d q = middle();
  q[2] = std::numeric_limits<double>::quiet_NaN();
  LimitAvoidanceOutput out;
  out.torque_nm.setConstant(5.0);
  EXPECT_FALSE(la.compute(q, Vector7d::Zero(), out));
  EXPECT_EQ(out.torque_nm, Vector7d::Zero());
  EXPECT_EQ(out.alpha, Vector7d::Zero());
  Vector7d qd = Vector7d::Zero();
  qd[6] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(la.compute(middle(), qd, out));
  EXPECT_TRUE(out.torque_nm.allFinite());
}

TEST(LimitAvoidance, InvalidParametersAndLimitsThrowNamingThem) {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  LimitAvoidanceParams p;
  p.position_gain[4] = -1.0;
  EXPECT_NE(message([&] { p.validate(); }).find("position_gain[4]"), std::string::npos);
  p = LimitAvoidanceParams();
  p.velocity_threshold_rad_per_s = 0.0;
  EXPECT_NE(message([&] { p.validate(); }).find("velocity_threshold_rad_per_s"), std::string::npos);
  p = LimitAvoidanceParams();
  p.max_torque_nm = std::numeric_limits<double>::infinity();
  EXPECT_NE(message([&] { p.validate(); }).find("max_torque_nm"), std::string::npos);
  Vector7d upper = kUpper;
  upper[3] = kLower[3] + 0.3;  // narrower than 2 t_p
  EXPECT_NE(message([&] {
              LimitAvoidance(LimitAvoidanceParams(), kLower, upper, kMaxVelocity);
            }).find("joint 4"),
            std::string::npos);
  Vector7d slow = kMaxVelocity;
  slow[5] = 0.5;  // below t_v
  EXPECT_NE(message([&] {
              LimitAvoidance(LimitAvoidanceParams(), kLower, kUpper, slow);
            }).find("joint 6"),
            std::string::npos);
  EXPECT_EQ(message([] { LimitAvoidanceParams().validate(); }), "");
}

TEST(LimitAvoidance, ComputeAllocatesNothing) {
  const LimitAvoidance la(LimitAvoidanceParams(), kLower, kUpper, kMaxVelocity);
  LimitAvoidanceOutput out;
  test::AllocationCounter counter;
  double sum = 0.0;
  for (int n = 0; n < 1000; ++n) {
    la.compute(kLower + Vector7d::Constant(0.001 * n), Vector7d::Constant(-0.002 * n), out);
    sum += out.torque_nm.sum();
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(sum, 0.0);  // near the lower limits: torques push up
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
