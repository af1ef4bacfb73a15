// CartesianImpedance: Eq. (10) term by term, the damping design, the null-space projector and
// the feed-forward, on random arms (random full-rank Jacobians, random SPD mass matrices).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>

#include "avatar_telemanip/control/cartesian_impedance.h"

namespace avatar_telemanip {
namespace control {
namespace {

class RandomArm {
 public:
  explicit RandomArm(unsigned seed) : rng_(seed) {}

  CartesianImpedanceInput input() {
    CartesianImpedanceInput in;
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 7; ++c)
        in.jacobian(r, c) = u(rng_);
    Matrix7d a;
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 7; ++c)
        a(r, c) = 0.5 * u(rng_);
    in.mass = a * a.transpose() + 0.2 * Matrix7d::Identity();
    for (int j = 0; j < 7; ++j) {
      in.q_rad[j] = u(rng_);
      in.qd_rad_per_s[j] = u(rng_);
      in.nullspace_goal_rad[j] = u(rng_);
    }
    in.position_m = Eigen::Vector3d(u(rng_), u(rng_), u(rng_));
    in.orientation = Eigen::Quaterniond(
        Eigen::AngleAxisd(u(rng_) * M_PI, Eigen::Vector3d(u(rng_), u(rng_), u(rng_)).normalized()));
    in.goal_position_m = in.position_m + 0.05 * Eigen::Vector3d(u(rng_), u(rng_), u(rng_));
    in.goal_orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * u(rng_), Eigen::Vector3d::UnitZ())) *
        in.orientation;
    return in;
  }

 private:
  std::mt19937 rng_;
};

CartesianImpedanceGains gains() {
  CartesianImpedanceGains g;
  g.translational_stiffness_n_per_m = 2000.0;
  g.rotational_stiffness_nm_per_rad = 80.0;
  g.damping_ratio = 0.8;
  g.nullspace_stiffness_nm_per_rad = 5.0;
  g.nullspace_damping_ratio = 1.0;
  return g;
}

Matrix6d cartesianMass(const CartesianImpedanceInput& in) {
  return (in.jacobian * in.mass.inverse() * in.jacobian.transpose()).inverse();
}

TEST(CartesianImpedanceOrientationError, IsTheRotationVectorOfCurrentTimesGoalInverse) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Quaterniond goal(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond current = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, axis)) * goal;
  const Eigen::Vector3d e = CartesianImpedance::orientationError(current, goal);
  EXPECT_NEAR((e - 0.4 * axis).norm(), 0.0, 1e-12);
  // The shorter arc: 3.5 rad one way is 2 pi - 3.5 rad the other way.
  const Eigen::Quaterniond far = Eigen::Quaterniond(Eigen::AngleAxisd(3.5, axis)) * goal;
  const Eigen::Vector3d e_far = CartesianImpedance::orientationError(far, goal);
  EXPECT_NEAR((e_far + (2.0 * M_PI - 3.5) * axis).norm(), 0.0, 1e-12);
  // A quaternion and its negative are the same rotation.
  Eigen::Quaterniond negated = current;
  negated.coeffs() = -negated.coeffs();
  EXPECT_NEAR((CartesianImpedance::orientationError(negated, goal) - e).norm(), 0.0, 1e-12);
}

TEST(CartesianImpedance, AtTheGoalAtRestEveryTorqueIsZero) {
  RandomArm arm(1);
  CartesianImpedanceInput in = arm.input();
  in.goal_position_m = in.position_m;
  in.goal_orientation = in.orientation;
  in.qd_rad_per_s.setZero();
  in.nullspace_goal_rad = in.q_rad;
  CartesianImpedance law;
  ASSERT_TRUE(law.compute(in, gains()));
  EXPECT_LT(law.taskTorque().norm(), 1e-12);
  EXPECT_LT(law.nullspaceTorque().norm(), 1e-12);
}

TEST(CartesianImpedance, AtRestTheTaskTorqueIsJacobianTransposeOfMinusStiffnessTimesError) {
  RandomArm arm(2);
  for (int trial = 0; trial < 100; ++trial) {
    CartesianImpedanceInput in = arm.input();
    in.qd_rad_per_s.setZero();
    CartesianImpedance law;
    ASSERT_TRUE(law.compute(in, gains()));
    Vector6d e;
    e.head<3>() = in.position_m - in.goal_position_m;
    const Eigen::AngleAxisd rotation(in.orientation * in.goal_orientation.conjugate());
    e.tail<3>() = rotation.angle() * rotation.axis();
    Vector6d s;
    s << 2000.0, 2000.0, 2000.0, 80.0, 80.0, 80.0;
    const Vector7d expected = in.jacobian.transpose() * (-s.cwiseProduct(e));  // Eq. (10)
    EXPECT_LT((law.taskTorque() - expected).norm(), 1e-9 * (1.0 + expected.norm()));
    EXPECT_LT((law.poseError() - e).norm(), 1e-12);
  }
}

