// ArmModel (Simbody, built through urdfdom) against orocos KDL built with kdl_parser from the same
// URDF text, on random configurations within the joint limits.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/urdf_chain.h"
#include "test_arm_model_urdfs.h"

namespace avatar_telemanip {
namespace plant {
namespace {

constexpr int kConfigurations = 1000;
constexpr double kPoseTolerance = 1e-9;      // [m], [rad]
constexpr double kJacobianTolerance = 1e-9;  // absolute, per entry
constexpr double kRelativeTolerance = 1e-9;  // relative to the largest entry

std::string generatedUrdf(const std::string& file) {
  return test::readFile(std::string(AVATAR_TELEMANIP_URDF_DIR) + "/" + file);
}

Eigen::Isometry3d toEigen(const KDL::Frame& f) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      out.linear()(r, c) = f.M(r, c);
    out.translation()(r) = f.p(r);
  }
  return out;
}

double rotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Quaterniond q(a.transpose() * b);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

double relativeError(const Eigen::MatrixXd& ours, const Eigen::MatrixXd& reference) {
  const double scale = std::max(reference.cwiseAbs().maxCoeff(), 1e-6);
  return (ours - reference).cwiseAbs().maxCoeff() / scale;
}

Eigen::VectorXd randomConfiguration(const ArmModel& model, std::mt19937_64& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = std::isfinite(model.lowerLimits()(i)) ? model.lowerLimits()(i) : -M_PI;
    const double hi = std::isfinite(model.upperLimits()(i)) ? model.upperLimits()(i) : M_PI;
    q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

struct Worst {
  double position_m = 0, rotation_rad = 0, zero_jacobian = 0, body_jacobian = 0, mass = 0,
         gravity = 0, coriolis = 0, inverse_dynamics = 0;
};

// Gravity in the base frame as KDL sees it: -z of the root carried through the root->base chain.
KDL::Vector kdlGravityInBase(const KDL::Tree& tree,
                             const std::string& root,
                             const std::string& base) {
  if (root == base)
    return KDL::Vector(0, 0, -9.81);
  KDL::Chain mount;
  EXPECT_TRUE(tree.getChain(root, base, mount));
  KDL::ChainFkSolverPos_recursive fk(mount);
  KDL::JntArray zero(mount.getNrOfJoints());
  KDL::Frame root_base;
  fk.JntToCart(zero, root_base);
  return root_base.M.Inverse() * KDL::Vector(0, 0, -9.81);
}

Worst compareWithKdl(const std::string& urdf,
                     const std::string& base,
                     const std::string& tip,
                     std::uint64_t seed) {
  const ArmModel model(urdf, base, tip);
  KDL::Tree tree;
  EXPECT_TRUE(kdl_parser::treeFromString(urdf, tree));
  KDL::Chain chain;
  EXPECT_TRUE(tree.getChain(base, tip, chain));
  EXPECT_EQ(static_cast<int>(chain.getNrOfJoints()), model.dof());
  const KDL::Vector gravity = kdlGravityInBase(tree, tree.getRootSegment()->first, base);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(model.gravityInBase()(i), gravity(i), 1e-12);

  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::ChainDynParam dyn(chain, gravity);
  const int n = model.dof();
  KDL::JntArray q(n), qd(n), kdl_g(n), kdl_c(n);
  KDL::Jacobian kdl_j(n);
  KDL::JntSpaceInertiaMatrix kdl_m(n);
  Eigen::MatrixXd j_zero(6, n), j_body(6, n), mass(n, n);
  Eigen::VectorXd g(n), c(n), id(n);

  std::mt19937_64 rng(seed);
  Worst worst;
  ArmModel ours(urdf, base, tip);
  for (int k = 0; k < kConfigurations; ++k) {
    const Eigen::VectorXd qe = randomConfiguration(ours, rng);
    Eigen::VectorXd qde(n), qdde(n);
    for (int i = 0; i < n; ++i) {
      qde(i) = std::uniform_real_distribution<double>(-2.0, 2.0)(rng);
      qdde(i) = std::uniform_real_distribution<double>(-5.0, 5.0)(rng);
    }
    EXPECT_EQ(ours.setState(qe, qde), StateStatus::kOk);
    q.data = qe;
    qd.data = qde;

    KDL::Frame kdl_tip;
    fk.JntToCart(q, kdl_tip);
    const Eigen::Isometry3d ref_tip = toEigen(kdl_tip);
    const Eigen::Isometry3d tip_pose = ours.tipPose();
    worst.position_m =
        std::max(worst.position_m, (tip_pose.translation() - ref_tip.translation()).norm());
    worst.rotation_rad =
        std::max(worst.rotation_rad, rotationAngle(tip_pose.linear(), ref_tip.linear()));

    jac.JntToJac(q, kdl_j);
    ours.zeroJacobian(j_zero);
    worst.zero_jacobian =
        std::max(worst.zero_jacobian, (j_zero - kdl_j.data).cwiseAbs().maxCoeff());
    kdl_j.changeBase(kdl_tip.M.Inverse());
    ours.bodyJacobian(j_body);
    worst.body_jacobian =
        std::max(worst.body_jacobian, (j_body - kdl_j.data).cwiseAbs().maxCoeff());

    dyn.JntToMass(q, kdl_m);
    dyn.JntToGravity(q, kdl_g);
    dyn.JntToCoriolis(q, qd, kdl_c);
    ours.massMatrix(mass);
    ours.gravityTorques(g);
    ours.coriolisTorques(c);
    worst.mass = std::max(worst.mass, relativeError(mass, kdl_m.data));
    worst.gravity = std::max(worst.gravity, relativeError(g, kdl_g.data));
    worst.coriolis = std::max(worst.coriolis, relativeError(c, kdl_c.data));

    EXPECT_EQ(ours.inverseDynamics(qdde, id), StateStatus::kOk);
    const Eigen::VectorXd expected_id = kdl_m.data * qdde + kdl_c.data + kdl_g.data;
    worst.inverse_dynamics = std::max(worst.inverse_dynamics, relativeError(id, expected_id));
  }
  return worst;
}

void expectWithinTolerances(const Worst& w) {
  EXPECT_LT(w.position_m, kPoseTolerance);
  EXPECT_LT(w.rotation_rad, kPoseTolerance);
  EXPECT_LT(w.zero_jacobian, kJacobianTolerance);
  EXPECT_LT(w.body_jacobian, kJacobianTolerance);
  EXPECT_LT(w.mass, kRelativeTolerance);
  EXPECT_LT(w.gravity, kRelativeTolerance);
  EXPECT_LT(w.coriolis, kRelativeTolerance);
  EXPECT_LT(w.inverse_dynamics, kRelativeTolerance);
  std::printf(
      "worst over %d configurations: position %.2e m, rotation %.2e rad, zero J %.2e, body J "
      "%.2e, M %.2e rel, g %.2e rel, C %.2e rel, inverse dynamics %.2e rel\n",
      kConfigurations, w.position_m, w.rotation_rad, w.zero_jacobian, w.body_jacobian, w.mass,
      w.gravity, w.coriolis, w.inverse_dynamics);
}

TEST(ArmModelAgainstKdl, GeneratedPandaMatchesKdlOn1000Configurations) {
  const std::string urdf = generatedUrdf("panda_arm.urdf");
  ASSERT_FALSE(urdf.empty()) << "missing " << AVATAR_TELEMANIP_URDF_DIR << "/panda_arm.urdf";
  expectWithinTolerances(compareWithKdl(urdf, "link0", "hand", 1));
}

TEST(ArmModelAgainstKdl, TestPandaWithMassiveHandMatchesKdlOn1000Configurations) {
  expectWithinTolerances(compareWithKdl(test::pandaUrdf(), "panda_link0", "panda_hand", 2));
}

TEST(ArmModelAgainstKdl, PrismaticFixedAndTiltedAxesChainMatchesKdlOn1000Configurations) {
  const std::string urdf = test::oddChainUrdf();
  const ArmModel model(urdf, "base", "tcp");
  ASSERT_EQ(model.dof(), 6);
  EXPECT_EQ(model.joints()[0].type, JointDescription::Type::kPrismatic);
  EXPECT_EQ(model.joints()[3].type, JointDescription::Type::kContinuous);
  // The mount world -> base is tilted: gravity in base is not -z.
  EXPECT_GT(std::abs(model.gravityInBase().x()), 1.0);
  expectWithinTolerances(compareWithKdl(urdf, "base", "tcp", 3));
}

TEST(ArmModelAgainstKdl, AvatarLeftArmOnItsTiltedMountMatchesKdlWithGravityInBase) {
  const std::string urdf = generatedUrdf("avatar.urdf");
  ASSERT_FALSE(urdf.empty()) << "missing " << AVATAR_TELEMANIP_URDF_DIR << "/avatar.urdf";
  const ArmModel model(urdf, "avatar/left/link0", "avatar/left/hand");
  // The arms are mounted in a V: the left base is tilted, gravity in it has x/y parts.
  EXPECT_GT(model.gravityInBase().head<2>().norm(), 0.1);
  EXPECT_NEAR(model.gravityInBase().norm(), 9.81, 1e-12);
  expectWithinTolerances(compareWithKdl(urdf, "avatar/left/link0", "avatar/left/hand", 4));
}

// Modified DH of panda.yaml: frame i from i-1 by Rx(alpha) Tx(a) Rz(theta) Tz(d).
Eigen::Isometry3d pandaDhFlange(const Eigen::VectorXd& q) {
  const double hp = M_PI / 2;
  const double a[8] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0};
  const double d[8] = {0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107};
  const double alpha[8] = {0, -hp, hp, hp, -hp, hp, hp, 0};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 8; ++i) {
    const double theta = i < 7 ? q(i) : 0.0;
    t = t * Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()) *
        Eigen::Translation3d(a[i], 0, 0) * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(0, 0, d[i]);
  }
  return t;
}

