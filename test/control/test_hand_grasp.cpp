// Grasping the vase through both stations (paper section 4.2): the operator's simulated human
// closes the glove, the avatar hand controller maps the readings onto the right Schunk SVH,
// whose motor currents switch the glove brakes that stop the human's fingers. Two
// StationSimulators stepped 1 ms at a time in lockstep, the glove sample and the brakes
// crossing between them each tick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <sstream>
#include <string>
#include <vector>

#include "avatar_telemanip/control/avatar_hand_controller.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "hand_mappings.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr std::int64_t kNsPerTick = 1000000;

// Phases [s].
constexpr double kCloseStartS = 0.3, kCloseEndS = 2.3;  // glove 0 -> 1
constexpr double kLiftStartS = 2.5, kLiftEndS = 3.5;    // arm up 0.10 m
constexpr double kLowerStartS = 3.7, kLowerEndS = 4.7;  // and down again
constexpr double kOpenStartS = 4.8, kOpenEndS = 5.3;    // glove 1 -> 0
constexpr double kEndS = 5.6;
constexpr double kLiftM = 0.10;  // [m]
// The link between the stations delays each message by this many ticks, each way.
constexpr std::size_t kLinkDelayTicks = 5;

Eigen::Isometry3d poseXyzRpy(const Eigen::Vector3d& xyz, double roll, double pitch, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = xyz;
  return p;
}

