// The hands in the whole system (system::TeleopSystem, with the hand controllers of the AvatarHand
// and OperatorHand nodelets and their configured parameters), in the vase task of
// config/scenarios/vase_place_harsh.yaml: the operator's simulated human closes the glove, the
// avatar's right SVH follows; a finger whose motor current crosses its threshold gets its glove
// brake within 20 ms (+ the link delay) and the human's finger stops; the hand opens again and
// the brakes are released. The grasp and the lift of the vase are asserted when the arm reaches
// the pre-grasp pose (no reflex stop before the end of the lift); every reflex stop is printed
// with its time, reason and contact forces. A link cut holds the avatar fingers and releases the
// glove brakes within the timeouts.
//
// Figures are printed as FIGURE lines.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/teleop_system.h"
#include "teleop_test_support.h"

namespace avatar_telemanip {
namespace system {
namespace {

using test::baseConfig;
using test::kSource;
using test::kUrdf;
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kLeadInS = 3.5;  // tare 0.2 s + fade 3 s + margin
constexpr Side kSide = Side::kRight;
constexpr int kFingers = control::kGloveFingers;

// Phases of vase_place_harsh.yaml, right hand [s of scenario time]: the fingers close 0 -> 0.8
// from 4 to 5 s, the hand rises 0.17 m from 5 to 6.5 s, the fingers open from 11 to 12 s.
constexpr double kCloseStartS = 4.0, kCloseEndS = 5.0;
constexpr double kLiftEndS = 6.5;
constexpr double kOpenStartS = 11.0, kOpenEndS = 12.0;
constexpr double kIntendedClosure = 0.8;

plant::Scenario vaseScenario() {
  return plant::Scenario::fromFile(kSource + "/config/scenarios/vase_place_harsh.yaml");
}

int objectIndex(const plant::StationSimulator& station, const std::string& name) {
  for (int i = 0; i < station.objectCount(); ++i)
    if (station.objectName(i) == name)
      return i;
  return -1;
}

double handHeightM(const plant::StationSimulator& avatar) {
  return (avatar.poseWorldBase(kSide) * avatar.poseBaseHand(kSide)).translation().z();
}

/// The human's flexion of a finger as the glove reads it (MCP, glove joint 1) [rad].
double gloveFlexionRad(const plant::StationSimulator& op, int finger) {
  return op.gloveReadings(kSide)[control::gloveIndex(finger, 1)];
}

/// Prints (and records) every transition of either avatar arm into a reflex stop.
class ReflexLog {
 public:
  void update(const TeleopSystem& s, double t_s) {
    for (int i = 0; i < kNumSides; ++i) {
      const Side side = static_cast<Side>(i);
      const plant::ArmState& arm = s.avatarStation().armState(side);
      if (arm.mode == plant::ArmMode::kReflex && !in_reflex_[i]) {
        stops_.push_back(t_s);
        std::printf(
            "FIGURE: %s avatar arm: reflex stop at t = %.3f s of the task (%s, joint/axis %d); "
            "hand contact %.1f N, lower-arm contact %.1f N\n",
            plant::toString(side), t_s, plant::toString(arm.reflex_reason), arm.reflex_joint,
            s.avatarStation().handContactForceInWorld(side).norm(),
            s.avatarStation().armLinkContactForceInWorld(side).norm());
      }
      in_reflex_[i] = arm.mode == plant::ArmMode::kReflex;
    }
  }
  /// Number of stops that began in [from_s, to_s).
  int stopsIn(double from_s, double to_s) const {
    return static_cast<int>(std::count_if(stops_.begin(), stops_.end(),
                                          [&](double t) { return t >= from_s && t < to_s; }));
  }

