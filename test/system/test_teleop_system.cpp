// The whole system in the synchronized simulation (system::TeleopSystem): both stations, the four
// arm controllers, hands and the link. Closed-loop figures that fail when a part breaks:
// tracking against the paper's 6.6 mm, the predictive avatar model against the measured avatar
// joints, determinism, and a link loss (hold within 100 ms, hand still, force feedback faded out,
// fade-in on return, no torque step above the robot's 1000 Nm/s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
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
using test::scenario;

// Both hands move 0.14 m out and up, sideways and back within 6 s, palms down, away from the
// table (no objects): reaching motions at up to about 0.1 m/s.
plant::Scenario reaching() {
  return plant::Scenario::fromYaml(R"(
name: reaching
duration_s: 6.0
hands:
  right:
    - {t: 0.0, position: [0.40, -0.20, -0.27], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 2.0, position: [0.50, -0.20, -0.20], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 4.0, position: [0.42, -0.26, -0.24], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 6.0, position: [0.40, -0.20, -0.27], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
  left:
    - {t: 0.0, position: [0.40, 0.20, -0.27], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 2.0, position: [0.50, 0.20, -0.20], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 4.0, position: [0.42, 0.26, -0.24], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
    - {t: 6.0, position: [0.40, 0.20, -0.27], rpy: [3.1416, 0.0, 0.0], fingers: 0.0}
)",
                                   "reaching");
}

constexpr double kLeadInS = 3.5;  // tare 0.2 s + fade 3 s + margin

TEST(TeleopSystem, RejectsAConfigurationThatNamesItsMistake) {
  TeleopSystemConfig c = baseConfig();
  c.delay_operator_to_avatar_ticks = -1;
  try {
    TeleopSystem s(c);
    FAIL() << "a negative delay was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("delay_operator_to_avatar_ticks"), std::string::npos)
        << e.what();
  }
  c = baseConfig();
  c.link_cuts = {{100, 50}};
  EXPECT_THROW(TeleopSystem s(c), std::invalid_argument);
}

// Run 0 and 1 on one thread, run 2 with the stations on two threads: all three identical.
TEST(TeleopSystem, TwoRunsWithTheSameInputsAreIdenticalOnOneThreadOrTwo) {
  const plant::Scenario motion = scenario("free_motion");
  std::vector<Vector7d> first;
  for (int run = 0; run < 3; ++run) {
    TeleopSystemConfig config = baseConfig();
    config.parallel_stations = run == 2;
    TeleopSystem s(config, &motion);
    ASSERT_EQ(s.parallel(), run == 2);
    s.setScenario(&motion, 0.3);
    for (int k = 0; k < 1500; ++k) {
      s.step();
      if (k % 100 == 99) {
        for (const plant::StationSimulator* station : {&s.avatarStation(), &s.operatorStation()}) {
          const Vector7d q = station->armState(Side::kRight).q;
          if (run == 0) {
            first.push_back(q);
          } else {
            const std::size_t i =
                static_cast<std::size_t>(2 * (k / 100)) + (station == &s.avatarStation() ? 0 : 1);
            ASSERT_EQ((q - first[i]).cwiseAbs().maxCoeff(), 0.0) << "run " << run << " tick " << k;
          }
        }
      }
    }
    EXPECT_TRUE(s.running());
  }
}

TEST(TeleopSystem, AZeroDelayStepsOnOneThread) {
  TeleopSystemConfig config = baseConfig();
  config.delay_avatar_to_operator_ticks = 0;
  TeleopSystem s(config);
  EXPECT_FALSE(s.parallel());
}

TEST(TeleopSystem, ReachingTracksBetterThanThePaperAndThePredictionMatchesTheAvatar) {
  const plant::Scenario motion = reaching();
  TeleopSystem s(baseConfig(), &motion);
  s.setScenario(&motion, kLeadInS);
  const int ticks = static_cast<int>((kLeadInS + motion.durationS()) / kControlPeriodS);
  std::array<double, kNumSides> error_sum{}, prediction_max{};
  std::array<int, kNumSides> n{};
  for (int k = 0; k < ticks; ++k) {
    s.step();
    if (s.timeS() < kLeadInS)
      continue;
    for (int i = 0; i < kNumSides; ++i) {
      const Side side = static_cast<Side>(i);
      ASSERT_EQ(s.avatarArm(side).state(), control::AvatarArmState::kFollowing)
          << plant::toString(side) << " at t = " << s.timeS();
      const SideRecord& r = s.record(side);
      ASSERT_TRUE(r.pose_sent);
      error_sum[i] += (r.pose_sent_command.position_torso_hand_m - r.avatar_hand_in_torso_m).norm();
      ++n[i];
      const control::OperatorArmTelemetry& t = s.operatorArm(side).output().telemetry;
      prediction_max[i] = std::max(
          prediction_max[i],
          (t.q_avatar_predicted_rad - s.avatarStation().armState(side).q).cwiseAbs().maxCoeff());
    }
  }
  for (int i = 0; i < kNumSides; ++i) {
    const double mean_mm = 1000.0 * error_sum[i] / n[i];
    std::cout << "FIGURE: reaching, " << plant::toString(static_cast<Side>(i))
              << " arm: mean translation error " << mean_mm << " mm over " << n[i]
              << " ticks (paper 6.6 mm); predicted vs measured avatar joints max "
              << prediction_max[i] << " rad" << std::endl;
    EXPECT_LT(mean_mm, 6.6);
    EXPECT_LT(prediction_max[i], 0.05);
    EXPECT_EQ(s.avatarArm(static_cast<Side>(i)).feedback().safety_stops.total(), 0u);
  }
}

// Reaching without contact: the avatar's F/T sensor reads the hand's inertial force (its mass
// times its acceleration, through the sensor's 15 Hz filter). With the inertia compensation the
// fed-back wrench is what the hand touches, nothing here; without it the operator is shown the
// hand's inertia. The operator displays it unfiltered here (sensor_cutoff_hz 0): the station's
// 10 Hz display filter also bounds that loop, and this is the compensation's own effect.
struct ReachingFeedback {
  double rms_force_n = 0.0;  // fed-back sensor force, both arms, while following
  double max_force_n = 0.0;
  std::uint64_t stops = 0;  // avatar safety stops, both arms
};

ReachingFeedback reachingFeedback(bool compensation) {
  const plant::Scenario motion = reaching();
  TeleopSystemConfig c = baseConfig();
  c.adjust_avatar_arm = [compensation](Side, station::AvatarArmStationParameters& p) {
    p.controller.sensor_inertia_compensation = compensation;
  };
  c.adjust_operator_arm = [](Side, station::OperatorArmStationParameters& p) {
    p.controller.force_feedback.sensor_cutoff_hz = 0.0;  // displayed unfiltered
  };
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kLeadInS);
  const int ticks = static_cast<int>((kLeadInS + motion.durationS()) / kControlPeriodS);
  ReachingFeedback r;
  double sum_sq = 0.0;
  int n = 0;
  for (int k = 0; k < ticks; ++k) {
    s.step();
    if (s.timeS() < kLeadInS)
      continue;
    for (Side side : {Side::kLeft, Side::kRight}) {
      if (s.avatarArm(side).state() != control::AvatarArmState::kFollowing)
        continue;
      const double f = s.avatarArm(side).feedback().sensor_wrench_in_hand.head<3>().norm();
      sum_sq += f * f;
      r.max_force_n = std::max(r.max_force_n, f);
      ++n;
    }
  }
  r.rms_force_n = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  for (Side side : {Side::kLeft, Side::kRight})
    r.stops += s.avatarArm(side).feedback().safety_stops.total();
  return r;
}

