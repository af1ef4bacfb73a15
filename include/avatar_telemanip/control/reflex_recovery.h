// When an arm controller asks its robot to leave a reflex stop (ROS-free): wait_s after the stop
// began, then every retry_s while the stop lasts (the robot may refuse while a threshold is still
// exceeded). Both arm controllers use it, so the policy is one.
//
// Automatic recovery is capped: once `cap` stops that count toward it (contact: force and torque
// stops; the caller says which) began within window_s, no further request is made, and the arm
// stays stopped until release() (an explicit recover by a person). Against a person the arm
// would otherwise re-collide every few seconds.
//
// Real time: allocation-free. Threading: the controller's thread.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace avatar_telemanip {
namespace control {

class ReflexRecovery {
 public:
  static constexpr int kMaxCap = 16;

  /// wait_s >= 0, retry_s > 0, window_s > 0 [s] and cap in [0, kMaxCap] (0: never recover
  /// automatically after a counted stop; kMaxCap + 1 or more: no cap), validated by the
  /// controllers' parameters.
  ReflexRecovery(double wait_s, double retry_s, int cap = kMaxCap + 1, double window_s = 60.0)
      : wait_ns_(std::llround(wait_s * 1e9)),
        retry_ns_(std::llround(retry_s * 1e9)),
        window_ns_(std::llround(window_s * 1e9)),
        cap_(cap) {}

  /// The stop began at now_ns [ns]; `counts` when it counts toward the cap.
  void begin(std::int64_t now_ns, bool counts = false) {
    since_ns_ = now_ns;
    requested_ = false;
    if (!counts || cap_ > kMaxCap)
      return;
    counted_[static_cast<std::size_t>(next_)] = now_ns;
    next_ = (next_ + 1) % kMaxCap;
    if (count_ < kMaxCap)
      ++count_;
    int recent = 0;
    for (int i = 0; i < count_; ++i)
      if (now_ns - counted_[static_cast<std::size_t>(i)] < window_ns_)
        ++recent;
    if (recent >= cap_)
      capped_ = true;
  }

  /// A tick of the stop at now_ns: true when a recovery request is due now.
  bool due(std::int64_t now_ns) {
    if (capped_ || now_ns - since_ns_ < wait_ns_ ||
        (requested_ && now_ns - last_request_ns_ < retry_ns_))
      return false;
    requested_ = true;
    last_request_ns_ = now_ns;
    return true;
  }

  /// An explicit recover: the cap's count starts anew and requests are made again.
  void release() {
    capped_ = false;
    count_ = 0;
    next_ = 0;
  }

  /// True while automatic recovery waits for release().
  bool capped() const { return capped_; }

 private:
  std::int64_t wait_ns_;
  std::int64_t retry_ns_;
  std::int64_t window_ns_;
  int cap_;
  std::int64_t since_ns_ = 0;
  std::int64_t last_request_ns_ = 0;
  bool requested_ = false;
  std::array<std::int64_t, kMaxCap> counted_{};  // [ns] starts of the counted stops (a ring)
  int count_ = 0;
  int next_ = 0;
  bool capped_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
