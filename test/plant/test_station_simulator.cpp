// The station simulator as a plant: the arms behave like Panda torque interfaces, the wrist
// sensors and the arm's own estimate see contacts as the paper describes, and runs repeat.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;

StationSimulatorConfig avatarConfig() {
  StationSimulatorConfig c =
      StationSimulatorConfig::load(StationKind::kAvatar, kSource, kUrdf + "/avatar.urdf");
  c.objects.clear();
  return c;
}

StationSimulatorConfig operatorConfig() {
  StationSimulatorConfig c =
      StationSimulatorConfig::load(StationKind::kOperator, kSource, kUrdf + "/operator.urdf");
  c.human_attached = false;
  return c;
}

void stepWith(StationSimulator& sim, const Vector7d& left, const Vector7d& right) {
  sim.arm(Side::kLeft).setTorqueCommand(left);
  sim.arm(Side::kRight).setTorqueCommand(right);
  sim.step();
}

std::string figure(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

Eigen::Vector3d handInWorld(const StationSimulator& sim, Side side) {
  return (sim.poseWorldBase(side) * sim.armState(side).pose_base_hand).translation();
}

TEST(StationSimulator, ZeroTorqueHoldsStillWithinATenthOfAMillimetreOver10s) {
  StationSimulatorConfig config = avatarConfig();  // hands with fingers, friction on
  config.table_enabled = false;                    // free space
  StationSimulator sim(config);
  const Eigen::Vector3d start_left = handInWorld(sim, Side::kLeft);
  const Eigen::Vector3d start_right = handInWorld(sim, Side::kRight);
  double drift = 0.0;
  for (int k = 0; k < 10000; ++k) {
    stepWith(sim, Vector7d::Zero(), Vector7d::Zero());
    drift = std::max({drift, (handInWorld(sim, Side::kLeft) - start_left).norm(),
                      (handInWorld(sim, Side::kRight) - start_right).norm()});
  }
  EXPECT_EQ(sim.armState(Side::kRight).mode, ArmMode::kMoving);
  EXPECT_LT(drift, 1e-4) << "hand drift " << drift * 1e3 << " mm";
  RecordProperty("hand_drift_mm", figure(drift * 1e3));
}

// The default world (the table and every default object where the station file leaves it), and
// the world of every shipped scenario, with both arms at home: nothing touches the hands or the
// arms and no object is pushed. The hands' home 3 cm higher and 0.45 m in front put the right
// hand's fingers into the vase (258 N where the vase tasks place it; at its default place then,
// 0.50 m and 0.25 m right, under the hand at 0.40 m: 1 kN, the vase thrown 0.28 m): the step
// diverged (NaN) 37 ms after start-up in every avatar-arm rostest.
TEST(StationSimulator, AtHomeNothingTouchesTheArmsInTheDefaultWorldOrAnyScenarios) {
  const char* worlds[] = {"",          "free_motion",     "vase_place_harsh", "waving",
                          "high_five", "lower_arm_rest",  "peg_in_hole",      "handshake",
                          "puzzle",    "explore_artifact"};
  for (const char* name : worlds) {
    SCOPED_TRACE(*name ? name : "default world");
    StationSimulatorConfig config =
        StationSimulatorConfig::load(StationKind::kAvatar, kSource, kUrdf + "/avatar.urdf");
    if (*name)
      config.applyScenario(
          Scenario::fromFile(kSource + "/config/scenarios/" + std::string(name) + ".yaml"));
    StationSimulator sim(config);
    ASSERT_GT(sim.objectCount(), 0);
    std::vector<Eigen::Vector3d> start;
    for (int i = 0; i < sim.objectCount(); ++i)
      start.push_back(sim.objectPoseInWorld(i).translation());
    double hand = 0.0, arm = 0.0;
    for (int k = 0; k < 300; ++k) {
      stepWith(sim, Vector7d::Zero(), Vector7d::Zero());
      for (Side side : {Side::kLeft, Side::kRight}) {
        hand = std::max(hand, sim.handContactForceInWorld(side).norm());
        arm = std::max(arm, sim.armLinkContactForceInWorld(side).norm());
      }
    }
    EXPECT_EQ(hand, 0.0);
    EXPECT_EQ(arm, 0.0);
    for (int i = 0; i < sim.objectCount(); ++i)
      EXPECT_LT(
          (sim.objectPoseInWorld(i).translation() - start[static_cast<std::size_t>(i)]).norm(),
          0.002)
          << sim.objectName(i);
  }
}

TEST(StationSimulator, KnownTorqueProducesMinvTauWithinOneMillionth) {
  StationSimulatorConfig config = operatorConfig();
  for (auto& arm : config.arm)
    arm.friction_enabled = false;
  StationSimulator sim(config);
  ArmModel model =
      ArmModel::fromFile(kUrdf + "/operator.urdf", "operator/right/link0", "operator/right/hand");
  const Vector7d tau = (Vector7d() << 0.8, -0.6, 0.5, 0.9, 0.3, -0.2, 0.1).finished();
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    // The step's dynamics start from the state reported before it.
    const Vector7d q0 = sim.armState(Side::kRight).q, qd0 = sim.armState(Side::kRight).qd;
    ASSERT_EQ(model.setState(q0, qd0), StateStatus::kOk);
    Eigen::MatrixXd mass(7, 7);
    Eigen::VectorXd coriolis(7);
    model.massMatrix(mass);
    model.coriolisTorques(coriolis);
    // The simulator's mass matrix is the URDF's (an independent model of the same chain).
    ASSERT_LT((sim.armMassMatrix(Side::kRight) - mass).norm(), 1e-9 * mass.norm());
    stepWith(sim, Vector7d::Zero(), tau);  // |tau| <= 1 Nm: the rate limit passes it at once
    ASSERT_TRUE(sim.armState(Side::kRight).tau_commanded.isApprox(tau, 1e-12));
    const Eigen::VectorXd expected = mass.ldlt().solve(tau - coriolis);
    const Vector7d qdd = sim.jointAccelerations(Side::kRight);
    worst = std::max(worst, (qdd - expected).norm() / expected.norm());
  }
  EXPECT_LT(worst, 1e-6) << "relative error " << worst;
  RecordProperty("minv_tau_relative_error", figure(worst));
}

