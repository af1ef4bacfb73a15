// The rate of a counter between two readings (ROS-free): the loop rate a diagnostics report
// gives from the ticks counted since its previous report.
//
// Threading: one reader thread.
#pragma once

#include <cstdint>

namespace avatar_telemanip {
namespace station {

class RateMeter {
 public:
  /// The rate [1/s] of `count` since the previous call, at time now_s [s] (any monotonic clock);
  /// 0 at the first call.
  double update(std::uint64_t count, double now_s) {
    const double rate = has_last_ && now_s > last_s_
                            ? static_cast<double>(count - last_count_) / (now_s - last_s_)
                            : 0.0;
    has_last_ = true;
    last_count_ = count;
    last_s_ = now_s;
    return rate;
  }

 private:
  bool has_last_ = false;
  std::uint64_t last_count_ = 0;
  double last_s_ = 0.0;  // [s]
};

}  // namespace station
}  // namespace avatar_telemanip
