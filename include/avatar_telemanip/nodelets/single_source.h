// The one-source rule of a stream between the stations, where the receiver sees who published
// (ros::MessageEvent::getPublisherName(), the node's caller id): the first publisher seen is the
// stream's source; another one's messages are refused and counted, however long the source has
// been silent; handOver() (a person's explicit, logged hand-over, e.g. a ~hand_over service)
// makes the next publisher seen the source. A restarted station keeps its node name, so its
// messages are still the source's.
//
// Threading: admit() from one thread (the subscriber's), handOver() and the readers from any
// thread. admit() allocates only when the source is set (once, and after a hand-over) and takes
// no blocking lock: the name of the last refused publisher is kept when the lock is free.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace avatar_telemanip {
namespace nodelets {

class SingleSource {
 public:
  /// True when `publisher` is the stream's source (taken as the source if there is none yet).
  bool admit(const std::string& publisher) {
    if (hand_over_.exchange(false, std::memory_order_acq_rel))
      has_source_.store(false, std::memory_order_relaxed);
    if (!has_source_.load(std::memory_order_relaxed)) {
      std::lock_guard<std::mutex> lock(names_mutex_);  // once per source
      source_ = publisher;
      has_source_.store(true, std::memory_order_relaxed);
      return true;
    }
    if (publisher == source_)
      return true;
    refused_.fetch_add(1, std::memory_order_relaxed);
    std::unique_lock<std::mutex> lock(names_mutex_, std::try_to_lock);
    if (lock.owns_lock() && refused_name_ != publisher)
      refused_name_ = publisher;
    return false;
  }

  /// The next publisher seen becomes the source. Any thread.
  void handOver() {
    hand_over_.store(true, std::memory_order_release);
    hand_overs_.fetch_add(1, std::memory_order_relaxed);
  }

  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  std::uint64_t handOvers() const { return hand_overs_.load(std::memory_order_relaxed); }
  /// For diagnostics (copies under the lock).
  std::string source() const {
    std::lock_guard<std::mutex> lock(names_mutex_);
    return has_source_.load(std::memory_order_relaxed) ? source_ : std::string();
  }
  std::string lastRefused() const {
    std::lock_guard<std::mutex> lock(names_mutex_);
    return refused_name_;
  }

 private:
  std::atomic<bool> has_source_{false};
  std::string source_;       // written under names_mutex_ by admit()'s thread
  std::string refused_name_;
  mutable std::mutex names_mutex_;
  std::atomic<bool> hand_over_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<std::uint64_t> hand_overs_{0};
};

}  // namespace nodelets
}  // namespace avatar_telemanip
