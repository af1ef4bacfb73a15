// InverseKinematics and the ChainKinematics it runs on, checked against ArmModel's Simbody
// realization of the same URDF.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/chain_kinematics.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"
#include "avatar_telemanip/plant/urdf_chain.h"
#include "test_arm_model_urdfs.h"

namespace avatar_telemanip {
namespace plant {
namespace {

struct Arm {
  std::string urdf, base, tip;
};

Arm generatedPanda() {
  return {test::readFile(std::string(AVATAR_TELEMANIP_URDF_DIR) + "/panda_arm.urdf"), "link0",
          "hand"};
}
Arm testPanda() {
  return {test::pandaUrdf(), "panda_link0", "panda_hand"};
}
Arm oddChain() {
  return {test::oddChainUrdf(), "base", "tcp"};
}

double rotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond q(a.transpose() * b);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

Eigen::VectorXd randomConfiguration(const ArmModel& model,
                                    std::mt19937_64& rng,
                                    double margin = 0.0) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = std::isfinite(model.lowerLimits()(i)) ? model.lowerLimits()(i) : -M_PI;
    const double hi = std::isfinite(model.upperLimits()(i)) ? model.upperLimits()(i) : M_PI;
    const double m = margin * (hi - lo);
    q(i) = std::uniform_real_distribution<double>(lo + m, hi - m)(rng);
  }
  return q;
}

bool withinLimits(const ArmModel& model, const Eigen::VectorXd& q) {
  return (q.array() >= model.lowerLimits().array()).all() &&
         (q.array() <= model.upperLimits().array()).all();
}

// Pose error of q for goal, from the Simbody model (independent of the IK's own kinematics).
void simbodyError(ArmModel& model,
                  const Eigen::VectorXd& q,
                  const Eigen::Isometry3d& goal,
                  double& position_m,
                  double& rotation_rad) {
  EXPECT_EQ(model.setState(q, Eigen::VectorXd::Zero(model.dof())), StateStatus::kOk);
  const Eigen::Isometry3d pose = model.tipPose();
  position_m = (pose.translation() - goal.translation()).norm();
  rotation_rad = rotationAngle(pose.linear(), goal.linear());
}

// ---------------------------------------------------------------- ChainKinematics vs Simbody

void expectChainKinematicsEqualsSimbody(const Arm& arm) {
  ArmModel model(arm.urdf, arm.base, arm.tip);
  ChainKinematics kinematics(model.chain());
  const int n = model.dof();
  Eigen::MatrixXd j_simbody(6, n), j_fast(6, n);
  std::mt19937_64 rng(11);
  double worst_position = 0, worst_rotation = 0, worst_jacobian = 0;
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd q = randomConfiguration(model, rng);
    ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(n)), StateStatus::kOk);
    kinematics.update(q);
    const Eigen::Isometry3d a = model.tipPose();
    const Eigen::Isometry3d& b = kinematics.tipPose();
    worst_position = std::max(worst_position, (a.translation() - b.translation()).norm());
    worst_rotation = std::max(worst_rotation, rotationAngle(a.linear(), b.linear()));
    model.zeroJacobian(j_simbody);
    kinematics.zeroJacobian(j_fast);
    worst_jacobian = std::max(worst_jacobian, (j_simbody - j_fast).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_position, 1e-12);
  EXPECT_LT(worst_rotation, 1e-12);
  EXPECT_LT(worst_jacobian, 1e-12);
}

TEST(ChainKinematics, EqualsSimbodyFkAndJacobianTo1e12OnGeneratedPanda) {
  const Arm arm = generatedPanda();
  ASSERT_FALSE(arm.urdf.empty()) << "missing generated panda_arm.urdf";
  expectChainKinematicsEqualsSimbody(arm);
}

TEST(ChainKinematics, EqualsSimbodyFkAndJacobianTo1e12OnPrismaticTiltedChain) {
  expectChainKinematicsEqualsSimbody(oddChain());
}

