// Tracking of the avatar arm controller in free space (test plant, zero network delay).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_avatar_arm_controller_harness.h"

namespace avatar_telemanip {
namespace avatar_test {
namespace {

struct TrackingFigures {
  double mean_translation_error_m = 0.0;
  double max_translation_error_m = 0.0;
  double mean_rotation_error_rad = 0.0;
  double max_joint_speed_ratio = 0.0;  // |qd| / velocity limit, worst joint
  double max_hand_speed_m_per_s = 0.0;
  double max_torque_step_nm = 0.0;
  double max_torque_ratio = 0.0;  // |tau| / effort limit, worst joint
  bool within_joint_limits = true;
};

TrackingFigures track(Loop& loop, double settle_s, double measure_s) {
  TrackingFigures f;
  while (loop.time() < settle_s) {
    loop.tick();
  }
  EXPECT_EQ(loop.controller().state(), control::AvatarArmState::kFollowing);
  loop.resetMaxStep();
  const plant::ArmModel& model = loop.plant().model();
  int n = 0;
  while (loop.time() < settle_s + measure_s) {
    const control::AvatarArmOutput& out = loop.tick();
    const double e = loop.translationError();
    f.mean_translation_error_m += e;
    f.max_translation_error_m = std::max(f.max_translation_error_m, e);
    f.mean_rotation_error_rad += loop.rotationError();
    for (int j = 0; j < kArmDof; ++j) {
      f.max_joint_speed_ratio = std::max(
          f.max_joint_speed_ratio, std::abs(loop.plant().qd()[j]) / model.velocityLimits()[j]);
      f.max_torque_ratio =
          std::max(f.max_torque_ratio, std::abs(out.tau_nm[j]) / model.effortLimits()[j]);
      if (loop.plant().q()[j] < model.lowerLimits()[j] ||
          loop.plant().q()[j] > model.upperLimits()[j]) {
        f.within_joint_limits = false;
      }
    }
    f.max_hand_speed_m_per_s =
        std::max(f.max_hand_speed_m_per_s, loop.plant().handTwist().head<3>().norm());
    ++n;
  }
  f.mean_translation_error_m /= n;
  f.mean_rotation_error_rad /= n;
  f.max_torque_step_nm = loop.maxStepNm();
  return f;
}

void report(const char* name, const TrackingFigures& f) {
  std::printf(
      "[ figures  ] %s: mean translation error %.2f mm (max %.2f mm), mean rotation error "
      "%.2f mrad, max hand speed %.2f m/s, joint speed <= %.0f %% of limit, torque <= %.0f %% "
      "of limit, torque step <= %.3f Nm/tick\n",
      name, 1e3 * f.mean_translation_error_m, 1e3 * f.max_translation_error_m,
      1e3 * f.mean_rotation_error_rad, f.max_hand_speed_m_per_s, 100.0 * f.max_joint_speed_ratio,
      100.0 * f.max_torque_ratio, f.max_torque_step_nm);
}

// The real arm departs from the model: unmodelled joint friction and a 10 % inertia error.
const PlantDepartures kRealisticArm{1.1, true};

// The acceptance motion: 0.15 m amplitude, frequencies up to 1 Hz, +-0.3 rad of rotation. Full
// 0.15 m at 1 Hz on every axis at once would need up to 1.7 times the Panda's joint speed limits
// around the avatar's home pose; this path stays within 80 % of them (asserted).
SinePath acceptancePath() {
  SinePath path;
  path.amplitude_m = Eigen::Vector3d(0.05, 0.15, 0.15);
  path.frequency_hz = Eigen::Vector3d(1.0, 0.5, 0.25);
  path.amplitude_rad = Eigen::Vector3d(0.3, 0.3, 0.3);
  path.rotation_frequency_hz = Eigen::Vector3d(0.3, 0.4, 0.5);
  return path;
}

TEST(AvatarArmTracking, SixDofPathOf15cmUpTo1HzTracksWithMeanErrorUnder3mm) {
  Loop loop("left", nullptr, kRealisticArm);
  loop.setPath(acceptancePath().around(loop.homeInTorso()));
  const TrackingFigures f = track(loop, 4.0, 8.0);
  report("6-D path, friction + 10 % inertia error", f);
  std::printf(
      "FIGURE: tracking, 6-D path 0.15 m up to 1 Hz, friction + 10 %% inertia error: mean "
      "translation error %.2f mm (goal < 3 mm), mean rotation error %.2f mrad\n",
      1e3 * f.mean_translation_error_m, 1e3 * f.mean_rotation_error_rad);
  EXPECT_LT(f.mean_translation_error_m, 0.003);
  EXPECT_LT(f.mean_rotation_error_rad, 0.02);
  EXPECT_LE(f.max_torque_step_nm, 1.0 + 1e-9);
  EXPECT_LT(f.max_joint_speed_ratio, 1.0);
  EXPECT_TRUE(f.within_joint_limits);
}

TEST(AvatarArmTracking, SixDofPathTracksWithMeanErrorUnder1mmOnTheIdealArm) {
  Loop loop;
  loop.setPath(acceptancePath().around(loop.homeInTorso()));
  const TrackingFigures f = track(loop, 4.0, 8.0);
  report("6-D path, ideal arm", f);
  EXPECT_LT(f.mean_translation_error_m, 0.001);
  EXPECT_LT(f.mean_rotation_error_rad, 0.005);
}

// The fastest single axis: 0.15 m at 1 Hz forward and back (0.94 m/s peak).
TEST(AvatarArmTracking, FifteenCentimetresAt1HzTrackWithMeanErrorUnder3mm) {
  Loop loop("left", nullptr, kRealisticArm);
  SinePath path;
  path.amplitude_m = Eigen::Vector3d(0.15, 0.0, 0.0);
  path.frequency_hz = Eigen::Vector3d(1.0, 1.0, 1.0);
  loop.setPath(path.around(loop.homeInTorso()));
  const TrackingFigures f = track(loop, 4.0, 6.0);
  report("x sine 0.15 m at 1 Hz, friction + 10 % inertia error", f);
  std::printf(
      "FIGURE: tracking, x sine 0.15 m at 1 Hz, friction + 10 %% inertia error: mean "
      "translation error %.2f mm (goal < 3 mm)\n",
      1e3 * f.mean_translation_error_m);
  EXPECT_LT(f.mean_translation_error_m, 0.003);
  EXPECT_LE(f.max_torque_step_nm, 1.0 + 1e-9);
  EXPECT_LT(f.max_joint_speed_ratio, 1.0);
  EXPECT_TRUE(f.within_joint_limits);
}

// Network jitter: a third of the commands arrive late (0 to 3 ticks, the later ones replacing
// the earlier in the hand-over). The goal carries on between them, so the hand tracks nearly
// as well as with a regular stream and the torque stays smooth.
TEST(AvatarArmTracking, AJitteryCommandStreamTracksNearlyAsWellAsARegularOne) {
  const auto run = [](bool jitter, double* mean_error_m, double* max_step_nm) {
    Loop loop("left", nullptr, kRealisticArm);
    const CommandPath path = acceptancePath().around(loop.homeInTorso());
    loop.setPath(path);
    std::uint32_t lcg = 12345;
    int late_ticks = 0;
    double sum = 0.0;
    int n = 0;
    while (loop.time() < 10.0) {
      const double t = loop.time();
      bool send = true;
      if (jitter) {
        if (late_ticks > 0) {
          --late_ticks;
          send = false;
        } else {
          lcg = lcg * 1664525u + 1013904223u;
          if ((lcg >> 16) % 3 == 0) {
            late_ticks = static_cast<int>((lcg >> 8) % 4);
          }
        }
      }
      if (t > 4.0 && n == 0)
        loop.resetMaxStep();
      loop.tick(send);
      if (t > 4.0) {
        sum += (loop.handInTorso().translation() - path(t).position_m).norm();
        ++n;
      }
    }
    *mean_error_m = sum / n;
    *max_step_nm = loop.maxStepNm();
  };
  double regular_error, regular_step, jittery_error, jittery_step;
  run(false, &regular_error, &regular_step);
  run(true, &jittery_error, &jittery_step);
  std::printf(
      "[ figures  ] regular stream: mean error %.2f mm, max step %.3f Nm/tick; jittery: "
      "%.2f mm, %.3f Nm/tick\n",
      1e3 * regular_error, regular_step, 1e3 * jittery_error, jittery_step);
  EXPECT_LT(jittery_error, 1.5 * regular_error);
  EXPECT_LT(jittery_error, 0.003);
  EXPECT_LT(jittery_step, 0.4);
}

// Eq. (10) alone (no feed-forward of the commands' motion) lags the moving goal by about
// D v / S: the feed-forward is what brings the error under the goal.
TEST(AvatarArmTracking, WithoutFeedForwardTheLawOfEq10LagsTenTimesMore) {
  Loop with;
  with.setPath(acceptancePath().around(with.homeInTorso()));
  Loop without("left", [](control::AvatarArmParameters& p) {
    p.velocity_feedforward = 0.0;
    p.acceleration_feedforward = 0.0;
  });
  without.setPath(acceptancePath().around(without.homeInTorso()));
  const TrackingFigures fw = track(with, 4.0, 4.0);
  const TrackingFigures fo = track(without, 4.0, 4.0);
  report("with feed-forward", fw);
  report("Eq. (10) alone", fo);
  EXPECT_GT(fo.mean_translation_error_m, 10.0 * fw.mean_translation_error_m);
}

}  // namespace
}  // namespace avatar_test
}  // namespace avatar_telemanip