void expectFlangeMatchesDh(const std::string& urdf,
                           const std::string& base,
                           const std::string& flange) {
  ArmModel model(urdf, base, flange);
  ASSERT_EQ(model.dof(), 7);
  std::mt19937_64 rng(5);
  double worst_position_m = 0, worst_rotation_rad = 0;
  for (int k = 0; k < kConfigurations; ++k) {
    const Eigen::VectorXd q = randomConfiguration(model, rng);
    ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
    const Eigen::Isometry3d dh = pandaDhFlange(q);
    const Eigen::Isometry3d ours = model.tipPose();
    worst_position_m = std::max(worst_position_m, (ours.translation() - dh.translation()).norm());
    worst_rotation_rad = std::max(worst_rotation_rad, rotationAngle(ours.linear(), dh.linear()));
  }
  EXPECT_LT(worst_position_m, 1e-12);
  EXPECT_LT(worst_rotation_rad, 1e-12);
}

TEST(ArmModelKinematics, GeneratedPandaFlangeEqualsModifiedDhTable) {
  const std::string urdf = generatedUrdf("panda_arm.urdf");
  ASSERT_FALSE(urdf.empty());
  expectFlangeMatchesDh(urdf, "link0", "link8");
}

TEST(ArmModelKinematics, TestPandaFlangeEqualsModifiedDhTable) {
  expectFlangeMatchesDh(test::pandaUrdf(), "panda_link0", "panda_link8");
}