 private:
  std::array<bool, kNumSides> in_reflex_{};
  std::vector<double> stops_;
};

TEST(TeleopHands, HandParametersAreTheNodeletsAndAnInvalidOneIsNamed) {
  // With hands_from_nodelet_config the values of config/nodelets/*.yaml replace the fields.
  TeleopSystemConfig c = baseConfig();
  const int right = static_cast<int>(kSide);
  c.avatar_hand[right].comm_timeout_s = 0.5;
  c.operator_hand[right].timeout_s = 0.5;
  {
    const plant::Scenario none = plant::Scenario::fromYaml(
        "name: none\nduration_s: 1.0\nhands:\n  right:\n    - {t: 0.0, position: [0.4, -0.2, "
        "-0.3], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}\n",
        "none");
    TeleopSystem s(c, &none);
    EXPECT_EQ(s.config().avatar_hand[right].comm_timeout_s, 0.1);  // avatar.yaml right_hand
    EXPECT_EQ(s.config().operator_hand[right].timeout_s, 0.1);     // operator.yaml right_hand
    EXPECT_EQ(s.avatarHand(kSide).parameters().brake_on_current_a[1], 0.3);
  }
  // Without it the fields are used as given, and validated.
  c.hands_from_nodelet_config = false;
  c.avatar_hand[right].brake_off_current_a[2] = 1.0;  // above its on threshold
  try {
    TeleopSystem s(c);
    FAIL() << "an off threshold above the on threshold was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("right hand"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("brake_off_current_a[2]"), std::string::npos) << e.what();
  }
}

struct FingerLog {
  double crossing_s = -1.0;         // current above the brake threshold, first time in the task [s]
  double avatar_brake_s = -1.0;     // the avatar's brake decision on [s]
  double glove_brake_s = -1.0;      // the brake on at the glove [s]
  double closure_at_brake = 0.0;    // the human's finger closure then [0..1]
  double flexion_at_brake_rad = 0;  // and its glove flexion reading [rad]
  double max_flexion_braked_rad = 0;  // largest flexion while braked, before the opening [rad]
  double released_s = -1.0;           // glove brake off after the opening started [s]
};

/// Channel positions of the avatar hand on kSide, in the mapping's channel order [rad].
void channelPositions(const TeleopSystem& s, Eigen::VectorXd& q) {
  const control::HandMapping& mapping = s.handMapping(kSide);
  const std::vector<std::string>& names = s.avatarStation().fingerChannelNames(kSide);
  const auto& channels = s.avatarStation().fingerChannels(kSide);
  for (int c = 0; c < mapping.channels(); ++c)
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == mapping.channel(c).name)
        q[c] = channels[k].position_rad;
}

TEST(TeleopHands, VaseTaskHandFollowsTheGloveBrakesWithin20msOfContactAndOpensFree) {
  const plant::Scenario scenario = vaseScenario();
  const TeleopSystemConfig config = baseConfig();
  TeleopSystem s(config, &scenario);
  s.setScenario(&scenario, kLeadInS);
  const plant::StationSimulator& avatar = s.avatarStation();
  const plant::StationSimulator& op = s.operatorStation();
  const control::AvatarHandController& hand = s.avatarHand(kSide);
  const control::AvatarHandParameters& hp = s.config().avatar_hand[static_cast<int>(kSide)];
  const control::HandMapping& mapping = s.handMapping(kSide);
  const int channels = mapping.channels();
  const int vase = objectIndex(avatar, "vase");
  ASSERT_GE(vase, 0);

  std::array<FingerLog, kFingers> log{};
  ReflexLog reflexes;
  int holding_ticks = 0;             // the avatar hand not following while the glove streams
  int unexplained_glove_brakes = 0;  // a glove brake on without the avatar's decision before it
  std::array<bool, kFingers> last_glove{};
  std::vector<std::array<bool, kFingers>> avatar_brakes_history;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(channels);
  double free_tracking_error_deg = 0.0;  // channels without a brake, end of the closing
  double closed_index_rad = 0.0;         // index proximal at the end of the closing
  double open_max_rad = 0.0;             // largest channel position after the opening
  double vase_z_at_close = 0.0, hand_z_at_close = 0.0;
  double vase_rise_m = 0.0, hand_rise_m = 0.0;
  bool grasped_at_lift_end = false;
  int brakes_after_open = -1;
  const int delay = config.delay_avatar_to_operator_ticks;
  const int ticks = static_cast<int>((kLeadInS + kOpenEndS + 0.5) / kControlPeriodS);
  for (int k = 0; k < ticks; ++k) {
    s.step();
    const double t = s.timeS() - kLeadInS;  // task time after this step
    reflexes.update(s, t);
    const SideRecord& r = s.record(kSide);
    avatar_brakes_history.push_back(r.brakes_avatar);
    if (t >= 0.0 && r.hand_holding)
      ++holding_ticks;
    const auto& current_a = hand.handBrakes().fingerCurrentsA();
    for (int f = 0; f < kFingers; ++f) {
      FingerLog& l = log[f];
      if (t >= 0.0 && l.crossing_s < 0.0 && current_a[f] > hp.brake_on_current_a[f])
        l.crossing_s = t;
      if (l.crossing_s >= 0.0 && l.avatar_brake_s < 0.0 && r.brakes_avatar[f])
        l.avatar_brake_s = t;
      if (l.crossing_s >= 0.0 && l.glove_brake_s < 0.0 && r.brakes_operator[f]) {
        l.glove_brake_s = t;
        l.closure_at_brake = op.human().fingerClosure(kSide)[f];
        l.flexion_at_brake_rad = gloveFlexionRad(op, f);
      }
      if (l.glove_brake_s >= 0.0 && t < kOpenStartS && r.brakes_operator[f])
        l.max_flexion_braked_rad = std::max(l.max_flexion_braked_rad, gloveFlexionRad(op, f));
      if (l.glove_brake_s >= 0.0 && t >= kOpenStartS && l.released_s < 0.0 && !r.brakes_operator[f])
        l.released_s = t;
      // A glove brake comes on only as the avatar's decision of `delay` ticks before arrives.
      if (r.brakes_operator[f] && !last_glove[f]) {
        const int sent = k - delay;
        if (sent < 0 || !avatar_brakes_history[static_cast<std::size_t>(sent)][f])
          ++unexplained_glove_brakes;
      }
      last_glove[f] = r.brakes_operator[f];
    }
    channelPositions(s, q);
    if (std::abs(t - (kCloseEndS + 0.3)) < 0.5 * kControlPeriodS) {
      for (int c = 0; c < channels; ++c) {
        const int f = mapping.channel(c).finger;
        if (f < 0 || !r.brakes_avatar[f])
          free_tracking_error_deg =
              std::max(free_tracking_error_deg, std::abs(q[c] - hand.targets()[c]) * kRadToDeg);
        if (mapping.channel(c).name == "index_proximal")
          closed_index_rad = q[c];
      }
    }
    if (t >= kOpenEndS + 0.3)
      open_max_rad = std::max(open_max_rad, q.maxCoeff());
    if (std::abs(t - kCloseEndS) < 0.5 * kControlPeriodS) {
      vase_z_at_close = avatar.objectPoseInWorld(vase).translation().z();
      hand_z_at_close = handHeightM(avatar);
    }
    const bool grasped = avatar.objectGraspedBy(vase) == static_cast<int>(kSide);
    if (t > kCloseEndS && t <= kLiftEndS) {
      vase_rise_m =
          std::max(vase_rise_m, avatar.objectPoseInWorld(vase).translation().z() - vase_z_at_close);
      hand_rise_m = std::max(hand_rise_m, handHeightM(avatar) - hand_z_at_close);
    }
    if (std::abs(t - kLiftEndS) < 0.5 * kControlPeriodS)
      grasped_at_lift_end = grasped;
    if (k == ticks - 1) {
      brakes_after_open = 0;
      for (int f = 0; f < kFingers; ++f)
        brakes_after_open += r.brakes_operator[f] ? 1 : 0;
    }
  }

  const double delay_ms = delay * kControlPeriodS * 1e3;
  int in_contact = 0;
  for (int f = 0; f < kFingers; ++f) {
    const FingerLog& l = log[f];
    if (l.crossing_s < 0.0) {
      std::printf("FIGURE: finger %d: current never above %.2f A in the task (no firm contact)\n",
                  f, hp.brake_on_current_a[f]);
      continue;
    }
    ++in_contact;
    ASSERT_GE(l.glove_brake_s, 0.0) << "finger " << f << ": the glove brake never came on";
    const double latency_ms = (l.glove_brake_s - l.crossing_s) * 1e3;
    const double beyond_deg = (l.max_flexion_braked_rad - l.flexion_at_brake_rad) * kRadToDeg;
    std::printf(
        "FIGURE: finger %d: current above %.2f A at t = %.3f s, avatar brake %.0f ms later, "
        "glove brake %.0f ms later (link %.0f ms); human finger closure %.3f then (intended "
        "%.1f), %.2f deg further while braked; glove brake off %.0f ms after the opening "
        "starts\n",
        f, hp.brake_on_current_a[f], l.crossing_s, (l.avatar_brake_s - l.crossing_s) * 1e3,
        latency_ms, delay_ms, l.closure_at_brake, kIntendedClosure, beyond_deg,
        (l.released_s - kOpenStartS) * 1e3);
    EXPECT_LE(latency_ms, 20.0 + delay_ms + 1e-6) << "finger " << f;
    EXPECT_LT(beyond_deg, 2.0) << "finger " << f << ": the human's finger went on closing";
    EXPECT_GE(l.released_s, kOpenStartS) << "finger " << f << ": not released by the opening";
  }
  std::printf(
      "FIGURE: vase task: avatar hand following the glove throughout (%d ticks holding); "
      "%.3f s after the closing the index (proximal) stands at %.1f deg, unbraked channels "
      "within %.2f deg of their targets; after the opening every channel below %.2f deg, %d "
      "glove brakes on; %d fingers in firm contact\n",
      holding_ticks, 0.3, closed_index_rad * kRadToDeg, free_tracking_error_deg,
      open_max_rad * kRadToDeg, brakes_after_open, in_contact);
  EXPECT_EQ(holding_ticks, 0);
  EXPECT_EQ(unexplained_glove_brakes, 0);
  EXPECT_GT(closed_index_rad * kRadToDeg, 20.0) << "the avatar hand did not close";
  EXPECT_LT(free_tracking_error_deg, 3.0);
  EXPECT_LT(open_max_rad * kRadToDeg, 3.0) << "the avatar hand did not open";
  EXPECT_EQ(brakes_after_open, 0);

  // The grasp and the lift need the arm at the pre-grasp pose when the fingers close: asserted
  // when no reflex stop kept it away.
  const int stops_before_lift_end = reflexes.stopsIn(-kLeadInS, kLiftEndS);
  std::printf(
      "FIGURE: vase %s by the right hand at the end of the lift; it rises %.3f m with the "
      "hand's %.3f m (%.1f to %.1f s); %d avatar reflex stops before the end of the lift\n",
      grasped_at_lift_end ? "held" : "not held", vase_rise_m, hand_rise_m, kCloseEndS, kLiftEndS,
      stops_before_lift_end);
  if (stops_before_lift_end == 0) {
    // The opposing thumb and the middle finger press on it above the brake current (measured);
    // the index and the rest touch below it. Each one pressing is checked above.
    EXPECT_GE(in_contact, 2) << "the thumb and a finger press on the vase";
    EXPECT_GE(log[0].crossing_s, 0.0) << "the thumb presses on the vase";
    EXPECT_TRUE(grasped_at_lift_end);
    EXPECT_GT(hand_rise_m, 0.05);
    EXPECT_GT(vase_rise_m, 0.05);
    EXPECT_LT(std::abs(vase_rise_m - hand_rise_m), 0.02) << "the vase moves with the hand";
  }
}

TEST(TeleopHands, LinkCutHoldsTheAvatarFingersAndReleasesTheGloveBrakesWithinTheTimeout) {
  // The link is cut for 0.4 s while the human closes the glove: the glove keeps closing, the
  // avatar hand must hold. For a brake to be on when the link goes, whether or not the hand
  // touches the vase, the thumb's thresholds are set low (the free thumb's holding current
  // wanders between about 0.005 and 0.08 A), and the cut begins at the first tick, 0.5 s or more
  // after the glove starts closing, that follows 50 ticks with a glove brake on throughout
  // (found by a first run without the cut: the simulation is deterministic, so the second run
  // is the same up to the cut); every other parameter is the nodelets' (the controllers'
  // defaults).
  constexpr double kCutEarliestS = kCloseStartS + 0.5;
  constexpr std::int64_t kCutTicks = 400;
  constexpr int kSteadyBrakeTicks = 50;
  const plant::Scenario scenario = vaseScenario();
  TeleopSystemConfig config = baseConfig();
  config.hands_from_nodelet_config = false;
  control::AvatarHandParameters& hp = config.avatar_hand[static_cast<int>(kSide)];
  hp.brake_on_current_a[0] = 0.04;
  hp.brake_off_current_a[0] = 0.01;
  const std::int64_t earliest =
      static_cast<std::int64_t>(std::llround((kLeadInS + kCutEarliestS) / kControlPeriodS));
  std::int64_t cut_start = -1;
  {
    TeleopSystem probe(config, &scenario);
    probe.setScenario(&scenario, kLeadInS);
    int steady = 0;
    for (std::int64_t k = 0; k < earliest + 3000 && cut_start < 0; ++k) {
      probe.step();
      bool any = false;
      for (int f = 0; f < kFingers; ++f)
        any = any || probe.record(kSide).brakes_operator[f];
      steady = any ? steady + 1 : 0;
      if (k + 1 >= earliest && steady >= kSteadyBrakeTicks)
        cut_start = k + 1;
    }
  }
  ASSERT_GE(cut_start, 0) << "no glove brake stayed on for " << kSteadyBrakeTicks
                          << " ticks within 3 s after the glove started closing";
  const std::int64_t cut_end = cut_start + kCutTicks;
  config.link_cuts = {{cut_start, cut_end}};
  TeleopSystem s(config, &scenario);
  s.setScenario(&scenario, kLeadInS);
  const plant::StationSimulator& op = s.operatorStation();
  const control::AvatarHandController& hand = s.avatarHand(kSide);
  const int side = static_cast<int>(kSide);
  const double comm_timeout_ms = s.config().avatar_hand[side].comm_timeout_s * 1e3;
  const double brake_timeout_ms = s.config().operator_hand[side].timeout_s * 1e3;
  const int channels = hand.channels();

  ReflexLog reflexes;
  int brakes_before_cut = 0;
  std::int64_t hold_tick = -1, release_tick = -1, follow_tick = -1;
  Eigen::VectorXd q_at_cut = Eigen::VectorXd::Zero(channels);
  Eigen::VectorXd last_target = Eigen::VectorXd::Zero(channels);  // of the last sample through
  Eigen::VectorXd q_at_hold = Eigen::VectorXd::Zero(channels);
  double drift_from_cut_deg = 0.0, drift_held_deg = 0.0;
  double beyond_last_target_deg = 0.0;    // outside [position at the cut, last target]
  double human_flexion_change_deg = 0.0;  // the human's index (glove reading) during the cut
  double flexion_at_cut_rad = 0.0;
  bool brake_during_release = false;
  const std::int64_t end = cut_end + 300;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(channels);
  for (std::int64_t k = 0; k < end; ++k) {
    s.step();
    const std::int64_t tick = k;  // the tick the controllers answered in this step
    reflexes.update(s, s.timeS() - kLeadInS);
    const SideRecord& r = s.record(kSide);
    channelPositions(s, q);
    if (tick == cut_start - 1) {
      for (int f = 0; f < kFingers; ++f)
        brakes_before_cut += r.brakes_operator[f] ? 1 : 0;
      q_at_cut = q;
      flexion_at_cut_rad = gloveFlexionRad(op, 1);
    }
    if (tick < cut_start)
      continue;
    // The last glove sample sent before the cut arrives delay_operator_to_avatar_ticks later.
    if (tick == cut_start + config.delay_operator_to_avatar_ticks - 1)
      last_target = hand.targets();
    if (tick < cut_end) {
      if (tick >= cut_start + config.delay_operator_to_avatar_ticks - 1) {
        for (int c = 0; c < channels; ++c) {
          const double lo = std::min(q_at_cut[c], last_target[c]);
          const double hi = std::max(q_at_cut[c], last_target[c]);
          beyond_last_target_deg =
              std::max(beyond_last_target_deg, std::max(lo - q[c], q[c] - hi) * kRadToDeg);
        }
      }
      drift_from_cut_deg =
          std::max(drift_from_cut_deg, (q - q_at_cut).cwiseAbs().maxCoeff() * kRadToDeg);
      if (hold_tick < 0 && hand.state() == control::AvatarHandState::kHolding) {
        hold_tick = tick;
        q_at_hold = q;
      }
      if (hold_tick >= 0)
        drift_held_deg =
            std::max(drift_held_deg, (q - q_at_hold).cwiseAbs().maxCoeff() * kRadToDeg);
      bool any = false;
      for (int f = 0; f < kFingers; ++f)
        any = any || r.brakes_operator[f];
      if (release_tick < 0 && !any)
        release_tick = tick;
      if (release_tick >= 0 && any)
        brake_during_release = true;
      human_flexion_change_deg = std::max(
          human_flexion_change_deg, (gloveFlexionRad(op, 1) - flexion_at_cut_rad) * kRadToDeg);
    } else if (follow_tick < 0 && hand.state() == control::AvatarHandState::kFollowing) {
      follow_tick = tick;
    }
  }

  ASSERT_GT(brakes_before_cut, 0) << "no glove brake on when the link was cut";
  ASSERT_GE(hold_tick, 0) << "the avatar hand never held during the cut";
  ASSERT_GE(release_tick, 0) << "the glove brakes were not released during the cut";
  const double hold_ms = (hold_tick - cut_start) * kControlPeriodS * 1e3;
  const double release_ms = (release_tick - cut_start) * kControlPeriodS * 1e3;
  std::printf(
      "FIGURE: %.0f ms link cut at t = %.3f s into the task: %d glove brakes on before it; the "
      "avatar hand holds %.0f ms after the cut (comm timeout %.0f ms), its fingers move %.3f deg "
      "while held "
      "(%.3f deg from the cut on, toward the last target received, %.3f deg beyond it); the "
      "glove brakes are released %.0f ms after the cut (timeout "
      "%.0f ms), the human's index flexes %.1f deg further meanwhile; the hand follows again %.0f "
      "ms "
      "after the link returns\n",
      kCutTicks * kControlPeriodS * 1e3, cut_start * kControlPeriodS - kLeadInS, brakes_before_cut,
      hold_ms, comm_timeout_ms, drift_held_deg, drift_from_cut_deg, beyond_last_target_deg,
      release_ms, brake_timeout_ms, human_flexion_change_deg,
      (follow_tick - cut_end) * kControlPeriodS * 1e3);
  // The timeout runs from the last sample that got through (sent before the cut, delayed).
  EXPECT_LE(hold_ms,
            comm_timeout_ms + config.delay_operator_to_avatar_ticks * kControlPeriodS * 1e3 + 1.0);
  // Held where they were: the servos, moving toward the last target at the hold, settle within
  // about a degree of it (their overshoot, as below); closing or opening would be tens.
  EXPECT_LT(drift_held_deg, 2.0) << "the avatar fingers opened or closed while held";
  // Until the hold, the fingers finish their way to the last command received, their servo
  // overshooting it by about a degree; the glove meanwhile closes by tens of degrees.
  EXPECT_LT(beyond_last_target_deg, 2.0) << "the avatar fingers followed the glove in the cut";
  // Released, the glove follows the human's closing finger (10 deg and more in this cut);
  // braked, it would stand still.
  EXPECT_GT(human_flexion_change_deg, 5.0) << "the glove did not move during the cut";
  EXPECT_LE(release_ms,
            brake_timeout_ms + config.delay_avatar_to_operator_ticks * kControlPeriodS * 1e3 + 1.0);
  EXPECT_FALSE(brake_during_release) << "a glove brake came back during the cut";
  ASSERT_GE(follow_tick, 0) << "the hand did not follow the glove after the link returned";
  EXPECT_LE(follow_tick - cut_end, config.delay_operator_to_avatar_ticks + 2);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