TEST(TeleopSystem, InertiaCompensationFeedsBackContactNotTheHandsOwnInertia) {
  const ReachingFeedback on = reachingFeedback(true);
  const ReachingFeedback off = reachingFeedback(false);
  std::cout << "FIGURE: reaching without contact, fed-back sensor force: with inertia compensation "
            << "rms " << on.rms_force_n << " N, max " << on.max_force_n << " N, " << on.stops
            << " avatar stops; without: rms " << off.rms_force_n << " N, max " << off.max_force_n
            << " N, " << off.stops << " avatar stops" << std::endl;
  EXPECT_LT(on.rms_force_n, 0.5);
  EXPECT_LT(on.rms_force_n, 0.3 * off.rms_force_n);
  EXPECT_EQ(on.stops, 0u);
}

// The link is cut both ways for cut_ms while the hands move: the avatar holds within the 100 ms
// timeout and its hand stays (< 5 mm); the operator's force feedback fades out (100 ms timeout,
// then 0.5 s: gone when the cut lasts longer than that, under a fifth left after 0.5 s); on return
// the avatar fades in over 3 s; no torque of a moving arm changes by more than 1 Nm per tick.
void checkLinkLoss(int cut_ms) {
  const plant::Scenario motion = reaching();
  TeleopSystemConfig c = baseConfig();
  const std::int64_t cut_start = static_cast<std::int64_t>((kLeadInS + 1.0) / kControlPeriodS);
  const std::int64_t cut_end = cut_start + cut_ms;
  c.link_cuts = {{cut_start, cut_end}};
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kLeadInS);
  const Side side = Side::kRight;
  std::int64_t hold_tick = -1, fade_tick = -1, follow_tick = -1;
  Eigen::Vector3d hand_at_hold = Eigen::Vector3d::Zero();
  double hand_drift_m = 0.0, feedback_fade_at_end = 1.0;
  std::array<Vector7d, kNumSides> last_avatar{}, last_operator{};
  double max_step_nm = 0.0;
  const std::int64_t end = cut_end + 3500;
  std::int64_t running_since = -1;  // the first tick with all four arms past their tare
  for (std::int64_t k = 0; k < end; ++k) {
    s.step();
    const std::int64_t tick = k;  // the tick the controllers answered in this step
    if (running_since < 0 && s.running())
      running_since = tick;
    for (int i = 0; i < kNumSides; ++i) {
      const Vector7d& tau_a = s.avatarArm(static_cast<Side>(i)).output().tau_nm;
      const Vector7d& tau_o = s.operatorArm(static_cast<Side>(i)).output().tau_nm;
      ASSERT_TRUE(tau_a.allFinite() && tau_o.allFinite());
      // Every command a moving robot takes (a braked robot ignores it).
      const Side arm = static_cast<Side>(i);
      if (running_since >= 0 && tick > running_since + 2) {
        EXPECT_EQ(s.avatarStation().armState(arm).mode, plant::ArmMode::kMoving) << tick;
        EXPECT_EQ(s.operatorStation().armState(arm).mode, plant::ArmMode::kMoving) << tick;
        max_step_nm = std::max(max_step_nm, (tau_a - last_avatar[i]).cwiseAbs().maxCoeff());
        max_step_nm = std::max(max_step_nm, (tau_o - last_operator[i]).cwiseAbs().maxCoeff());
      }
      last_avatar[i] = tau_a;
      last_operator[i] = tau_o;
    }
    const control::AvatarArmState state = s.avatarArm(side).state();
    if (tick >= cut_start && hold_tick < 0 && state == control::AvatarArmState::kHolding) {
      hold_tick = tick;
      hand_at_hold = s.record(side).avatar_hand_in_torso_m;
    }
    if (hold_tick >= 0 && tick < cut_end)
      hand_drift_m =
          std::max(hand_drift_m, (s.record(side).avatar_hand_in_torso_m - hand_at_hold).norm());
    if (tick == cut_end - 1)
      feedback_fade_at_end = s.operatorArm(side).output().telemetry.feedback_fade;
    if (tick >= cut_end && fade_tick < 0 && state == control::AvatarArmState::kFadingIn)
      fade_tick = tick;
    if (fade_tick >= 0 && follow_tick < 0 && state == control::AvatarArmState::kFollowing)
      follow_tick = tick;
  }
  ASSERT_GE(hold_tick, 0) << "the avatar never held during the link loss";
  const double hold_after_ms = (hold_tick - cut_start) * 1e3 * kControlPeriodS;
  std::cout << "FIGURE: " << cut_ms << " ms link loss: avatar holds " << hold_after_ms
            << " ms after the cut, hand moves " << 1000.0 * hand_drift_m
            << " mm while held; operator force-feedback share " << feedback_fade_at_end
            << " at the end of the cut; fade-in " << (follow_tick - fade_tick) * kControlPeriodS
            << " s; largest torque change " << max_step_nm << " Nm per tick" << std::endl;
  // 100 ms timeout, plus the delay of the last command that got through.
  EXPECT_LE(hold_after_ms, 100.0 + c.delay_operator_to_avatar_ticks + 1);
  EXPECT_LT(hand_drift_m, 0.005);
  EXPECT_LT(feedback_fade_at_end, cut_ms > 650 ? 0.01 : 0.2);  // 100 ms timeout + 0.5 s fade
  ASSERT_GE(fade_tick, 0) << "no fade-in after the link came back";
  EXPECT_LE(fade_tick - cut_end, c.delay_operator_to_avatar_ticks + 2);
  ASSERT_GE(follow_tick, 0);
  EXPECT_NEAR((follow_tick - fade_tick) * kControlPeriodS, 3.0, 0.05);
  EXPECT_LE(max_step_nm, 1.0 + 1e-9);
}