TEST(ArmModelKinematics, LinkPosesAndLinkJacobianAgreeWithTipQueries) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  ASSERT_EQ(model.linkNames().front(), "panda_link0");
  ASSERT_EQ(model.linkNames().back(), "panda_hand");
  const int hand = model.linkIndex("panda_hand");
  const int link4 = model.linkIndex("panda_link4");
  ASSERT_GE(link4, 0);
  EXPECT_EQ(model.linkIndex("no_such_link"), -1);
  std::mt19937_64 rng(6);
  const Eigen::VectorXd q = randomConfiguration(model, rng);
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  EXPECT_TRUE(model.linkPose(hand).isApprox(model.tipPose(), 1e-14));
  Eigen::MatrixXd j_tip(6, 7), j_link(6, 7);
  model.zeroJacobian(j_tip);
  model.linkJacobian(hand, Eigen::Vector3d::Zero(), j_link);
  EXPECT_LT((j_tip - j_link).cwiseAbs().maxCoeff(), 1e-14);
  // A point on link4 moves only with joints 1..4.
  model.linkJacobian(link4, Eigen::Vector3d(0.1, 0.0, 0.05), j_link);
  EXPECT_LT(j_link.rightCols(3).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT(j_link.leftCols(4).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_THROW(model.linkPose(99), std::out_of_range);
}

// ---------------------------------------------------------------- the URDF chain builder

TEST(UrdfChain, FixedLinksAreMergedIntoTheirBodyAndBranchesOnlyOnRequest) {
  const UrdfChain path_only = parseUrdfChain(test::oddChainUrdf(), "base", "tcp");
  ASSERT_EQ(path_only.dof(), 6);
  ASSERT_EQ(path_only.bodies.size(), 6u);
  // Body 1 starts at "upper" and carries the elbow housing (fixed, on the path).
  EXPECT_EQ(path_only.bodies[1].link_name, "upper");
  ASSERT_EQ(path_only.bodies[1].merged_links.size(), 1u);
  EXPECT_EQ(path_only.bodies[1].merged_links[0], "elbow_housing");
  EXPECT_NEAR(path_only.bodies[1].mass.mass_kg, 2.2 + 0.3, 1e-12);
  // Body 0 (the slide) carries its cover.
  EXPECT_NEAR(path_only.bodies[0].mass.mass_kg, 1.5 + 0.4, 1e-12);
  EXPECT_EQ(path_only.linkIndex("tcp"), static_cast<int>(path_only.links.size()) - 1);
  EXPECT_EQ(path_only.links[path_only.linkIndex("tcp")].body, 5);
  EXPECT_EQ(path_only.linkIndex("sensor_branch"), -1);
  EXPECT_EQ(path_only.root_link, "world");
  EXPECT_TRUE(path_only.base_fixed_to_root);

  UrdfChainOptions options;
  options.merge_fixed_branches = true;
  const UrdfChain with_branches = parseUrdfChain(test::oddChainUrdf(), "base", "tcp", options);
  EXPECT_NEAR(with_branches.bodies[1].mass.mass_kg, 2.2 + 0.3 + 0.2, 1e-12);
  // The 0.2 kg sensor sits at (0.1, 0.05, 0) of "upper": the centre of mass moves towards it.
  const Eigen::Vector3d expected_com =
      (path_only.bodies[1].mass.mass_kg * path_only.bodies[1].mass.com_in_body +
       0.2 * Eigen::Vector3d(0.1, 0.05, 0.0)) /
      (2.5 + 0.2);
  EXPECT_LT((with_branches.bodies[1].mass.com_in_body - expected_com).norm(), 1e-12);
  // Parallel axes: the merged inertia about the new centre of mass exceeds the sum of the parts'.
  EXPECT_GT(with_branches.bodies[1].mass.inertia_about_com.trace(),
            path_only.bodies[1].mass.inertia_about_com.trace() + 3 * 0.0001);
}

TEST(UrdfChain, ChainMountedOnAMovedParentBodyCarriesTheMountTransform) {
  const UrdfChain chain = parseUrdfChain(test::pandaUrdf(), "panda_link0", "panda_hand");
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  // A free-floating platform as parent, the arm mounted on it at a tilted pose.
  SimTK::MobilizedBody::Free platform(
      matter.updGround(), SimTK::Transform(),
      SimTK::Body::Rigid(SimTK::MassProperties(10.0, SimTK::Vec3(0), SimTK::Inertia(1.0))),
      SimTK::Transform());
  const SimTK::Transform X_platform_base(SimTK::Rotation(0.4, SimTK::XAxis),
                                         SimTK::Vec3(0.1, 0.2, 0.3));
  const MatterChain bodies = buildChainInMatter(matter, platform, X_platform_base, chain);
  ASSERT_EQ(bodies.mobilizers.size(), 7u);
  EXPECT_EQ(addChainToMatter(matter, matter.Ground(), SimTK::Transform(), chain).size(), 7u);
  system.realizeTopology();
  SimTK::State state = system.getDefaultState();
  const SimTK::Transform X_ground_platform(SimTK::Rotation(-0.7, SimTK::ZAxis),
                                           SimTK::Vec3(1.0, -2.0, 0.5));
  platform.setQToFitTransform(state, X_ground_platform);
  Eigen::VectorXd q(7);
  q << 0.3, -0.5, 0.2, -1.9, 0.4, 1.7, -0.6;
  for (int i = 0; i < 7; ++i)
    matter.getMobilizedBody(bodies.mobilizers[i]).setOneQ(state, 0, q(i));
  system.realize(state, SimTK::Stage::Position);
  const Eigen::Isometry3d tip_in_ground = fromSimTK(
      matter.getMobilizedBody(bodies.tip_body).getBodyTransform(state) * bodies.tip_frame);

  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  const Eigen::Isometry3d expected =
      fromSimTK(X_ground_platform) * fromSimTK(X_platform_base) * model.tipPose();
  EXPECT_LT((tip_in_ground.translation() - expected.translation()).norm(), 1e-12);
  EXPECT_LT(rotationAngle(tip_in_ground.linear(), expected.linear()), 1e-12);
  // Link frames: link4's frame on its body is the identity (it starts body 3).
  const int link4 = chain.linkIndex("panda_link4");
  EXPECT_EQ(bodies.link_bodies[link4], bodies.mobilizers[3]);
  EXPECT_TRUE(fromSimTK(bodies.link_frames[link4]).isApprox(Eigen::Isometry3d::Identity()));
}

// ---------------------------------------------------------------- bad input

std::string errorOf(const std::string& urdf, const std::string& base, const std::string& tip) {
  try {
    ArmModel model(urdf, base, tip);
  } catch (const ArmModelError& e) {
    return e.what();
  }
  return "";
}

std::string replaceOnce(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos)
    text.replace(pos, from.size(), to);
  return text;
}

