// Workspace analysis (paper section 5.1, Table 1): the committed pose set, the committed
// optimised mount preset, reachability, the mount search, and the station-file rewrite.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/SVD>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/workspace_analysis.h"

namespace at = avatar_telemanip::plant;

namespace {

const std::string kSourceDir = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdfDir = AVATAR_TELEMANIP_URDF_DIR;
const std::string kPosesCsv = kSourceDir + "/config/workspace/left_hand_poses.csv";
const std::string kStationYaml = kSourceDir + "/config/stations/operator.yaml";

std::string readFile(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

const at::ArmModel& operatorLeftArm() {
  static const at::ArmModel arm(readFile(kUrdfDir + "/operator.urdf"), "operator/left/link0",
                                "operator/left/hand");
  return arm;
}

Eigen::VectorXd randomWithinLimits(const at::ArmModel& arm, std::mt19937& rng, double inset) {
  Eigen::VectorXd q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) {
    const double lo = arm.lowerLimits()[i];
    const double hi = arm.upperLimits()[i];
    q[i] =
        std::uniform_real_distribution<double>(lo + inset * (hi - lo), hi - inset * (hi - lo))(rng);
  }
  return q;
}

// The exact counts of the committed presets, shared by the tests that assert on them.
struct CommittedCounts {
  int poses = 0;
  int initial_reached = 0;
  int optimised_reached = 0;
};

const CommittedCounts& committedCounts() {
  static const CommittedCounts counts = [] {
    CommittedCounts c;
    const auto poses = at::loadPosesCsv(kPosesCsv);
    at::WorkspaceAnalysisOptions options;  // the tool's reachability test
    options.threads = 2;
    at::WorkspaceAnalysis analysis(operatorLeftArm(), options);
    c.poses = static_cast<int>(poses.size());
    c.initial_reached =
        analysis.evaluate(at::readMountPreset(kStationYaml, "initial", "left"), poses)
            .reachedCount();
    c.optimised_reached =
        analysis.evaluate(at::readMountPreset(kStationYaml, "optimised", "left"), poses)
            .reachedCount();
    return c;
  }();
  return counts;
}

}  // namespace

TEST(WorkspacePoseSet, CommittedSetHoldsAtLeast2959PosesMostlyInFrontOfTheOperator) {
  const auto poses = at::loadPosesCsv(kPosesCsv);
  ASSERT_GE(poses.size(), 2959u);
  int in_front = 0;
  int extended = 0;
  const Eigen::Vector3d left_shoulder(0.0, 0.19, 0.0);
  for (const auto& pose : poses) {
    if (pose.translation().x() > 0.15)
      ++in_front;
    const double reach_m = (pose.translation() - left_shoulder).norm();
    if (reach_m > 0.60)
      ++extended;                     // arm (0.30 + 0.27 + 0.08 m) nearly straight
    EXPECT_LE(reach_m, 0.65 + 1e-6);  // no longer than the arm
  }
  EXPECT_GT(in_front, 0.8 * poses.size());
  EXPECT_GT(extended, 0.05 * poses.size());
  EXPECT_LT(extended, 0.5 * poses.size());
}

TEST(WorkspacePresets, CommittedOptimisedPresetReachesAtLeast96Point3Percent) {
  const CommittedCounts& c = committedCounts();
  EXPECT_GE(100.0 * c.optimised_reached / c.poses, 96.3)
      << c.optimised_reached << " of " << c.poses;
}

TEST(WorkspacePresets, InitialMountReachesFewerPosesThanTheOptimised) {
  const CommittedCounts& c = committedCounts();
  EXPECT_LT(c.initial_reached, c.optimised_reached);
}

