// Scenario files: every shipped scenario parses, a bad field is named with its line, and the
// intended motion is interpolated as documented.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/workspace_analysis.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;

TEST(Scenario, EveryShippedScenarioParsesAndScriptsBothHands) {
  const char* names[] = {"free_motion", "vase_place_harsh", "waving",
                         "high_five",   "lower_arm_rest",   "peg_in_hole",
                         "handshake",   "puzzle",           "explore_artifact"};
  for (const char* name : names) {
    const Scenario s = Scenario::fromFile(kSource + "/config/scenarios/" + name + ".yaml");
    EXPECT_EQ(s.name(), name);
    EXPECT_GT(s.durationS(), 5.0) << name;
    for (Side side : {Side::kLeft, Side::kRight}) {
      ASSERT_GE(s.keyframes(side).size(), 2u) << name << " " << toString(side);
      // Hands stay in a seated operator's reach (torso frame).
      for (const HandKeyframe& k : s.keyframes(side)) {
        EXPECT_LT(k.position_torso_hand.norm(), 0.85) << name;
        EXPECT_GT(k.position_torso_hand.x(), 0.2) << name;
      }
    }
  }
  const Scenario vase = Scenario::fromFile(kSource + "/config/scenarios/vase_place_harsh.yaml");
  ASSERT_NE(vase.object("vase"), nullptr);
  EXPECT_NEAR(vase.object("vase")->pose_torso_object.translation().z(), -0.35, 1e-9);
}

// Every shipped scenario starts and ends with both hands at the operator's home pose
// (config/stations/operator.yaml home_hand), open: the hour-long run cycles them back to back, and
// a scenario that ended elsewhere made the next one's start a step of the person's intent (the
// vase task ended with the hand raised and turned 90 deg: the avatar's wrist hit its velocity
// limit 29 ms into the next scenario, every cycle).
TEST(Scenario, EveryShippedScenarioStartsAndEndsAtTheOperatorsHome) {
  const char* names[] = {"free_motion", "vase_place_harsh", "waving",
                         "high_five",   "lower_arm_rest",   "peg_in_hole",
                         "handshake",   "puzzle",           "explore_artifact"};
  const std::string station = kSource + "/config/stations/operator.yaml";
  for (const char* name : names) {
    const Scenario s = Scenario::fromFile(kSource + "/config/scenarios/" + name + ".yaml");
    for (Side side : {Side::kLeft, Side::kRight}) {
      const Eigen::Isometry3d home =
          readStationPose(station, {"home_hand", toString(side)}).poseTorsoBase();
      const std::vector<HandKeyframe>& k = s.keyframes(side);
      for (const HandKeyframe* f : {&k.front(), &k.back()}) {
        SCOPED_TRACE(std::string(name) + " " + toString(side) +
                     (f == &k.front() ? " first" : " last"));
        EXPECT_LT((f->position_torso_hand - home.translation()).norm(), 1e-3);
        EXPECT_LT(Eigen::AngleAxisd(f->orientation_torso_hand.toRotationMatrix().transpose() *
                                    home.linear())
                      .angle(),
                  1e-3);
        for (double c : f->finger_closure)
          EXPECT_EQ(c, 0.0);
      }
    }
  }
}