TEST(ArmModelBadUrdf, MissingTipLinkIsNamed) {
  const std::string message = errorOf(test::pandaUrdf(), "panda_link0", "panda_link9");
  EXPECT_NE(message.find("panda_link9"), std::string::npos) << message;
}

TEST(ArmModelBadUrdf, JointToMissingLinkNamesTheLink) {
  // joint3's child renamed to a link that does not exist.
  const std::string urdf = replaceOnce(test::pandaUrdf(), "<child link=\"panda_link3\"/>",
                                       "<child link=\"panda_link3_missing\"/>");
  const std::string message = errorOf(urdf, "panda_link0", "panda_link2");
  EXPECT_NE(message.find("panda_link3_missing"), std::string::npos) << message;
}

TEST(ArmModelBadUrdf, NonPhysicalInertiaNamesTheLink) {
  // Principal moments 0.7, 0.7, 0.009 -> 0.02, 0.7, 0.009: 0.02 + 0.009 < 0.7 breaks the triangle
  // inequality.
  const std::string urdf = replaceOnce(test::pandaUrdf(), "ixx=\"0.70337\"", "ixx=\"0.02\"");
  const std::string message = errorOf(urdf, "panda_link0", "panda_hand");
  EXPECT_NE(message.find("'panda_link1'"), std::string::npos) << message;
  EXPECT_NE(message.find("inertia"), std::string::npos) << message;
}