// ---------------------------------------------------------------- warm start at 1 kHz

// Smooth random trajectory inside the limits: per joint a centre and three sines.
struct Trajectory {
  Eigen::VectorXd centre;
  Eigen::MatrixXd amplitude, frequency_hz, phase;  // dof x 3
  Eigen::VectorXd at(double t) const {
    Eigen::VectorXd q = centre;
    for (int i = 0; i < q.size(); ++i)
      for (int k = 0; k < 3; ++k)
        q(i) += amplitude(i, k) * std::sin(2 * M_PI * frequency_hz(i, k) * t + phase(i, k));
    return q;
  }
};

Trajectory randomTrajectory(const ArmModel& model, std::mt19937_64& rng) {
  const int n = model.dof();
  Trajectory tr{randomConfiguration(model, rng, 0.25), Eigen::MatrixXd(n, 3), Eigen::MatrixXd(n, 3),
                Eigen::MatrixXd(n, 3)};
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double lo = std::isfinite(model.lowerLimits()(i)) ? model.lowerLimits()(i) : -M_PI;
    const double hi = std::isfinite(model.upperLimits()(i)) ? model.upperLimits()(i) : M_PI;
    // The three amplitudes add up to at most the distance to the nearer limit.
    const double room = std::min(tr.centre(i) - lo, hi - tr.centre(i));
    for (int k = 0; k < 3; ++k) {
      tr.amplitude(i, k) = room / 3.0 * unit(rng);
      tr.frequency_hz(i, k) = 0.05 + 0.45 * unit(rng);  // joint speeds up to about 1 rad/s
      tr.phase(i, k) = 2 * M_PI * unit(rng);
    }
  }
  return tr;
}

void expectWarmStartAlwaysConverges(const Arm& arm, int trajectories, double duration_s) {
  ArmModel model(arm.urdf, arm.base, arm.tip);
  ArmModel checker(arm.urdf, arm.base, arm.tip);
  InverseKinematics ik(model);
  std::mt19937_64 rng(21);
  int samples = 0, converged = 0, total_iterations = 0, max_iterations = 0;
  double worst_position = 0, worst_rotation = 0;
  Eigen::VectorXd solution(model.dof());
  for (int t = 0; t < trajectories; ++t) {
    const Trajectory tr = randomTrajectory(model, rng);
    Eigen::VectorXd seed = tr.at(0.0);
    for (double time = 0.0; time < duration_s; time += 0.001) {
      const Eigen::VectorXd q = tr.at(time);
      ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(model.dof())), StateStatus::kOk);
      const Eigen::Isometry3d goal = model.tipPose();
      const IkResult result = ik.solve(goal, seed, solution);
      ++samples;
      converged += result.converged ? 1 : 0;
      total_iterations += result.iterations;
      max_iterations = std::max(max_iterations, result.iterations);
      ASSERT_TRUE(withinLimits(model, solution));
      double position_m = 0, rotation_rad = 0;
      simbodyError(checker, solution, goal, position_m, rotation_rad);
      worst_position = std::max(worst_position, position_m);
      worst_rotation = std::max(worst_rotation, rotation_rad);
      seed = solution;
    }
  }
  std::printf(
      "warm IK at 1 kHz: %d / %d converged, %.2f iterations on average (max %d), worst "
      "%.2e m / %.2e rad\n",
      converged, samples, double(total_iterations) / samples, max_iterations, worst_position,
      worst_rotation);
  EXPECT_EQ(converged, samples);
  // The IK checks its tolerance on ChainKinematics, which equals Simbody to 1e-12.
  EXPECT_LE(worst_position, 1e-6 + 1e-12);
  EXPECT_LE(worst_rotation, 1e-6 + 1e-12);
}

