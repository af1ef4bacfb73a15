// LocalClock: a controller's own time follows the stamps, and the robot's ticks where the
// station's clock stepped.
#include <gtest/gtest.h>

#include "avatar_telemanip/control/local_clock.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr std::int64_t kMs = 1000000;

TEST(LocalClock, FollowsTheStampsIncludingAStalledLoop) {
  LocalClock clock(kMs);
  EXPECT_EQ(clock.update(5000 * kMs, 10), 5000 * kMs);
  EXPECT_EQ(clock.update(5001 * kMs, 11), 5001 * kMs);
  // The robot's loop stalled 400 ms (one tick later, 400 ms of stamps): that time passed.
  EXPECT_EQ(clock.update(5401 * kMs, 12), 5401 * kMs);
  EXPECT_EQ(clock.steps(), 0u);
}

TEST(LocalClock, AStepOfTheClockEitherWayAdvancesByTheTicks) {
  LocalClock clock(kMs);
  clock.update(5000 * kMs, 10);
  EXPECT_EQ(clock.update(-5000 * kMs, 11), 5001 * kMs);  // 10 s back
  EXPECT_EQ(clock.update(-4999 * kMs, 12), 5002 * kMs);  // then the stamps again
  EXPECT_EQ(clock.update(6000 * kMs, 14), 5004 * kMs);   // 11 s ahead in two ticks
  EXPECT_EQ(clock.update(6001 * kMs, 15), 5005 * kMs);
  EXPECT_EQ(clock.steps(), 2u);
}

TEST(LocalClock, WithoutTicksAStampBehindAdvancesNothing) {
  LocalClock clock(kMs);
  clock.update(5000 * kMs, -1);
  EXPECT_EQ(clock.update(4000 * kMs, -1), 5000 * kMs);
  EXPECT_EQ(clock.update(4001 * kMs, -1), 5001 * kMs);
  EXPECT_EQ(clock.update(9001 * kMs, -1), 10001 * kMs);  // ahead: nothing tells a step
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