TEST(TeleopSystem, HalfSecondLinkLossHoldsTheAvatarAndFadesBackIn) {
  checkLinkLoss(500);
}

TEST(TeleopSystem, FiveSecondLinkLossHoldsTheAvatarFadesFeedbackOutAndFadesBackIn) {
  checkLinkLoss(5000);
}

TEST(TeleopSystem, TheArmsRunTheNodeletsParameterFilesAndTareOnTheirOwn) {
  TeleopSystemConfig c = baseConfig();
  c.delay_operator_to_avatar_ticks = 30;
  c.delay_avatar_to_operator_ticks = 30;
  TeleopSystem s(c);
  for (Side side : {Side::kLeft, Side::kRight}) {
    // config/nodelets/avatar.yaml: 0.25 s, plus the link's 30 ms on top.
    EXPECT_DOUBLE_EQ(s.avatarArm(side).parameters().command.max_command_age_s, 0.25 + 0.030);
    EXPECT_EQ(s.avatarArmStation(side).tare().result().samples, 0);
  }
  int ticks = 0;
  while (!s.running() && ticks < 1000) {
    s.step();
    ++ticks;
  }
  // 100 samples at 500 Hz (config/nodelets/*.yaml ft_tare_samples) on all four arms.
  EXPECT_NEAR(ticks, 200, 2);
  EXPECT_EQ(s.avatarArmStation(Side::kLeft).tare().result().samples, 100);
  EXPECT_EQ(s.operatorArmStation(Side::kRight).tare().result().samples, 100);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