TEST(CartesianImpedance, TheStiffnessActsOnTheErrorSaturatedAtItsLimits) {
  // A goal 1 m and 1 rad away, the limits 5 cm and 0.3 rad: the spring force is the stiffness
  // times the limit along the error; poseError() reports the whole error.
  RandomArm arm(5);
  for (int trial = 0; trial < 50; ++trial) {
    CartesianImpedanceInput in = arm.input();
    in.qd_rad_per_s.setZero();
    const Eigen::Vector3d direction = (in.goal_position_m - in.position_m).normalized();
    in.goal_position_m = in.position_m + 1.0 * direction;
    in.goal_orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX())) * in.orientation;
    CartesianImpedance law;
    law.setErrorLimits(0.05, 0.3);
    ASSERT_TRUE(law.compute(in, gains()));
    EXPECT_TRUE(law.errorSaturated());
    EXPECT_NEAR(law.poseError().head<3>().norm(), 1.0, 1e-12);
    EXPECT_NEAR(law.wrench().head<3>().norm(), 2000.0 * 0.05, 1e-9);
    EXPECT_NEAR(law.wrench().tail<3>().norm(), 80.0 * 0.3, 1e-9);
    EXPECT_NEAR(law.wrench().head<3>().normalized().dot(direction), 1.0, 1e-12);
    // Within the limits nothing changes.
    CartesianImpedance unlimited;
    in.goal_position_m = in.position_m + 0.04 * direction;
    in.goal_orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())) * in.orientation;
    ASSERT_TRUE(law.compute(in, gains()));
    ASSERT_TRUE(unlimited.compute(in, gains()));
    EXPECT_FALSE(law.errorSaturated());
    EXPECT_EQ(law.taskTorque(), unlimited.taskTorque());
  }
  CartesianImpedance law;
  EXPECT_THROW(law.setErrorLimits(0.0, 0.3), std::invalid_argument);
  EXPECT_THROW(law.setErrorLimits(0.05, NAN), std::invalid_argument);
}

TEST(CartesianImpedance, DampingIsTheRatioTimesCriticalDampingOfTheMassEachAxisMoves) {
  RandomArm arm(3);
  CartesianImpedanceInput in = arm.input();
  CartesianImpedance law(0.0);
  ASSERT_TRUE(law.compute(in, gains()));
  const Matrix6d lambda = cartesianMass(in);
  EXPECT_LT((law.cartesianMass() - lambda).norm(), 1e-9 * lambda.norm());
  const Matrix6d lambda_inverse = lambda.inverse();
  for (int i = 0; i < 6; ++i) {
    const double k = i < 3 ? 2000.0 : 80.0;
    const double axis_mass = 1.0 / lambda_inverse(i, i);  // <= Lambda_ii
    EXPECT_LE(axis_mass, lambda(i, i) * (1.0 + 1e-12));
    EXPECT_NEAR(law.damping()[i], 2.0 * 0.8 * std::sqrt(k * axis_mass), 1e-9);
  }
  // The damping force opposes the hand's velocity: with no error it is -D J qd.
  in.goal_position_m = in.position_m;
  in.goal_orientation = in.orientation;
  ASSERT_TRUE(law.compute(in, gains()));
  const Vector6d twist = in.jacobian * in.qd_rad_per_s;
  EXPECT_LT((law.wrench() + law.damping().cwiseProduct(twist)).norm(), 1e-9);
}

TEST(CartesianImpedance, TheNullSpaceTorqueDoesNotAccelerateTheHand) {
  RandomArm arm(4);
  for (int trial = 0; trial < 100; ++trial) {
    CartesianImpedanceInput in = arm.input();
    CartesianImpedance law(0.0);
    ASSERT_TRUE(law.compute(in, gains()));
    const Vector6d hand_acceleration = in.jacobian * in.mass.ldlt().solve(law.nullspaceTorque());
    EXPECT_LT(hand_acceleration.norm(), 1e-9 * (1.0 + law.nullspaceTorque().norm()));
    EXPECT_GT(law.nullspaceTorque().norm(), 1e-3);  // the posture term is there
  }
}

// With the goal's twist equal to the hand's and the goal's acceleration fed forward, the hand
// accelerates exactly as the goal: J M^-1 tau_task + Jdot qd = a_goal.
TEST(CartesianImpedance, FeedForwardGivesTheHandTheGoalsAcceleration) {
  RandomArm arm(5);
  CartesianImpedanceInput in = arm.input();
  in.goal_position_m = in.position_m;
  in.goal_orientation = in.orientation;
  in.goal_twist = in.jacobian * in.qd_rad_per_s;
  in.goal_acceleration << 1.0, -2.0, 0.5, 3.0, -1.0, 0.2;
  in.hand_bias_acceleration << 0.3, 0.1, -0.2, 0.05, 0.4, -0.6;
  CartesianImpedance law(0.0);
  ASSERT_TRUE(law.compute(in, gains()));
  const Vector6d hand_acceleration =
      in.jacobian * in.mass.ldlt().solve(law.taskTorque()) + in.hand_bias_acceleration;
  EXPECT_LT((hand_acceleration - in.goal_acceleration).norm(), 1e-9);
}

TEST(CartesianImpedance, ANonFiniteInputGivesFalseAndZeroTorques) {
  RandomArm arm(6);
  CartesianImpedanceInput in = arm.input();
  in.jacobian(2, 3) = std::numeric_limits<double>::quiet_NaN();
  CartesianImpedance law;
  EXPECT_FALSE(law.compute(in, gains()));
  EXPECT_TRUE(law.taskTorque().isZero());
  EXPECT_TRUE(law.nullspaceTorque().isZero());
  in = arm.input();
  in.goal_acceleration[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(law.compute(in, gains()));
  in = arm.input();
  in.mass = -Matrix7d::Identity();  // not positive definite
  EXPECT_FALSE(law.compute(in, gains()));
}

TEST(CartesianImpedance, ASingularJacobianStillGivesFiniteTorques) {
  RandomArm arm(7);
  CartesianImpedanceInput in = arm.input();
  in.jacobian.row(5) = in.jacobian.row(4);  // rank 5
  CartesianImpedance law(1e-6);
  ASSERT_TRUE(law.compute(in, gains()));
  EXPECT_TRUE(law.taskTorque().allFinite());
  EXPECT_TRUE(law.nullspaceTorque().allFinite());
}

TEST(CartesianImpedance, ANegativeRegularisationIsRefused) {
  EXPECT_THROW(CartesianImpedance(-1.0), std::invalid_argument);
  EXPECT_THROW(CartesianImpedance(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
