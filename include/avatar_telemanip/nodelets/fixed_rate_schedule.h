// The wake-up times of a loop paced by the steady clock: a fixed grid of one point per period,
// slept to with sleep_until so that the time a tick takes does not shift the ticks after it. A
// loop found more than `resync` behind its grid (the machine was busy) drops the backlog and
// starts the grid again from now instead of racing through the missed points.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

namespace avatar_telemanip {
namespace nodelets {

using SteadyClock = std::chrono::steady_clock;

/// `seconds` as a duration of the steady clock (truncated to its tick).
inline SteadyClock::duration steadyDuration(double seconds) {
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(seconds));
}

class FixedRateSchedule {
 public:
  /// The grid starts now (start()); the first wake-up is one period later.
  FixedRateSchedule(SteadyClock::duration period, SteadyClock::duration resync)
      : period_(period), resync_(resync), start_(SteadyClock::now()), next_(start_) {}

  /// Sleeps until the next point of the grid and returns the time it woke.
  SteadyClock::time_point sleep() {
    advance();
    return sleepToTarget();
  }

  /// As sleep(), and counts a resync in `resyncs` (before the sleep).
  SteadyClock::time_point sleep(std::atomic<std::uint64_t>& resyncs) {
    if (advance())
      resyncs.fetch_add(1, std::memory_order_relaxed);
    return sleepToTarget();
  }

  SteadyClock::duration period() const { return period_; }
  SteadyClock::time_point start() const { return start_; }
  /// The point of the grid the last sleep() was for.
  SteadyClock::time_point target() const { return next_; }

 private:
  /// Moves the target to the next point of the grid, or to now when that point is more than
  /// resync_ past (then returns true).
  bool advance() {
    next_ += period_;
    const SteadyClock::time_point now = SteadyClock::now();
    if (now > next_ + resync_) {
      next_ = now;
      return true;
    }
    return false;
  }

  SteadyClock::time_point sleepToTarget() {
    std::this_thread::sleep_until(next_);
    return SteadyClock::now();
  }

  SteadyClock::duration period_;
  SteadyClock::duration resync_;
  SteadyClock::time_point start_;
  SteadyClock::time_point next_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
