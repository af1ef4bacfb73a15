// A controller's own time (ROS-free): what its timeouts, recovery waits and dt are measured in.
//
// It advances with the robot states' stamps (the station's clock, so a stalled robot loop shows
// as the time it took), except where the stamps cannot be time passing: a stamp behind the last
// one, or ahead of it by more than max_lead_s beyond what the robot's ticks say (the station's
// clock stepped, NTP). There it advances by the robot's ticks (1 ms each; the robot's own
// counter, which no clock step changes), and the step is counted. Without ticks (-1) a stamp
// behind the last one advances nothing.
//
// It also orders the states (follows()), by the ticks where it has them.
//
// Real time: update() allocates nothing.
#pragma once

#include <cstdint>

namespace avatar_telemanip {
namespace control {

class LocalClock {
 public:
  /// period_ns: one robot tick [ns]; max_lead_ns: how far the stamps may run ahead of the ticks
  /// before that is taken as a step of the clock (1 s: a robot loop stalled for longer is timed
  /// by its ticks).
  explicit LocalClock(std::int64_t period_ns, std::int64_t max_lead_ns = 1000000000)
      : period_ns_(period_ns), max_lead_ns_(max_lead_ns) {}

  /// The controller's time for a state stamped stamp_ns with the robot's tick (-1: none).
  std::int64_t update(std::int64_t stamp_ns, std::int64_t tick) {
    if (!started_) {
      started_ = true;
      now_ns_ = stamp_ns;
    } else {
      const std::int64_t stamp_delta = stamp_ns - last_stamp_ns_;
      const bool ticks = tick >= 0 && last_tick_ >= 0 && tick > last_tick_;
      const std::int64_t tick_delta = ticks ? (tick - last_tick_) * period_ns_ : 0;
      if (stamp_delta >= 0 && (!ticks || stamp_delta <= tick_delta + max_lead_ns_)) {
        now_ns_ += stamp_delta;
      } else {
        now_ns_ += tick_delta;
        ++steps_;
      }
    }
    last_stamp_ns_ = stamp_ns;
    last_tick_ = tick;
    return now_ns_;
  }

  /// Whether a state (stamp_ns, tick) comes after the last one taken: by the ticks where both
  /// have one (a clock step changes no tick), else by the stamps; the first always does.
  bool follows(std::int64_t stamp_ns, std::int64_t tick) const {
    if (!started_)
      return true;
    return tick >= 0 && last_tick_ >= 0 ? tick > last_tick_ : stamp_ns > last_stamp_ns_;
  }

  std::int64_t now() const { return now_ns_; }
  /// Stamps found stepped against the ticks.
  std::uint64_t steps() const { return steps_; }

 private:
  std::int64_t period_ns_;
  std::int64_t max_lead_ns_;
  bool started_ = false;
  std::int64_t now_ns_ = 0;
  std::int64_t last_stamp_ns_ = 0;
  std::int64_t last_tick_ = -1;
  std::uint64_t steps_ = 0;
};

}  // namespace control
}  // namespace avatar_telemanip