TEST(ArmModelBadUrdf, NegativeMassNamesTheLink) {
  const std::string urdf =
      replaceOnce(test::pandaUrdf(), "<mass value=\"3.228604\"/>", "<mass value=\"-3.228604\"/>");
  const std::string message = errorOf(urdf, "panda_link0", "panda_hand");
  EXPECT_NE(message.find("'panda_link3'"), std::string::npos) << message;
}

TEST(ArmModelBadUrdf, LinkWithTwoParentJointsIsReportedAsLoopNamingTheLink) {
  // A second joint closes link2 -> link4 besides link3 -> link4.
  const std::string extra =
      test::jointXml("panda_loop", "fixed", "panda_link2", "panda_link4", "0 0 0", "0 0 0");
  const std::string urdf = replaceOnce(test::pandaUrdf(), "</robot>", extra + "</robot>");
  const std::string message = errorOf(urdf, "panda_link0", "panda_hand");
  EXPECT_NE(message.find("loop"), std::string::npos) << message;
  EXPECT_NE(message.find("'panda_link4'"), std::string::npos) << message;
}

TEST(ArmModelBadUrdf, CycleWithoutRootIsReportedAsLoopNamingALink) {
  const std::string urdf =
      "<robot name=\"cycle\"><link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>" +
      test::jointXml("ab", "revolute", "a", "b", "0 0 0", "0 0 0", "0 0 1", -1, 1) +
      test::jointXml("bc", "revolute", "b", "c", "0 0 0", "0 0 0", "0 0 1", -1, 1) +
      test::jointXml("ca", "fixed", "c", "a", "0 0 0", "0 0 0") + "</robot>";
  const std::string message = errorOf(urdf, "a", "c");
  EXPECT_NE(message.find("loop"), std::string::npos) << message;
  EXPECT_TRUE(message.find("'a'") != std::string::npos ||
              message.find("'b'") != std::string::npos || message.find("'c'") != std::string::npos)
      << message;
}