double smoothStep(double t, double t0, double t1) {
  const double s = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

/// A joint PD toward a set point (the robot adds gravity) [Nm].
Vector7d jointHold(const ArmState& s, const Vector7d& q_set) {
  Vector7d kp, kd;
  kp << 500, 500, 500, 500, 150, 100, 50;  // [Nm/rad]
  kd << 25, 25, 25, 25, 6, 4, 2;           // [Nms/rad]
  return (kp.array() * (q_set - s.q).array() - kd.array() * s.qd.array()).matrix();
}

/// The operator's scenario: the right hand stays where it is, its fingers close and open.
std::string operatorScenario(const Eigen::Isometry3d& pose_torso_hand) {
  const Eigen::Vector3d p = pose_torso_hand.translation();
  const Eigen::Vector3d ypr = pose_torso_hand.linear().eulerAngles(2, 1, 0);
  std::ostringstream y;
  y.precision(9);
  auto key = [&](double t, double fingers) {
    y << "    - {t: " << t << ", position: [" << p.x() << ", " << p.y() << ", " << p.z()
      << "], rpy: [" << ypr[2] << ", " << ypr[1] << ", " << ypr[0] << "], fingers: " << fingers
      << "}\n";
  };
  y << "name: glove_grasp\nduration_s: " << kEndS << "\ninterpolation: linear\nhands:\n  right:\n";
  key(0.0, 0.0);
  key(kCloseStartS, 0.0);
  key(kCloseEndS, 1.0);
  key(kOpenStartS, 1.0);
  key(kOpenEndS, 0.0);
  key(kEndS, 0.0);
  return y.str();
}

std::string figure(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

struct FingerLog {
  double crossing_s = -1.0;          // finger current first above the brake threshold [s]
  double brake_applied_s = -1.0;     // operator glove brake first on [s]
  double glove_at_crossing_rad = 0;  // human's finger flexion (MCP) at the crossing [rad]
  double glove_max_braked_rad = 0;   // largest flexion while first braked [rad]
  double first_release_s = -1.0;     // the first brake off after it came on [s]
  int engagements = 0;               // brake on events before the opening
  double brake_released_s = -1.0;    // brake off after the opening started [s]
  bool was_applied = false;
};

TEST(HandGrasp, BrakesStopTheHumansFingersAtContactAndTheVaseIsHeldLiftedAndReleased) {
  // --- the avatar: the vase on the table, the right hand beside it (the side grasp of the
  // paper's vase scenario, config/scenarios/vase_place_harsh.yaml: palm toward the midline,
  // fingers forward, thumb up).
  StationSimulatorConfig avatar_config =
      StationSimulatorConfig::load(StationKind::kAvatar, kSource, kUrdf + "/avatar.urdf");
  avatar_config.objects.clear();
  for (const WorldObject& o : defaultWorldObjects())
    if (o.name == "vase")
      avatar_config.objects.push_back(o);
  ASSERT_EQ(avatar_config.objects.size(), 1u);
  StationSimulator avatar(avatar_config);
  const Side side = Side::kRight;
  ArmModel model =
      ArmModel::fromFile(kUrdf + "/avatar.urdf", "avatar/right/link0", "avatar/right/hand");
  InverseKinematics ik(model);
  const Eigen::Isometry3d X_base_torso =
      avatar.poseWorldBase(side).inverse() * avatar.poseWorldTorso();
  const Eigen::Isometry3d pose_torso_grasp =
      poseXyzRpy(Eigen::Vector3d(0.41, -0.32, -0.27), -M_PI / 2, 0.0, 0.0);
  Eigen::Isometry3d pose_torso_lift = pose_torso_grasp;
  pose_torso_lift.translation().z() += kLiftM;
  Eigen::VectorXd q_grasp(7), q_lift(7);
  const Eigen::VectorXd home = avatar.armState(side).q;
  ASSERT_TRUE(ik.solve(X_base_torso * pose_torso_grasp, home, q_grasp).converged);
  ASSERT_TRUE(ik.solve(X_base_torso * pose_torso_lift, q_grasp, q_lift).converged);
  avatar.resetArms({avatar.armState(Side::kLeft).q, Vector7d(q_grasp)});
  const int vase = 0;
  const Eigen::Isometry3d vase_in_world =
      avatar.poseWorldTorso() * poseXyzRpy(Eigen::Vector3d(0.45, -0.25, -0.35), 0, 0, 0);
  avatar.setObjectPoseInWorld(vase, vase_in_world);

  // --- the operator: the human holds the right glove still and closes the fingers.
  StationSimulatorConfig operator_config =
      StationSimulatorConfig::load(StationKind::kOperator, kSource, kUrdf + "/operator.urdf");
  StationSimulator op(operator_config);
  const Eigen::Isometry3d op_torso_hand =
      op.poseWorldTorso().inverse() * op.poseWorldBase(side) * op.armState(side).pose_base_hand;
  const Scenario scenario = Scenario::fromYaml(operatorScenario(op_torso_hand), "glove_grasp");
  op.setScenario(&scenario);
  const std::array<Vector7d, kNumSides> op_home{op.armState(Side::kLeft).q,
                                                op.armState(Side::kRight).q};

  // --- the hand controllers.
  const control::HandMapping mapping = control::svhMapping();
  std::vector<std::string> mapped;
  for (const control::HandChannel& c : mapping.channelList())
    mapped.push_back(c.name);
  ASSERT_EQ(avatar.fingerChannelNames(side), mapped);
  control::AvatarHandParameters hand_parameters;
  control::AvatarHandController hand(mapping, hand_parameters);
  control::OperatorHandController glove;

  const int n = mapping.channels();
  Eigen::VectorXd position(n), current(n);
  std::array<FingerLog, kNumFingers> log{};
  bool touched = false;  // the hand touched the vase
  double vase_z0 = avatar.objectPoseInWorld(vase).translation().z();
  double lifted_m = 0.0, hand_lifted_m = 0.0;
  bool held_throughout_lift = true;
  unsigned brakes_at_end = 0xff;
  double max_free_current_a = 0.0;  // before any contact [A]
  const double hand_z0 = (avatar.poseWorldBase(side) * avatar.poseBaseHand(side)).translation().z();
  std::deque<control::GloveSample> glove_link;
  std::deque<control::BrakeSample> brake_link;
  const int ticks = static_cast<int>(kEndS * 1000.0 + 0.5);
  for (int k = 0; k < ticks; ++k) {
    const double t = k * 1e-3;
    // Operator tick: apply the brakes, step, read the glove.
    op.setGloveBrakes(side, glove.update(k * kNsPerTick));
    for (Side s : {Side::kLeft, Side::kRight})
      op.arm(s).setTorqueCommand(jointHold(op.armState(s), op_home[static_cast<int>(s)]));
    op.step();
    control::GloveSample sample;
    const GloveReadings readings = op.gloveReadings(side);
    sample.assign(readings.data(), readings.size());
    sample.stamp_ns = static_cast<std::int64_t>(std::llround(op.timeS() * 1e9));
    sample.sequence = static_cast<std::uint64_t>(k + 1);
    glove_link.push_back(sample);
    if (glove_link.size() > kLinkDelayTicks) {
      hand.submitGlove(glove_link.front());
      glove_link.pop_front();
    }

    // Avatar tick: the controller answers the hand state, the arm holds or lifts.
    const auto& channels = avatar.fingerChannels(side);
    for (int c = 0; c < n; ++c) {
      position[c] = channels[c].position_rad;
      current[c] = channels[c].current_a;
    }
    const std::int64_t avatar_now_ns =
        static_cast<std::int64_t>(std::llround(avatar.timeS() * 1e9)) + kNsPerTick;
    avatar.setFingerTargets(side, hand.update(avatar_now_ns, position, current));
    const double lift =
        smoothStep(t, kLiftStartS, kLiftEndS) - smoothStep(t, kLowerStartS, kLowerEndS);
    const Vector7d q_set = q_grasp + lift * (q_lift - q_grasp);
    avatar.arm(Side::kLeft)
        .setTorqueCommand(jointHold(avatar.armState(Side::kLeft), avatar_config.home_q[0]));
    avatar.arm(side).setTorqueCommand(jointHold(avatar.armState(side), q_set));
    avatar.step();

    // The brakes travel back to the operator with the avatar's stamp.
    control::BrakeSample brakes;
    brakes.brake = hand.brakes();
    brakes.stamp_ns = avatar_now_ns;
    brake_link.push_back(brakes);
    if (brake_link.size() > kLinkDelayTicks) {
      glove.submitBrakes(brake_link.front());
      brake_link.pop_front();
    }

    // Bookkeeping.
    const auto& finger_current = hand.handBrakes().fingerCurrentsA();
    if (!touched && avatar.handContactForceInWorld(side).norm() > 0.05)
      touched = true;
    if (!touched)
      max_free_current_a = std::max(max_free_current_a, finger_current.maxCoeff());
    const std::array<bool, kNumFingers>& applied = glove.brakes();
    for (int f = 0; f < kNumFingers; ++f) {
      FingerLog& l = log[f];
      const double flexion = op.gloveReadings(side)[control::gloveIndex(f, 1)];
      if (l.crossing_s < 0.0 && finger_current[f] > hand_parameters.brake_on_current_a[f]) {
        l.crossing_s = t;
        l.glove_at_crossing_rad = flexion;
      }
      if (l.brake_applied_s < 0.0 && applied[f])
        l.brake_applied_s = t;
      if (applied[f] && !l.was_applied && t < kOpenStartS)
        ++l.engagements;
      if (!applied[f] && l.was_applied && l.first_release_s < 0.0)
        l.first_release_s = t;
      l.was_applied = applied[f];
      // The brake holds the finger where it was at contact while the contact lasts; when the
      // object moves away (the other fingers push it) the finger may close on and brake again.
      if (applied[f] && t < kOpenStartS && l.first_release_s < 0.0)
        l.glove_max_braked_rad = std::max(l.glove_max_braked_rad, flexion);
      if (t >= kOpenStartS && l.brake_applied_s >= 0.0 && l.brake_released_s < 0.0 && !applied[f])
        l.brake_released_s = t;
    }
    if (t >= kLiftEndS && t < kLowerStartS) {
      lifted_m = std::max(lifted_m, avatar.objectPoseInWorld(vase).translation().z() - vase_z0);
      hand_lifted_m = std::max(
          hand_lifted_m,
          (avatar.poseWorldBase(side) * avatar.poseBaseHand(side)).translation().z() - hand_z0);
    }
    if (t >= kLiftStartS && t < kLowerEndS &&
        avatar.objectGraspedBy(vase) != static_cast<int>(side))
      held_throughout_lift = false;
    if (k == ticks - 1)
      brakes_at_end = hand.brakeMask();
  }

  // Before any contact the free fingers draw far less than the threshold: no false brake.
  std::printf("FIGURE: link delay %zu ms each way\n", kLinkDelayTicks);
  std::printf("FIGURE: largest finger current before contact %.3f A (brake on above %.2f A)\n",
              max_free_current_a, hand_parameters.brake_on_current_a[1]);
  EXPECT_LT(max_free_current_a, 0.5 * hand_parameters.brake_on_current_a[1]);
  int fingers_in_contact = 0;
  bool thumb_in_contact = false;
  for (int f = 0; f < kNumFingers; ++f) {
    const FingerLog& l = log[f];
    if (l.crossing_s < 0.0)
      continue;  // this finger did not press on the vase
    ++fingers_in_contact;
    thumb_in_contact = thumb_in_contact || f == 0;
    const double delay_ms = (l.brake_applied_s - l.crossing_s) * 1e3;
    const double overshoot_deg = (l.glove_max_braked_rad - l.glove_at_crossing_rad) * kRadToDeg;
    std::printf(
        "FIGURE: finger %d: current above threshold at %.3f s, glove brake on %.0f ms later; "
        "human finger (flexion, glove joint 1) at %.2f deg then, stops at %.2f deg (%.2f deg "
        "beyond); brake on %d time(s) before the opening, off %.0f ms after it starts\n",
        f, l.crossing_s, delay_ms, l.glove_at_crossing_rad * kRadToDeg,
        l.glove_max_braked_rad * kRadToDeg, overshoot_deg, l.engagements,
        (l.brake_released_s - kOpenStartS) * 1e3);
    ASSERT_GE(l.brake_applied_s, 0.0) << "finger " << f << ": brake never applied";
    EXPECT_LE(delay_ms, 20.0) << "finger " << f;
    EXPECT_LT(std::abs(overshoot_deg), 2.0) << "finger " << f;
    EXPECT_GE(l.brake_released_s, kOpenStartS) << "finger " << f << ": not released on opening";
    EXPECT_LT(l.brake_released_s, kEndS) << "finger " << f;
    RecordProperty("finger" + std::to_string(f) + "_brake_delay_ms", figure(delay_ms));
    RecordProperty("finger" + std::to_string(f) + "_overshoot_deg", figure(overshoot_deg));
  }
  EXPECT_TRUE(thumb_in_contact);
  EXPECT_GE(fingers_in_contact, 3) << "thumb and at least two fingers grasp the vase";
  std::printf(
      "FIGURE: vase lifted %.3f m with the hand's %.3f m (arm command %.2f m), held "
      "throughout the lift: %s; brakes after opening: 0x%x\n",
      lifted_m, hand_lifted_m, kLiftM, held_throughout_lift ? "yes" : "no", brakes_at_end);
  EXPECT_TRUE(held_throughout_lift);
  EXPECT_GT(lifted_m, 0.07);
  EXPECT_LT(std::abs(lifted_m - hand_lifted_m), 0.01) << "the vase moves with the hand";
  EXPECT_EQ(brakes_at_end, 0u);
  EXPECT_EQ(glove.brakes(), (std::array<bool, kNumFingers>{}));
  RecordProperty("vase_lift_m", figure(lifted_m));
}

TEST(HandGrasp, HandFilesAndDefaultMappingsAgreeOnWhichBrakeEachChannelDrives) {
  // The simulator reads config/hands/*.yaml (brake_fingers, else fingers); the controllers use
  // HandMapping's defaults. The SVH's finger_spread motor drives no brake in both.
  StationSimulatorConfig config =
      StationSimulatorConfig::load(StationKind::kAvatar, kSource, kUrdf + "/avatar.urdf");
  config.objects.clear();
  StationSimulator sim(config);
  const std::array<std::pair<Side, control::HandMapping>, 2> hands{
      {{Side::kRight, control::svhMapping()},
       {Side::kLeft, control::sihMapping()}}};
  for (const auto& [side, mapping] : hands) {
    const auto& names = sim.fingerChannelNames(side);
    const auto& fingers = sim.fingerChannelFingers(side);
    ASSERT_EQ(static_cast<int>(names.size()), mapping.channels());
    for (int c = 0; c < mapping.channels(); ++c) {
      const control::HandChannel& ch = mapping.channel(c);
      EXPECT_EQ(names[c], ch.name);
      std::vector<int> expected;
      if (ch.finger >= 0)
        expected.push_back(ch.finger);
      expected.insert(expected.end(), ch.extra_brake_fingers.begin(), ch.extra_brake_fingers.end());
      EXPECT_EQ(fingers[c], expected) << ch.name;
    }
  }
  const control::HandMapping svh = control::svhMapping();
  EXPECT_TRUE(sim.fingerChannelFingers(Side::kRight)[svh.channelIndex("finger_spread")].empty());
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