// Consecutive keyframes 180 deg apart (the shipped waving and high five had them: palm down at
// home to palm back, raised) leave the turn's direction to rounding; they are refused with the
// keyframe named, and 140 deg is taken.
TEST(Scenario, AKeyframeTurnOfUndefinedDirectionIsRefused) {
  auto turn = [](const char* yaw_rad) {
    return std::string(
               "name: turn\n"
               "duration_s: 4.0\n"
               "hands:\n"
               "  right:\n"
               "    - {t: 0.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0]}\n"
               "    - {t: 2.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, ") +
           yaw_rad + "]}\n";
  };
  try {
    Scenario::fromYaml(turn("3.1416"), "turn.yaml");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("turn.yaml:6:"), std::string::npos) << what;
    EXPECT_NE(what.find("hands.right[1].rpy"), std::string::npos) << what;
    EXPECT_NE(what.find("turns the hand by 180"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(Scenario::fromYaml(turn("2.4435"), "turn.yaml"));  // 140 deg
}

TEST(Scenario, BadFieldIsNamedWithItsLine) {
  const std::string text =
      "name: broken\n"
      "duration_s: 4.0\n"
      "hands:\n"
      "  right:\n"
      "    - {t: 0.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0]}\n"
      "    - {t: 1.0, position: [0.4, -0.2], rpy: [0, 0, 0]}\n";
  try {
    Scenario::fromYaml(text, "broken.yaml");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("broken.yaml:6:"), std::string::npos) << what;
    EXPECT_NE(what.find("hands.right[1].position"), std::string::npos) << what;
  }
  const std::string typo =
      "name: typo\n"
      "duration_s: 4.0\n"
      "hands:\n"
      "  left:\n"
      "    - {t: 0.0, position: [0.4, 0.2, -0.3], rpy: [0, 0, 0], fingres: 0.5}\n";
  try {
    Scenario::fromYaml(typo, "typo.yaml");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("typo.yaml:5:"), std::string::npos) << what;
    EXPECT_NE(what.find("hands.left[0].fingres"), std::string::npos) << what;
    EXPECT_NE(what.find("unknown field"), std::string::npos) << what;
  }
  const std::string order =
      "name: order\n"
      "duration_s: 4.0\n"
      "hands:\n"
      "  right:\n"
      "    - {t: 2.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0]}\n"
      "    - {t: 1.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0]}\n";
  EXPECT_THROW(Scenario::fromYaml(order, "order.yaml"), ScenarioError);
  const std::string closure =
      "name: closure\n"
      "duration_s: 4.0\n"
      "hands:\n"
      "  right:\n"
      "    - {t: 0.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0], fingers: 1.5}\n";
  try {
    Scenario::fromYaml(closure, "closure.yaml");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("closure.yaml:5:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fingers"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Scenario::fromYaml("name: x\nhands: {}\n", "missing.yaml"), ScenarioError);
}

TEST(Scenario, SmoothInterpolationStartsAndEndsAtRestAndPassesTheMidpoint) {
  const std::string text =
      "name: line\n"
      "duration_s: 3.0\n"
      "hands:\n"
      "  right:\n"
      "    - {t: 1.0, position: [0.4, -0.2, -0.3], rpy: [0, 0, 0], fingers: 0.0}\n"
      "    - {t: 2.0, position: [0.6, -0.2, -0.1], rpy: [0, 0, 1.0], fingers: 1.0}\n";
  const Scenario s = Scenario::fromYaml(text, "line.yaml");
  EXPECT_FALSE(s.sample(Side::kLeft, 1.5).scripted);
  const IntendedHand before = s.sample(Side::kRight, 0.5);
  EXPECT_TRUE(before.pose_torso_hand.translation().isApprox(Eigen::Vector3d(0.4, -0.2, -0.3)));
  const IntendedHand start = s.sample(Side::kRight, 1.0);
  EXPECT_LT(start.linear_velocity_in_torso.norm(), 1e-12);
  const IntendedHand mid = s.sample(Side::kRight, 1.5);
  EXPECT_TRUE(mid.pose_torso_hand.translation().isApprox(Eigen::Vector3d(0.5, -0.2, -0.2), 1e-12));
  EXPECT_NEAR(mid.finger_closure[2], 0.5, 1e-12);
  // Minimum-jerk peak speed: 1.875 x the mean speed.
  EXPECT_NEAR(mid.linear_velocity_in_torso.norm(), 1.875 * std::sqrt(0.08), 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.pose_torso_hand.linear()).angle(), 0.5, 1e-9);
  EXPECT_NEAR(mid.angular_velocity_in_torso.z(), 1.875, 1e-9);
  // The reported velocity is the derivative of the pose.
  const double h = 1e-6;
  const Eigen::Vector3d numeric = (s.sample(Side::kRight, 1.3 + h).pose_torso_hand.translation() -
                                   s.sample(Side::kRight, 1.3 - h).pose_torso_hand.translation()) /
                                  (2 * h);
  EXPECT_TRUE(numeric.isApprox(s.sample(Side::kRight, 1.3).linear_velocity_in_torso, 1e-6));
  const IntendedHand end = s.sample(Side::kRight, 2.5);
  EXPECT_TRUE(end.pose_torso_hand.translation().isApprox(Eigen::Vector3d(0.6, -0.2, -0.1)));
  EXPECT_NEAR(end.finger_closure[0], 1.0, 1e-12);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