TEST(ArmModelBadUrdf, TipAboveBaseHasNoSerialPath) {
  const std::string message = errorOf(test::pandaUrdf(), "panda_link4", "panda_link2");
  EXPECT_NE(message.find("serial path"), std::string::npos) << message;
  EXPECT_NE(message.find("panda_link2"), std::string::npos) << message;
}

// ---------------------------------------------------------------- bad state

TEST(ArmModelState, NanInfWrongSizeAndOutOfLimitJointsAreRefusedAndStateKept) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  Eigen::VectorXd q(7);
  q << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.7;
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(7, 0.2);
  ASSERT_EQ(model.setState(q, qd), StateStatus::kOk);
  const Eigen::Isometry3d pose = model.tipPose();
  Eigen::VectorXd g_before(7), g_after(7);
  model.gravityTorques(g_before);

  Eigen::VectorXd bad = q;
  bad(3) = std::nan("");
  EXPECT_EQ(model.setState(bad, qd), StateStatus::kNonFinite);
  Eigen::VectorXd bad_qd = qd;
  bad_qd(6) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(model.setState(q, bad_qd), StateStatus::kNonFinite);
  EXPECT_EQ(model.setState(Eigen::VectorXd::Zero(6), qd), StateStatus::kWrongSize);
  bad = q;
  bad(3) = 0.0;  // joint4 upper limit is -0.0698 rad
  EXPECT_EQ(model.setState(bad, qd), StateStatus::kOutOfLimits);
  bad = q;
  bad(0) = -2.9;
  EXPECT_EQ(model.setState(bad, qd), StateStatus::kOutOfLimits);

  EXPECT_EQ(model.q(), q);
  EXPECT_EQ(model.qd(), qd);
  EXPECT_TRUE(model.tipPose().isApprox(pose, 0.0));
  model.gravityTorques(g_after);
  EXPECT_EQ(g_after, g_before);
  EXPECT_TRUE(g_after.allFinite());

  // Without the limit check an out-of-limit (but finite) state is accepted.
  bad = q;
  bad(3) = 0.0;
  EXPECT_EQ(model.setState(bad, qd, false), StateStatus::kOk);

  Eigen::VectorXd qdd = Eigen::VectorXd::Zero(7), tau(7);
  qdd(2) = std::nan("");
  EXPECT_EQ(model.inverseDynamics(qdd, tau), StateStatus::kNonFinite);
  EXPECT_TRUE(tau.isZero(0.0));
}

TEST(ArmModelState, CloneIsIndependentAndStartsAtTheSameState) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  Eigen::VectorXd q(7);
  q << 0.4, 0.3, -0.2, -2.0, 0.5, 1.2, -0.4;
  ASSERT_EQ(model.setState(q, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  const std::unique_ptr<ArmModel> copy = model.clone();
  EXPECT_TRUE(copy->tipPose().isApprox(model.tipPose(), 1e-15));
  Eigen::VectorXd q2 = q;
  q2(0) = -0.4;
  ASSERT_EQ(copy->setState(q2, Eigen::VectorXd::Zero(7)), StateStatus::kOk);
  EXPECT_EQ(model.q(), q);
  EXPECT_GT((copy->tipPose().translation() - model.tipPose().translation()).norm(), 0.05);
}

TEST(ArmModelState, GravityOptionOverridesTheUrdfRoot) {
  ArmModelOptions options;
  options.gravity_in_base = Eigen::Vector3d(0.0, 0.0, 0.0);
  ArmModel weightless(test::pandaUrdf(), "panda_link0", "panda_hand", options);
  Eigen::VectorXd g(7);
  weightless.gravityTorques(g);
  EXPECT_TRUE(g.isZero(0.0));
  ArmModel normal(test::pandaUrdf(), "panda_link0", "panda_hand");
  normal.gravityTorques(g);
  EXPECT_GT(g.cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