TEST(MountPose, MirrorIsTheMirrorImageInTheTorsoXZPlane) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const Eigen::Matrix3d m = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();
  for (int k = 0; k < 100; ++k) {
    at::MountPose mount;
    mount.position_m = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.2;
    mount.rpy_rad = Eigen::Vector3d(u(rng), 0.5 * u(rng), u(rng));
    const at::MountPose mirrored = mount.mirroredLeftRight();
    const Eigen::Isometry3d a = mount.poseTorsoBase();
    const Eigen::Isometry3d b = mirrored.poseTorsoBase();
    EXPECT_LT((b.translation() - m * a.translation()).norm(), 1e-12);
    EXPECT_LT((b.linear() - m * a.linear() * m).norm(), 1e-12);
    // rpy round trip
    const at::MountPose back = at::MountPose::fromPoseTorsoBase(a);
    EXPECT_LT((back.poseTorsoBase().matrix() - a.matrix()).norm(), 1e-12);
  }
}

TEST(WorkspaceAnalysis, ReachBoundHoldsForEveryConfigurationAndIsTight) {
  const at::ArmModel& arm = operatorLeftArm();
  at::WorkspaceAnalysisOptions options;
  options.threads = 1;
  at::WorkspaceAnalysis analysis(arm, options);
  auto model = arm.clone();
  std::mt19937 rng(5);
  double farthest_m = 0.0;
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(arm.dof());
  for (int k = 0; k < 20000; ++k) {
    ASSERT_EQ(model->setState(randomWithinLimits(arm, rng, 0.0), qd), at::StateStatus::kOk);
    farthest_m =
        std::max(farthest_m, (model->tipPose().translation() - analysis.firstJointInBase()).norm());
  }
  EXPECT_LE(farthest_m, analysis.reachBoundM());
  EXPECT_GT(farthest_m, analysis.reachBoundM() - 0.02);  // the bound is not a loose guess
}

TEST(WorkspaceAnalysis, PosesMadeByForwardKinematicsAreReachedAndFarOnesMissed) {
  const at::ArmModel& arm = operatorLeftArm();
  at::WorkspaceAnalysisOptions options;
  options.threads = 2;
  at::WorkspaceAnalysis analysis(arm, options);
  at::MountPose mount;
  mount.position_m = Eigen::Vector3d(-0.1, 0.4, 0.2);
  mount.rpy_rad = Eigen::Vector3d(-2.6, -0.6, -1.0);
  auto model = arm.clone();
  std::mt19937 rng(11);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(arm.dof());
  std::vector<Eigen::Isometry3d> reachable;
  std::vector<Eigen::Isometry3d> far;
  while (reachable.size() < 200) {
    // Inside the limits and with the singularity margin, so that a solution exists by design.
    model->setState(randomWithinLimits(arm, rng, 0.05), qd);
    Eigen::MatrixXd jacobian(6, arm.dof());
    model->zeroJacobian(jacobian);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian);
    if (svd.singularValues().minCoeff() < 2.0 * options.final_ik.min_singular_value)
      continue;
    const Eigen::Isometry3d pose_torso_hand = mount.poseTorsoBase() * model->tipPose();
    reachable.push_back(pose_torso_hand);
    // The same hand orientation 5 cm beyond the farthest the chain can stretch.
    const Eigen::Vector3d first_joint = mount.poseTorsoBase() * analysis.firstJointInBase();
    Eigen::Isometry3d away = pose_torso_hand;
    away.translation() = first_joint + (pose_torso_hand.translation() - first_joint).normalized() *
                                           (analysis.reachBoundM() + 0.05);
    far.push_back(away);
  }
  EXPECT_EQ(analysis.evaluate(mount, reachable).reachedCount(), 200);
  EXPECT_EQ(analysis.evaluate(mount, far).reachedCount(), 0);
}

