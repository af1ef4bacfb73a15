// The avatar goal's bounds on the simulated avatar station (Simbody, the robot contract's
// reflexes), driven by the station layer the AvatarArm nodelet runs: a tracking glitch that moves
// the goal 0.2 m in ten commands 2 ms apart is followed within the goal limiter's bounds, without
// a reflex stop; a goal far outside the workspace box is clamped onto the box.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "avatar_station_loop.h"

namespace avatar_telemanip {
namespace {

using test_support::AvatarStationLoop;
using test_support::kSource;
using test_support::kUrdf;

TEST(AvatarGoalBounds, AGlitchOf02mInTenCommands2msApartEndsAtTheGoalWithoutAReflex) {
  AvatarStationLoop loop;
  Eigen::Vector3d start;
  Eigen::Quaterniond q;
  loop.engage(&start, &q);
  ASSERT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  ASSERT_EQ(loop.stops(), 0u);
  const std::uint64_t episodes_before = loop.diagnostics().goal_limit_episodes;
  // Up by 0.2 m: ten commands of 2 cm, one every 2 ms; then the new pose at 1 kHz.
  const Eigen::Vector3d goal = start + Eigen::Vector3d(0.0, 0.0, 0.2);
  const std::int64_t glitch_tick = loop.ticks();
  double arrived_s = -1.0;
  double peak_speed = 0.0;
  Eigen::Vector3d previous = loop.hand();
  for (int k = 0; k < 3000; ++k) {
    if (k < 20) {
      if (k % 2 == 0) {
        const control::PoseCommand c = loop.command(start + (k / 2 + 1) * 0.02 * Eigen::Vector3d::UnitZ(), q);
        loop.tick(&c);
      } else {
        loop.tick(nullptr);
      }
    } else {
      const control::PoseCommand c = loop.command(goal, q);
      loop.tick(&c);
    }
    peak_speed = std::max(peak_speed, (loop.hand() - previous).norm() / 1e-3);

    previous = loop.hand();
    if (arrived_s < 0.0 && (loop.hand() - goal).norm() < 5e-3)
      arrived_s = (loop.ticks() - glitch_tick) * 1e-3;
  }
  const double final_error_mm = (loop.hand() - goal).norm() * 1e3;
  std::printf(
      "FIGURE: 0.2 m goal glitch in 10 commands 2 ms apart: hand within 5 mm of the goal after "
      "%.3f s, %.2f mm from it after 3 s, peak hand speed %.2f m/s, %llu reflex stops, goal "
      "limiter episodes %llu (last stop: %s)\n",
      arrived_s, final_error_mm, peak_speed, static_cast<unsigned long long>(loop.stops()),
      static_cast<unsigned long long>(loop.diagnostics().goal_limit_episodes - episodes_before),
      plant::toString(loop.feedback().last_stop_reason));
  EXPECT_EQ(loop.stops(), 0u) << "a reflex stop";
  EXPECT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  EXPECT_GT(arrived_s, 0.0) << "the hand never came within 5 mm of the goal";
  EXPECT_LT(arrived_s, 3.0);
  EXPECT_LT(final_error_mm, 3.0);
  // The hand overshoots the goal's path by a few per cent.
  EXPECT_LE(peak_speed, 1.1 * control::GoalLimiterParameters{}.catch_up_speed_m_per_s);
  EXPECT_GE(loop.diagnostics().goal_limit_episodes - episodes_before, 1u);
}

TEST(AvatarGoalBounds, ARotationGlitchOf06radInTenCommandsEndsAtTheGoalWithoutAReflex) {
  AvatarStationLoop loop;
  Eigen::Vector3d start;
  Eigen::Quaterniond q;
  loop.engage(&start, &q);
  ASSERT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  const std::uint64_t episodes_before = loop.diagnostics().goal_limit_episodes;
  // 0.06 rad per command about the torso's z (below the 0.3 rad jump threshold), 2 ms apart.
  auto turned = [&](double angle) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ())) * q;
  };
  const Eigen::Quaterniond goal = turned(0.6);
  double arrived_s = -1.0;
  for (int k = 0; k < 3000; ++k) {
    if (k < 20 && k % 2 == 1) {
      loop.tick(nullptr);
    } else {
      const control::PoseCommand c = loop.command(start, k < 20 ? turned(0.06 * (k / 2 + 1)) : goal);
      loop.tick(&c);
    }
    if (arrived_s < 0.0 && loop.handOrientation().angularDistance(goal) < 0.01)
      arrived_s = (k + 1) * 1e-3;
  }
  const double final_mrad = loop.handOrientation().angularDistance(goal) * 1e3;
  std::printf(
      "FIGURE: 0.6 rad rotation glitch in 10 commands 2 ms apart: hand within 10 mrad of the goal "
      "after %.3f s, %.2f mrad from it after 3 s, %llu reflex stops, goal limiter episodes %llu\n",
      arrived_s, final_mrad, static_cast<unsigned long long>(loop.stops()),
      static_cast<unsigned long long>(loop.diagnostics().goal_limit_episodes - episodes_before));
  EXPECT_EQ(loop.stops(), 0u) << "a reflex stop";
  EXPECT_GT(arrived_s, 0.0);
  EXPECT_LT(arrived_s, 3.0);
  EXPECT_LT(final_mrad, 10.0);
  EXPECT_GE(loop.diagnostics().goal_limit_episodes - episodes_before, 1u);
}

TEST(AvatarGoalBounds, AGoalFarOutsideTheWorkspaceIsClampedOntoTheBoxAndReported) {
  AvatarStationLoop loop;
  Eigen::Vector3d start;
  Eigen::Quaterniond q;
  loop.engage(&start, &q);
  ASSERT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  const plant::StationSimulatorConfig config = plant::StationSimulatorConfig::load(
      plant::StationKind::kAvatar, kSource, kUrdf + "/avatar.urdf");
  const Eigen::Vector3d box_max = config.workspace_max_m[AvatarStationLoop::kSide];
  // 10^6 m forward: the goal is the box's front face at the hand's height and side.
  const Eigen::Vector3d far = start + Eigen::Vector3d(1e6, 0.0, 0.0);
  const Eigen::Vector3d on_box(box_max.x(), start.y(), start.z());
  double max_goal_x = -1e9;
  for (int k = 0; k < 4000; ++k) {
    const control::PoseCommand c = loop.command(far, q);
    loop.tick(&c);
    ASSERT_TRUE(loop.diagnostics().last_command_clamped) << k;
    max_goal_x = std::max(max_goal_x, (loop.feedback().hand_position_in_torso_m).x());
  }
  const double to_box_mm = (loop.hand() - on_box).norm() * 1e3;
  std::printf(
      "FIGURE: a goal 10^6 m ahead: %llu commands clamped, the hand %.1f mm from the box's face "
      "(x = %.2f m) after 4 s, its farthest x %.3f m, %llu reflex stops\n",
      static_cast<unsigned long long>(loop.diagnostics().commands_clamped), to_box_mm,
      box_max.x(), max_goal_x, static_cast<unsigned long long>(loop.stops()));
  EXPECT_GE(loop.diagnostics().commands_clamped, 4000u);
  EXPECT_LE(max_goal_x, box_max.x() + 0.01);  // the hand never past the box (1 cm of lag)
  EXPECT_LT(to_box_mm, 20.0);
}

}  // namespace
}  // namespace avatar_telemanip