TEST(StationSimulator, TwentyMissedCommandsStopTheArmAndNineteenDoNot) {
  StationSimulator sim(operatorConfig());
  const Vector7d push = (Vector7d() << 1.0, 0, 0, 0, 0, 0, 0).finished();
  for (int k = 0; k < 200; ++k)
    stepWith(sim, push, Vector7d::Zero());
  const double moving = sim.armState(Side::kLeft).qd[0];
  ASSERT_GT(std::abs(moving), 0.05);
  for (int k = 0; k < 19; ++k) {
    sim.arm(Side::kRight).setTorqueCommand(Vector7d::Zero());
    sim.step();  // the left arm misses
  }
  EXPECT_EQ(sim.armState(Side::kLeft).mode, ArmMode::kMoving);
  EXPECT_GT(std::abs(sim.armState(Side::kLeft).qd[0]), std::abs(moving));  // last torque reused
  stepWith(sim, push, Vector7d::Zero());
  for (int k = 0; k < 20; ++k) {
    sim.arm(Side::kRight).setTorqueCommand(Vector7d::Zero());
    sim.step();
  }
  EXPECT_EQ(sim.armState(Side::kLeft).mode, ArmMode::kReflex);
  EXPECT_EQ(sim.armState(Side::kLeft).reflex_reason, ReflexReason::kCommunication);
  EXPECT_EQ(sim.armState(Side::kRight).mode, ArmMode::kMoving);
  for (int k = 0; k < 300; ++k)
    stepWith(sim, push, Vector7d::Zero());  // braked: ignored
  EXPECT_LT(sim.armState(Side::kLeft).qd.norm(), 1e-3);
}

