// When an arm controller asks its robot to leave a reflex stop (ROS-free): wait_s after the stop
// began, then every retry_s while the stop lasts (the robot may refuse while a threshold is still
// exceeded). Both arm controllers use it, so the policy is one.
//
// Real time: allocation-free. Threading: the controller's thread.
#pragma once

#include <cmath>
#include <cstdint>

namespace avatar_telemanip {
namespace control {

class ReflexRecovery {
 public:
  /// wait_s >= 0, retry_s > 0 [s] (validated by the controllers' parameters).
  ReflexRecovery(double wait_s, double retry_s)
      : wait_ns_(std::llround(wait_s * 1e9)), retry_ns_(std::llround(retry_s * 1e9)) {}

  /// The stop began at now_ns [ns].
  void begin(std::int64_t now_ns) {
    since_ns_ = now_ns;
    requested_ = false;
  }
  /// A tick of the stop at now_ns: true when a recovery request is due now.
  bool due(std::int64_t now_ns) {
    if (now_ns - since_ns_ < wait_ns_ || (requested_ && now_ns - last_request_ns_ < retry_ns_))
      return false;
    requested_ = true;
    last_request_ns_ = now_ns;
    return true;
  }

 private:
  std::int64_t wait_ns_;
  std::int64_t retry_ns_;
  std::int64_t since_ns_ = 0;
  std::int64_t last_request_ns_ = 0;
  bool requested_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
