// A step of the avatar station's clock (NTP), either way, while the robot's ticks go on and the
// operator's commands are stamped on the same clock (one host): the avatar arm answers every
// state and follows without a hold; the commands of the stepped clock are taken at once. With
// the commands stopping at the step, the hold comes after the 100 ms timeout of ticks.
#include <cstdio>

#include <gtest/gtest.h>

#include "avatar_station_loop.h"

namespace avatar_telemanip {
namespace {

using test_support::AvatarStationLoop;

struct StepRun {
  int not_following = 0;           // ticks after the step the arm was not following
  std::uint64_t invalid_states = 0;  // robot states refused after the step
  std::uint64_t rejected = 0;        // commands refused after the step
  std::uint64_t clock_steps = 0;
  double hand_moved_mm = 0.0;
};

StepRun stepTheClock(std::int64_t step_ns) {
  AvatarStationLoop loop;
  Eigen::Vector3d at;
  Eigen::Quaterniond q;
  loop.engage(&at, &q);
  EXPECT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  const control::AvatarArmDiagnostics before = loop.diagnostics();
  loop.clock_offset_ns += step_ns;
  StepRun r;
  for (int k = 0; k < 1000; ++k) {
    const control::PoseCommand c = loop.command(at, q);
    loop.tick(&c);
    if (loop.state() != control::AvatarArmState::kFollowing)
      ++r.not_following;
    r.hand_moved_mm = std::max(r.hand_moved_mm, (loop.hand() - at).norm() * 1e3);
  }
  const control::AvatarArmDiagnostics& d = loop.diagnostics();
  r.invalid_states = d.invalid_robot_states - before.invalid_robot_states;
  r.rejected = d.commands.rejected() - before.commands.rejected();
  r.clock_steps = d.clock_steps;
  return r;
}

TEST(AvatarClockStep, BackOrForward10sTheArmAnswersEveryStateAndFollowsOn) {
  for (const std::int64_t step_ns : {-10000000000LL, 10000000000LL}) {
    const StepRun r = stepTheClock(step_ns);
    std::printf("FIGURE: clock stepped %+.0f s: %d of 1000 ticks not following, %llu states and "
                "%llu commands refused, %llu clock steps seen, hand moved %.3f mm\n",
                step_ns * 1e-9, r.not_following,
                static_cast<unsigned long long>(r.invalid_states),
                static_cast<unsigned long long>(r.rejected),
                static_cast<unsigned long long>(r.clock_steps), r.hand_moved_mm);
    EXPECT_EQ(r.not_following, 0) << step_ns;
    EXPECT_EQ(r.invalid_states, 0u) << step_ns;
    EXPECT_EQ(r.rejected, 0u) << step_ns;
    EXPECT_EQ(r.clock_steps, step_ns < 0 ? 1u : 0u) << step_ns;
    EXPECT_LT(r.hand_moved_mm, 1.0) << step_ns;
  }
}

TEST(AvatarClockStep, CommandsStoppingAtAStepBackAreTimedOutAfter100msOfTicks) {
  AvatarStationLoop loop;
  Eigen::Vector3d at;
  Eigen::Quaterniond q;
  loop.engage(&at, &q);
  ASSERT_EQ(loop.state(), control::AvatarArmState::kFollowing);
  loop.clock_offset_ns -= 10000000000LL;
  int ticks_to_hold = 0;
  while (loop.state() == control::AvatarArmState::kFollowing && ticks_to_hold < 20000) {
    loop.tick(nullptr);
    ++ticks_to_hold;
  }
  std::printf("FIGURE: commands stopped at a 10 s clock step back: holding after %d ticks\n",
              ticks_to_hold);
  EXPECT_EQ(loop.state(), control::AvatarArmState::kHolding);
  EXPECT_GE(ticks_to_hold, 99);
  EXPECT_LE(ticks_to_hold, 102);
}

}  // namespace
}  // namespace avatar_telemanip