TEST(StationSimulator, VelocityReflexOnTheTickOfTheCrossingAndRecoverResumes) {
  StationSimulator sim(operatorConfig());
  const double limit = sim.arm(Side::kRight).parameters().velocity_limit_rad_per_s[6];
  const Vector7d spin = (Vector7d() << 0, 0, 0, 0, 0, 0, 0.6).finished();
  int crossed = -1, stopped = -1;
  for (int k = 0; k < 3000 && stopped < 0; ++k) {
    stepWith(sim, Vector7d::Zero(), spin);
    const ArmState& s = sim.armState(Side::kRight);
    if (crossed < 0 && std::abs(s.qd[6]) > limit)
      crossed = k;
    if (s.mode == ArmMode::kReflex)
      stopped = k;
  }
  ASSERT_GE(crossed, 0);
  EXPECT_EQ(stopped, crossed);
  EXPECT_EQ(sim.armState(Side::kRight).reflex_reason, ReflexReason::kJointVelocity);
  EXPECT_EQ(sim.armState(Side::kRight).reflex_joint, 6);
  for (int k = 0; k < 50; ++k)
    stepWith(sim, Vector7d::Zero(), spin);  // commands ignored
  // Braked within 50 ms to under 5 % of the limit (the hold then pulls the joint back to where
  // it stopped against the joint's friction).
  EXPECT_LT(std::abs(sim.armState(Side::kRight).qd[6]), 0.05 * limit);
  EXPECT_EQ(sim.armState(Side::kRight).mode, ArmMode::kReflex);
  EXPECT_TRUE(sim.arm(Side::kRight).recover());
  for (int k = 0; k < 20; ++k)
    stepWith(sim, Vector7d::Zero(), -spin);
  EXPECT_EQ(sim.armState(Side::kRight).mode, ArmMode::kMoving)
      << toString(sim.armState(Side::kRight).reflex_reason);
  EXPECT_LT(sim.armState(Side::kRight).qd[6], -0.01);  // it follows commands again
}

/// Pushes `side`'s hand (or a point on link5 when on_forearm) straight down with `force_n`,
/// with joint damping, for `ticks` ticks; returns the mean raw F/T sample of the last 500 ticks.
Vector6d pressDown(StationSimulator& sim,
                   ArmModel& model,
                   Side side,
                   double force_n,
                   int ticks,
                   bool on_forearm) {
  const Eigen::Matrix3d r_world_base = sim.poseWorldBase(side).linear();
  const Eigen::Vector3d force_base = r_world_base.transpose() * Eigen::Vector3d(0, 0, -force_n);
  Vector6d sum = Vector6d::Zero();
  int n = 0;
  const int link5 =
      model.linkIndex(std::string(side == Side::kLeft ? "avatar/left" : "avatar/right") + "/link5");
  for (int k = 0; k < ticks; ++k) {
    const ArmState& s = sim.armState(side);
    model.setState(s.q, s.qd, false);
    Eigen::MatrixXd j(6, 7);
    if (on_forearm)
      model.linkJacobian(link5, Eigen::Vector3d(0, 0, -0.12), j);
    else
      model.zeroJacobian(j);
    const Vector7d tau = j.topRows<3>().transpose() * force_base - 2.0 * s.qd;
    if (side == Side::kRight)
      stepWith(sim, Vector7d::Zero(), tau);
    else
      stepWith(sim, tau, Vector7d::Zero());
    if (k >= ticks - 500 && sim.ftSampleReady(side)) {
      sum += sim.ftSample(side);
      ++n;
    }
  }
  return sum / n;
}

TEST(StationSimulator, HandPressedOnTheTableReadsTheContactForceWithinTwoPercent) {
  StationSimulatorConfig config = avatarConfig();
  // The touch-down would trip the Panda-like 20 N collision reflex; this test is about the
  // sensor, so the reflex thresholds are raised.
  for (auto& arm : config.arm) {
    arm.external_force_threshold_n.setConstant(500.0);
    arm.external_moment_threshold_nm.setConstant(500.0);
    arm.external_torque_threshold_nm.setConstant(500.0);
  }
  {
    StationSimulator probe(config);
    config.table_top_centre.z() = handInWorld(probe, Side::kRight).z() - 0.07;
  }
  StationSimulator sim(config);
  ArmModel model =
      ArmModel::fromFile(kUrdf + "/avatar.urdf", "avatar/right/link0", "avatar/right/hand");
  const Vector6d raw = pressDown(sim, model, Side::kRight, 12.0, 3000, false);
  const Side side = Side::kRight;
  const FtSensorParameters& p = sim.ftSensor(side).parameters();
  const Eigen::Matrix3d r_world_sensor =
      (sim.poseWorldBase(side) * sim.poseBaseSensor(side)).linear();
  const Eigen::Vector3d weight_world(0, 0, -9.81 * sim.endEffectorMassKg(side));
  // Corrected reading (bias and weight removed) in the world, against Simbody's contact force.
  const Eigen::Vector3d sensed_world =
      r_world_sensor * (raw.head<3>() - p.bias_force_n) - weight_world;
  const Eigen::Vector3d contact = sim.handContactForceInWorld(side);
  ASSERT_GT(contact.norm(), 5.0) << "the hand did not reach the table; mode "
                                 << toString(sim.armState(side).mode) << " "
                                 << toString(sim.armState(side).reflex_reason);
  EXPECT_EQ(sim.armState(side).mode, ArmMode::kMoving);
  const double error = (sensed_world - contact).norm() / contact.norm();
  EXPECT_LT(error, 0.02) << "sensed " << sensed_world.transpose() << " contact "
                         << contact.transpose();
  RecordProperty("table_press_relative_error", figure(error));
}

