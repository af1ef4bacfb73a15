// FixedRateSchedule, the steady-clock grid of the nodelets' loops: one period per sleep, a wake-up
// never before its grid point, and after a stall longer than the resync a new grid from now
// (counted once) instead of a burst of catch-up ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "avatar_telemanip/nodelets/fixed_rate_schedule.h"

namespace avatar_telemanip {
namespace nodelets {
namespace {

using std::chrono::milliseconds;

TEST(FixedRateSchedule, StepsOnePeriodAndWakesNoEarlierThanItsPoint) {
  std::atomic<std::uint64_t> resyncs{0};
  FixedRateSchedule schedule(milliseconds(2), milliseconds(50));
  EXPECT_EQ(schedule.period(), milliseconds(2));
  for (int k = 1; k <= 5; ++k) {
    const SteadyClock::time_point wake = schedule.sleep(resyncs);
    EXPECT_EQ(schedule.target(), schedule.start() + k * milliseconds(2));
    EXPECT_GE(wake, schedule.target());
  }
  EXPECT_EQ(resyncs.load(), 0u);
}

TEST(FixedRateSchedule, AStallLongerThanTheResyncStartsANewGridFromNow) {
  std::atomic<std::uint64_t> resyncs{0};
  FixedRateSchedule schedule(milliseconds(1), milliseconds(50));
  schedule.sleep(resyncs);
  std::this_thread::sleep_for(milliseconds(200));
  const SteadyClock::time_point before = SteadyClock::now();
  schedule.sleep(resyncs);
  EXPECT_EQ(resyncs.load(), 1u);
  EXPECT_GE(schedule.target(), before);
  const SteadyClock::time_point resynced = schedule.target();
  schedule.sleep();  // the uncounted form steps on the new grid
  EXPECT_EQ(schedule.target(), resynced + milliseconds(1));
  EXPECT_EQ(resyncs.load(), 1u);
}

TEST(FixedRateSchedule, SteadyDurationOfSeconds) {
  EXPECT_EQ(steadyDuration(0.001), milliseconds(1));
  EXPECT_EQ(steadyDuration(0.25), milliseconds(250));
}

}  // namespace
}  // namespace nodelets
}  // namespace avatar_telemanip