TEST(InverseKinematicsWarm, SmoothTrajectoriesAt1kHzConvergeEverySampleOnGeneratedPanda) {
  const Arm arm = generatedPanda();
  ASSERT_FALSE(arm.urdf.empty()) << "missing generated panda_arm.urdf";
  expectWarmStartAlwaysConverges(arm, 10, 2.0);
}

TEST(InverseKinematicsWarm, SmoothTrajectoriesAt1kHzConvergeEverySampleOnTestPanda) {
  expectWarmStartAlwaysConverges(testPanda(), 5, 2.0);
}

TEST(InverseKinematicsWarm, SmoothTrajectoriesAt1kHzConvergeEverySampleOnPrismaticChain) {
  expectWarmStartAlwaysConverges(oddChain(), 5, 2.0);
}

// ---------------------------------------------------------------- cold start

TEST(InverseKinematicsCold, AtLeast99Point7PercentOfRandomReachablePosesSolved) {
  Arm arm = generatedPanda();
  if (arm.urdf.empty())
    arm = testPanda();
  ArmModel model(arm.urdf, arm.base, arm.tip);
  ArmModel checker(arm.urdf, arm.base, arm.tip);
  InverseKinematics ik(model);
  std::mt19937_64 rng(31);
  constexpr int kPoses = 10000;
  int solved = 0;
  long iterations = 0, restarts = 0;
  double worst_position = 0, worst_rotation = 0;
  Eigen::VectorXd solution(model.dof());
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kPoses; ++k) {
    const Eigen::VectorXd q = randomConfiguration(model, rng);
    ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(model.dof())), StateStatus::kOk);
    const Eigen::Isometry3d goal = model.tipPose();
    const IkResult result = ik.solveCold(goal, 1000 + k, solution);
    iterations += result.iterations;
    restarts += result.restarts;
    ASSERT_TRUE(withinLimits(model, solution));
    if (!result.converged)
      continue;
    ++solved;
    double position_m = 0, rotation_rad = 0;
    simbodyError(checker, solution, goal, position_m, rotation_rad);
    worst_position = std::max(worst_position, position_m);
    worst_rotation = std::max(worst_rotation, rotation_rad);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double rate = double(solved) / kPoses;
  std::printf(
      "cold IK: %d / %d solved (%.2f %%), mean %.3f ms per pose, %.1f iterations and %.2f "
      "restarts on average, worst %.2e m / %.2e rad\n",
      solved, kPoses, 100.0 * rate, 1e3 * seconds / kPoses, double(iterations) / kPoses,
      double(restarts) / kPoses, worst_position, worst_rotation);
  EXPECT_GE(rate, 0.997);
  EXPECT_LE(worst_position, 1e-6 + 1e-12);
  EXPECT_LE(worst_rotation, 1e-6 + 1e-12);
}

TEST(InverseKinematicsCold, SameSeedGivesTheSameSolutionAndOtherSeedsAnotherBranch) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  InverseKinematics ik(model);
  std::mt19937_64 rng(41);
  const Eigen::VectorXd q = randomConfiguration(model, rng, 0.1);
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  const Eigen::Isometry3d goal = model.tipPose();
  Eigen::VectorXd a(7), b(7), c(7);
  ASSERT_TRUE(ik.solveCold(goal, 7, a).converged);
  ASSERT_TRUE(ik.solveCold(goal, 7, b).converged);
  EXPECT_EQ(a, b);
  // A 7-dof arm has a self-motion: some other seed finds a different joint solution.
  double largest_difference = 0.0;
  for (std::uint64_t seed = 100; seed < 110; ++seed) {
    ASSERT_TRUE(ik.solveCold(goal, seed, c).converged);
    largest_difference = std::max(largest_difference, (c - a).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest_difference, 1e-3);
}