TEST(StationSimulator, ArmEstimateSeesALowerArmContactThatTheWristSensorDoesNot) {
  StationSimulatorConfig config = avatarConfig();
  // A pose with the hand well above the forearm (searched on a coarse grid), the table just
  // below the forearm's two contact spheres (radius 0.045 m at z = -0.179 and -0.049 m in link5).
  ArmModel model =
      ArmModel::fromFile(kUrdf + "/avatar.urdf", "avatar/right/link0", "avatar/right/hand");
  const int link5 = model.linkIndex("avatar/right/link5");
  Vector7d q = config.home_q[static_cast<int>(Side::kRight)];
  {
    StationSimulator probe(config);
    const Eigen::Isometry3d world_base = probe.poseWorldBase(Side::kRight);
    auto lowestForearm = [&](const Vector7d& candidate) {
      model.setState(candidate, Vector7d::Zero(), false);
      double lowest = 1e9;
      for (double z : {-0.179, -0.049})
        lowest = std::min(
            lowest, (world_base * model.linkPose(link5) * Eigen::Vector3d(0, 0, z)).z() - 0.045);
      return lowest;
    };
    double best = -1.0;
    const Vector7d home = q;
    for (double q2 : {0.4, 0.7, 1.0, 1.3})
      for (double q4 : {-2.6, -2.2, -1.8, -1.4})
        for (double q5 : {-1.9, -1.2, -0.5, 0.0, 0.5, 1.2, 1.9})
          for (double q6 : {0.8, 1.4, 2.0, 2.6, 3.2}) {
            Vector7d c = home;
            c[1] = q2, c[3] = q4, c[4] = q5, c[5] = q6;
            const double lowest = lowestForearm(c);
            const Eigen::Vector3d hand = world_base * model.tipPose().translation();
            if (hand.z() - lowest > best && hand.x() > 0.35 && lowest > 0.6) {
              best = hand.z() - lowest;
              q = c;
            }
          }
    ASSERT_GT(best, 0.12) << "no pose keeps the hand clear of the table";
    config.home_q[static_cast<int>(Side::kRight)] = q;
    // The left arm stays at its home, which the raised table top (a half-space) lies below
    // (asserted next). (In the mirror image of the right arm's pose, as before, its wrist,
    // whose links are not mirror images of the right's, met the table with the current home.)
    config.table_top_centre.z() = lowestForearm(q) - 0.01;
  }
  StationSimulator sim(config);
  ASSERT_LT(sim.armLinkContactForceInWorld(Side::kLeft).norm(), 1e-9)
      << "the left arm starts in the table";
  const Vector6d raw = pressDown(sim, model, Side::kRight, 15.0, 3000, true);
  const Side side = Side::kRight;
  ASSERT_GT(sim.armLinkContactForceInWorld(side).norm(), 5.0) << "the forearm is not on the table";
  EXPECT_LT(sim.handContactForceInWorld(side).norm(), 1e-9);
  const FtSensorParameters& p = sim.ftSensor(side).parameters();
  const Eigen::Matrix3d r_world_sensor =
      (sim.poseWorldBase(side) * sim.poseBaseSensor(side)).linear();
  const Eigen::Vector3d sensed_world = r_world_sensor * (raw.head<3>() - p.bias_force_n) -
                                       Eigen::Vector3d(0, 0, -9.81 * sim.endEffectorMassKg(side));
  const double estimate = sim.armState(side).wrench_external_in_hand.head<3>().norm();
  EXPECT_LT(sensed_world.norm(), 0.2) << "the wrist sensor reads " << sensed_world.transpose();
  EXPECT_GT(estimate, 5.0) << "the arm's estimate misses the forearm contact";
  RecordProperty("lower_arm_estimate_n", figure(estimate));
  RecordProperty("lower_arm_sensor_n", figure(sensed_world.norm()));
}