TEST(WorkspaceAnalysis, CountDoesNotDependOnTheNumberOfThreads) {
  auto poses = at::loadPosesCsv(kPosesCsv);
  poses.resize(400);
  const at::MountPose initial = at::readMountPreset(kStationYaml, "initial", "left");
  at::WorkspaceAnalysisOptions one;
  one.threads = 1;
  at::WorkspaceAnalysisOptions two;
  two.threads = 2;
  at::WorkspaceAnalysis a(operatorLeftArm(), one);
  at::WorkspaceAnalysis b(operatorLeftArm(), two);
  const auto ra = a.evaluate(initial, poses);
  const auto rb = b.evaluate(initial, poses);
  EXPECT_EQ(ra.reached, rb.reached);
  EXPECT_GT(ra.reachedCount(), 0);
  EXPECT_GT(ra.missedCount(), 0);  // a mixed set: the comparison means something
}

TEST(WorkspaceAnalysis, SearchFindsAMountAsGoodAsTheOneThatMadeThePoses) {
  // Poses made by forward kinematics from a hidden mount; the search starts from a poor one.
  const at::ArmModel& arm = operatorLeftArm();
  at::MountPose hidden;
  hidden.position_m = Eigen::Vector3d(0.1, 0.3, -0.1);
  hidden.rpy_rad = Eigen::Vector3d(0.4, -0.3, 1.2);
  auto model = arm.clone();
  std::mt19937 rng(17);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(arm.dof());
  std::vector<Eigen::Isometry3d> poses;
  Eigen::MatrixXd jacobian(6, arm.dof());
  while (poses.size() < 240) {  // spread over the arm's whole workspace
    model->setState(randomWithinLimits(arm, rng, 0.1), qd);
    model->zeroJacobian(jacobian);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian);
    if (svd.singularValues().minCoeff() < 0.1)
      continue;
    poses.push_back(hidden.poseTorsoBase() * model->tipPose());
  }
  at::WorkspaceAnalysisOptions options;
  options.threads = 2;
  options.coarse_candidates = 60;
  options.coarse_pose_stride = 4;
  options.refine_starts = 2;
  options.refine_pose_stride = 2;
  options.max_refine_evaluations = 200;
  at::WorkspaceAnalysis analysis(arm, options);
  at::MountSearchSpace space;
  space.position_min_m = Eigen::Vector3d(-0.4, -0.1, -0.5);
  space.position_max_m = Eigen::Vector3d(0.7, 1.0, 0.6);
  at::MountPose poor = hidden;
  poor.position_m += Eigen::Vector3d(0.45, 0.45, 0.45);
  poor.rpy_rad += Eigen::Vector3d(1.5, 0.0, -1.2);
  const int poor_reached = analysis.evaluate(poor, poses).reachedCount();
  const at::MountSearchResult found = analysis.optimise(poses, space, {poor});
  const int found_reached = analysis.evaluate(found.best, poses).reachedCount();
  EXPECT_EQ(found_reached, found.best_reached);
  EXPECT_LT(poor_reached, 200);
  std::printf("poor start %d, found %d of %d poses, %d evaluations\n", poor_reached, found_reached,
              static_cast<int>(poses.size()), found.evaluations);
  EXPECT_GE(found_reached, 228);  // >= 95 % of 240; the hidden mount reaches all
  EXPECT_TRUE(space.contains(found.best));
}