TEST(InverseKinematicsCold, SingularityCheckRejectsSolutionsBelowTheThreshold) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  InverseKinematics ik(model);
  // Joint 4 at its upper limit -0.0698 rad nearly stretches the elbow: close to a singularity.
  Eigen::VectorXd q(7);
  q << 0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0;
  const double sigma_stretched = ik.minSingularValue(q);
  q << 0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8;
  const double sigma_regular = ik.minSingularValue(q);
  EXPECT_LT(sigma_stretched, 0.05);
  EXPECT_GT(sigma_regular, 0.15);
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  const Eigen::Isometry3d goal = model.tipPose();

  IkOptions options;
  options.min_singular_value = 0.1;
  ik.setOptions(options);
  Eigen::VectorXd solution(7);
  int accepted = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    if (!ik.solveCold(goal, seed, solution).converged)
      continue;
    ++accepted;
    EXPECT_GE(ik.minSingularValue(solution), 0.1);
  }
  EXPECT_EQ(accepted, 20);

  options.min_singular_value = 10.0;  // no configuration of the Panda is that far from singular
  options.max_restarts = 20;
  ik.setOptions(options);
  const IkResult refused = ik.solveCold(goal, 3, solution);
  EXPECT_FALSE(refused.converged);
  EXPECT_EQ(refused.restarts, 20);
  EXPECT_TRUE(withinLimits(model, solution));
}

// ---------------------------------------------------------------- limits and bad input

TEST(InverseKinematicsLimits, GoalBeyondJointLimitGivesBestSolutionWithinLimits) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  InverseKinematics ik(model);
  // A pose reached with joint 4 at 0 rad, beyond its upper limit of -0.0698 rad.
  Eigen::VectorXd q(7);
  q << 0.0, 0.3, 0.0, 0.0, 0.0, 1.0, 0.0;
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7), false), StateStatus::kOk);
  const Eigen::Isometry3d goal = model.tipPose();
  Eigen::VectorXd seed(7), solution(7);
  seed << 0.0, 0.3, 0.0, -0.3, 0.0, 1.0, 0.0;
  const IkResult result = ik.solve(goal, seed, solution);
  EXPECT_TRUE(withinLimits(model, solution));
  // Still close: the arm reaches as far as the joint allows.
  EXPECT_LT(result.position_error_m, 0.02);
}

TEST(InverseKinematicsBadInput, NanGoalOrSeedIsRefusedWithJointsWithinLimits) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  InverseKinematics ik(model);
  Eigen::VectorXd seed(7), solution(7);
  seed << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.7;
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() << std::nan(""), 0.0, 0.5;
  IkResult result = ik.solve(goal, seed, solution);
  EXPECT_FALSE(result.converged);
  EXPECT_TRUE(solution.allFinite());
  EXPECT_EQ(solution, seed);
  result = ik.solveCold(goal, 1, solution);
  EXPECT_FALSE(result.converged);
  EXPECT_TRUE(solution.allFinite());
  EXPECT_TRUE(withinLimits(model, solution));

  goal.translation() << 0.4, 0.0, 0.5;
  seed(2) = std::numeric_limits<double>::infinity();
  result = ik.solve(goal, seed, solution);
  EXPECT_FALSE(result.converged);
  EXPECT_TRUE(solution.allFinite());
  EXPECT_TRUE(withinLimits(model, solution));
  EXPECT_THROW(ik.solve(goal, Eigen::VectorXd::Zero(6), solution), std::invalid_argument);
}

TEST(InverseKinematicsBadInput, InvalidOptionsAreRefusedNamingTheParameter) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  IkOptions options;
  options.position_tolerance_m = 0.0;
  try {
    InverseKinematics ik(model, options);
    FAIL() << "accepted a zero tolerance";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("position_tolerance_m"), std::string::npos);
  }
  options = IkOptions();
  options.max_iterations = 0;
  InverseKinematics ik(model);
  try {
    ik.setOptions(options);
    FAIL() << "accepted zero iterations";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos);
  }
  EXPECT_EQ(ik.options().max_iterations, IkOptions().max_iterations);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