TEST(StationSimulator, SameScenarioTwiceGivesIdenticalTrajectories) {
  const Scenario waving = Scenario::fromFile(kSource + "/config/scenarios/free_motion.yaml");
  auto run = [&](std::vector<double>& log) {
    StationSimulatorConfig config =
        StationSimulatorConfig::load(StationKind::kOperator, kSource, kUrdf + "/operator.urdf");
    StationSimulator sim(config);
    sim.setScenario(&waving);
    for (int k = 0; k < 3000; ++k) {
      stepWith(sim, Vector7d::Zero(), Vector7d::Zero());  // gravity compensation only
      for (Side side : {Side::kLeft, Side::kRight}) {
        const ArmState& s = sim.armState(side);
        log.insert(log.end(), s.q.data(), s.q.data() + 7);
        log.insert(log.end(), sim.ftSample(side).data(), sim.ftSample(side).data() + 6);
      }
    }
    return handInWorld(sim, Side::kRight);
  };
  std::vector<double> a, b;
  const Eigen::Vector3d end_a = run(a);
  run(b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b) << "trajectories differ";
  // The human moved the arm (the run is not trivially still).
  StationSimulator still(operatorConfig());
  EXPECT_GT((end_a - handInWorld(still, Side::kRight)).norm(), 0.02);
}

TEST(StationSimulator, SimulatedHumanMovesTheGloveAndTheSensorFeelsThePush) {
  const Scenario motion = Scenario::fromFile(kSource + "/config/scenarios/free_motion.yaml");
  StationSimulatorConfig config =
      StationSimulatorConfig::load(StationKind::kOperator, kSource, kUrdf + "/operator.urdf");
  StationSimulator sim(config);
  sim.setScenario(&motion);
  double largest_push = 0.0;
  for (int k = 0; k < 2500; ++k) {
    stepWith(sim, Vector7d::Zero(), Vector7d::Zero());
    const Side side = Side::kRight;
    const FtSensorParameters& p = sim.ftSensor(side).parameters();
    const Eigen::Matrix3d r_world_sensor =
        (sim.poseWorldBase(side) * sim.poseBaseSensor(side)).linear();
    const Eigen::Vector3d push = r_world_sensor * (sim.ftSample(side).head<3>() - p.bias_force_n) -
                                 Eigen::Vector3d(0, 0, -9.81 * sim.endEffectorMassKg(side));
    largest_push = std::max(largest_push, push.norm());
  }
  // Without help from the controller (gravity compensation only) the human must push the
  // arm's inertia and friction: newtons, as Fig. 9's lower plot.
  EXPECT_GT(largest_push, 1.0);
  const IntendedHand intended = motion.sample(Side::kRight, sim.timeS());
  const Eigen::Vector3d target = (sim.poseWorldTorso() * intended.pose_torso_hand).translation();
  EXPECT_LT((sim.humanHandPoseInWorld(Side::kRight).translation() - target).norm(), 0.05);
}

// Also with the hands' coupled joints simulated (finger_couplings): the drive carries the load
// of the coupled phalanges.
TEST(StationSimulator, FingersFollowTargetsAndSqueezingRaisesTheMotorCurrent) {
  StationSimulatorConfig config = avatarConfig();
  config.table_enabled = false;  // the closing fingers of the palm-down hand would reach it
  Eigen::Isometry3d pose_torso_hand;
  {
    StationSimulator probe(config);
    pose_torso_hand = probe.poseWorldTorso().inverse() * probe.poseWorldBase(Side::kRight) *
                      probe.armState(Side::kRight).pose_base_hand;
  }
  auto closeFingers = [&](bool obstacle) {
    StationSimulatorConfig c = config;
    if (obstacle) {
      for (const WorldObject& o : defaultWorldObjects())
        if (o.name == "partner_hand")
          c.objects.push_back(o);
      // The partner's palm (a sphere of 0.05 m radius) 0.05 m out of the avatar's palm, in
      // the way of the closing index and middle fingers.
      c.objects.back().pose_torso_object = Eigen::Isometry3d::Identity();
      c.objects.back().pose_torso_object.translation() =
          pose_torso_hand * Eigen::Vector3d(0.07, 0.0, 0.05);
    }
    StationSimulator sim(c);
    const std::size_t n = sim.fingerChannels(Side::kRight).size();
    Eigen::VectorXd targets(static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k)
      targets[static_cast<Eigen::Index>(k)] = 0.6;
    const Vector7d q_hold = sim.armState(Side::kRight).q;
    for (int k = 0; k < 1500; ++k) {
      sim.setFingerTargets(Side::kRight, targets);
      // A stiff joint hold: closing fingers shift the hand's centre of mass.
      const ArmState& s = sim.armState(Side::kRight);
      const Vector7d hold = 300.0 * (q_hold - s.q) - 10.0 * s.qd;
      stepWith(sim, Vector7d::Zero(), hold);
    }
    double current = 0.0, error = 0.0;
    if (obstacle) {
      EXPECT_GT(sim.handContactForceInWorld(Side::kRight).norm(), 0.1)
          << "no finger touches the partner's palm; surfaces " << sim.contactSurfaceCount();
    }
    for (const FingerChannelState& f : sim.fingerChannels(Side::kRight)) {
      current = std::max(current, std::abs(f.current_a));
      error = std::max(error, std::abs(f.position_rad - f.target_rad));
    }
    return std::make_pair(current, error);
  };
  for (bool couplings : {false, true}) {
    SCOPED_TRACE(couplings ? "finger couplings" : "rigid channels");
    config.finger_couplings = couplings;
    const auto free = closeFingers(false);
    const auto blocked = closeFingers(true);
    EXPECT_LT(free.second, 0.05) << "free fingers reach their targets";
    EXPECT_GT(blocked.first, 3.0 * free.first + 0.1)
        << "current free " << free.first << " A, squeezing " << blocked.first << " A";
    EXPECT_GT(blocked.second, 0.1) << "the obstacle stops some finger";
  }
}