TEST(StationPresets, RewriteChangesOnlyThePresetNumbers) {
  const std::string path = ::testing::TempDir() + "/operator_station_test.yaml";
  const std::string original =
      "# comment: keep me\n"
      "home_hand:\n"
      "  left: {xyz: [0.40, 0.20, -0.30], rpy: [3.14, 0.0, 0.0]}\n"
      "mounts:\n"
      "  # initial comment\n"
      "  initial:\n"
      "    left: {xyz: [0.0, 0.10, 0.0], rpy: [0.0, 1.3, 1.3],\n"
      "           home: [1, 2, 3, 4, 5, 6, 7]}\n"
      "    right: {xyz: [0.0, -0.10, 0.0], rpy: [0.0, 1.3, -1.3],\n"
      "            home: [1, 2, 3, 4, 5, 6, 7]}\n"
      "  optimised:  # trailing comment\n"
      "    left: {xyz: [-0.25, 0.45, 0.25], rpy: [3.14, 0.78, -2.35],\n"
      "           home: [0.5, -0.9, -1.6, -1.8, 1.5, 1.8, -1.4]}\n"
      "    right: {xyz: [-0.25, -0.45, 0.25], rpy: [-3.14, 0.78, 2.35],\n"
      "            home: [-0.5, -0.9, 1.6, -1.8, -1.5, 1.8, 1.4]}\n"
      "arms:\n"
      "  left:\n"
      "    home: [9, 9, 9, 9, 9, 9, 9]\n";
  {
    std::ofstream file(path);
    file << original;
  }
  at::MountPose left;
  left.position_m = Eigen::Vector3d(-0.1402, 0.3883, 0.2097);
  left.rpy_rad = Eigen::Vector3d(-2.6599, -0.6036, -1.0377);
  Eigen::VectorXd home(7);
  home << 0.4285, -1.4358, -0.6484, -2.8375, 1.9154, 1.185, -1.2158;
  at::writeMountPreset(path, "optimised", left, left.mirroredLeftRight(), home, -home);

  const at::MountPose back = at::readMountPreset(path, "optimised", "left");
  EXPECT_LT((back.position_m - left.position_m).norm(), 1e-12);
  EXPECT_LT((back.rpy_rad - left.rpy_rad).norm(), 1e-12);
  const at::MountPose initial = at::readMountPreset(path, "initial", "right");
  EXPECT_DOUBLE_EQ(initial.position_m.y(), -0.10);
  EXPECT_DOUBLE_EQ(at::readStationPose(path, {"home_hand", "left"}).position_m.x(), 0.40);

  std::istringstream before(original);
  std::istringstream after(readFile(path));
  std::string a;
  std::string b;
  int line = 0;
  int changed = 0;
  while (std::getline(before, a)) {
    ASSERT_TRUE(static_cast<bool>(std::getline(after, b)));
    ++line;
    if (a != b) {
      ++changed;
      EXPECT_TRUE(line >= 12 && line <= 15) << "line " << line << " changed: " << b;
    }
  }
  EXPECT_FALSE(static_cast<bool>(std::getline(after, b)));
  EXPECT_EQ(changed, 4);
  EXPECT_NE(readFile(path).find("    left: {xyz: [-0.1402, 0.3883, 0.2097], rpy: [-2.6599, "
                                "-0.6036, -1.0377],\n           home: [0.4285, -1.4358, "),
            std::string::npos);
  std::remove(path.c_str());
}

TEST(StationPresets, MissingPresetIsReportedByName) {
  try {
    at::readMountPreset(kStationYaml, "no_such_preset", "left");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_preset"), std::string::npos) << e.what();
  }
}

TEST(WorkspacePoseSet, MalformedLineIsReportedWithItsNumber) {
  const std::string path = ::testing::TempDir() + "/poses_test.csv";
  {
    std::ofstream file(path);
    file << "x,y,z,qw,qx,qy,qz\n0.1,0.2,0.3,1,0,0,0\n0.1,0.2,0.3,2,0,0,0\n";
  }
  try {
    at::loadPosesCsv(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(WorkspaceAnalysis, BadOptionsAreRejectedNamingTheParameter) {
  at::WorkspaceAnalysisOptions options;
  options.threads = 0;
  try {
    options.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("threads"), std::string::npos) << e.what();
  }
  options = at::WorkspaceAnalysisOptions();
  options.final_step_m = 2.0 * options.initial_step_m;
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options = at::WorkspaceAnalysisOptions();
  options.final_ik.min_singular_value = -1.0;
  EXPECT_THROW(at::WorkspaceAnalysis(operatorLeftArm(), options), std::invalid_argument);
}