// The station file's finger_couplings and integrator keys: read when valid, refused with the key
// named when not.
TEST(StationSimulator, StationFileFingerCouplingsAndIntegratorAreReadOrRefusedByName) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("at_station_file_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "config");
  fs::copy(kSource + "/config", dir / "config", fs::copy_options::recursive);
  const fs::path station = dir / "config/stations/avatar.yaml";
  std::string original;
  {
    std::ifstream in(station);
    original.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto loadWith = [&](const std::string& extra) {
    std::ofstream(station) << original << "\n" << extra << "\n";
    return StationSimulatorConfig::load(StationKind::kAvatar, dir.string(), kUrdf + "/avatar.urdf");
  };
  EXPECT_FALSE(loadWith("").finger_couplings);
  EXPECT_TRUE(loadWith("finger_couplings: true").finger_couplings);
  auto refusal = [&](const std::string& extra) {
    try {
      loadWith(extra);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal("finger_couplings: sometimes").find("finger_couplings"), std::string::npos)
      << refusal("finger_couplings: sometimes");
  // The station file sets integrator once already; a second key would be a YAML error, so the
  // original's line is replaced.
  const std::string key = "integrator: semi_explicit_euler";
  const std::size_t at = original.find(key);
  ASSERT_NE(at, std::string::npos);
  std::string bad = original;
  bad.replace(at, original.find('\n', at) - at, "integrator: runge_kutta");
  std::ofstream(station) << bad;
  try {
    StationSimulatorConfig::load(StationKind::kAvatar, dir.string(), kUrdf + "/avatar.urdf");
    ADD_FAILURE() << "an unknown integrator was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("runge_kutta"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// With finger_couplings each coupled hand joint is a body of its own on its coupling line: the
// fingers curl as the hands' linkages make them (the outer phalanx of a closing index finger
// turns with its channel), and the channels still reach their targets.
TEST(StationSimulator, FingerCouplingsKeepEachCoupledJointOnItsLineAsTheHandCloses) {
  struct Closed {
    std::vector<StationSimulator::CoupledJoint> right, left;
    double worst_channel_error_rad = 0.0;
    double worst_line_error_rad = 0.0;
    double thumb_index_m = 0.0;  // right hand: closest thumb tip sphere to an index tip sphere
    std::vector<Eigen::Vector3d> index_tips;  // right hand, in the palm frame
  };
  auto close = [](bool couplings) {
    StationSimulatorConfig c = avatarConfig();
    c.table_enabled = false;
    c.finger_couplings = couplings;
    StationSimulator sim(c);
    Closed r;
    std::array<Eigen::VectorXd, kNumSides> targets;
    for (Side side : {Side::kLeft, Side::kRight}) {
      const auto& channels = sim.fingerChannels(side);
      targets[static_cast<int>(side)].resize(static_cast<Eigen::Index>(channels.size()));
      for (std::size_t k = 0; k < channels.size(); ++k)
        targets[static_cast<int>(side)][static_cast<Eigen::Index>(k)] = 0.7;  // within all
    }
    const Vector7d q_right = sim.armState(Side::kRight).q, q_left = sim.armState(Side::kLeft).q;
    for (int k = 0; k < 1500; ++k) {
      sim.setFingerTargets(Side::kRight, targets[static_cast<int>(Side::kRight)]);
      sim.setFingerTargets(Side::kLeft, targets[static_cast<int>(Side::kLeft)]);
      const ArmState& sr = sim.armState(Side::kRight);
      const ArmState& sl = sim.armState(Side::kLeft);
      stepWith(sim, 300.0 * (q_left - sl.q) - 10.0 * sl.qd,
               300.0 * (q_right - sr.q) - 10.0 * sr.qd);
      for (Side side : {Side::kLeft, Side::kRight})
        for (const auto& j : sim.coupledJoints(side))
          r.worst_line_error_rad =
              std::max(r.worst_line_error_rad, std::abs(j.q_rad - j.q_line_rad));
    }
    for (Side side : {Side::kLeft, Side::kRight})
      for (const FingerChannelState& f : sim.fingerChannels(side))
        r.worst_channel_error_rad =
            std::max(r.worst_channel_error_rad, std::abs(f.position_rad - f.target_rad));
    r.right = sim.coupledJoints(Side::kRight);
    r.left = sim.coupledJoints(Side::kLeft);
    const auto tips = sim.fingerTipsInWorld(Side::kRight);
    const auto& names = sim.fingerChannelNames(Side::kRight);
    const Eigen::Isometry3d world_palm =
        sim.poseWorldBase(Side::kRight) * sim.armState(Side::kRight).pose_base_hand;
    r.thumb_index_m = 1e9;
    for (const auto& a : tips) {
      if (names[static_cast<std::size_t>(a.channel)].find("index") != std::string::npos)
        r.index_tips.push_back(world_palm.inverse() * a.centre_world);
      if (!a.thumb)
        continue;
      for (const auto& b : tips)
        if (names[static_cast<std::size_t>(b.channel)].find("index") != std::string::npos)
          r.thumb_index_m = std::min(r.thumb_index_m, (a.centre_world - b.centre_world).norm());
    }
    return r;
  };
  const Closed rigid = close(false);
  const Closed coupled = close(true);
  std::printf(
      "FIGURE: every channel closed to 0.7 rad: coupled joints right %zu, left %zu, "
      "off their lines by at most %.2e rad; channels within %.4f rad of their targets "
      "(rigid channels: %.4f); thumb tip to index tip %.1f mm (rigid channels: %.1f mm)\n",
      coupled.right.size(), coupled.left.size(), coupled.worst_line_error_rad,
      coupled.worst_channel_error_rad, rigid.worst_channel_error_rad, 1e3 * coupled.thumb_index_m,
      1e3 * rigid.thumb_index_m);
  EXPECT_TRUE(rigid.right.empty());
  EXPECT_EQ(coupled.right.size(), 8u);  // SVH: 20 joints, 9 channels, 3 cross-finger couplings
  EXPECT_EQ(coupled.left.size(), 4u);   // SIH: 11 joints, 5 channels, the pinky on the ring
  EXPECT_LT(coupled.worst_line_error_rad, 0.01);  // the elastic linkages, accelerating fingers
  EXPECT_LT(coupled.worst_channel_error_rad, 0.05);
  // The index finger's outer phalanx turned with its channel: 1.045 * 0.7 = 0.73 rad.
  bool index_tip_curled = false;
  for (const auto& j : coupled.right)
    if (j.name.find("index_tip") != std::string::npos)
      index_tip_curled = j.q_rad > 0.6;
  EXPECT_TRUE(index_tip_curled);
  // And its tip sphere is somewhere else than on the straight outer phalanx: it sits 13.5 mm
  // beyond the tip joint, turned by 0.73 rad, 9.6 mm.
  ASSERT_EQ(rigid.index_tips.size(), coupled.index_tips.size());
  ASSERT_FALSE(coupled.index_tips.empty());
  double moved_m = 0.0;
  for (std::size_t k = 0; k < rigid.index_tips.size(); ++k)
    moved_m = std::max(moved_m, (rigid.index_tips[k] - coupled.index_tips[k]).norm());
  EXPECT_GT(moved_m, 0.008) << "the index tip moved " << moved_m << " m";
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
