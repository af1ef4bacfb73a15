// A wait-free queue of fixed capacity between one producer thread and one consumer thread
// (ROS-free, allocation-free): every value pushed is popped once, in order, unless the queue was
// full, in which case push() refuses it (the producer never waits for the consumer).
//
// Where RealtimeBuffer hands over only the latest value, this keeps each one: the avatar's pose
// commands (two that arrive within one robot tick are both validated and both enter the goal's
// derivative; the torque follows the newer) and the messages handed to a publishing thread.
//
// Threading: one thread pushes, one thread pops (they may be the same). Real time: neither call
// allocates provided T's move assignment does not; a popped slot is left moved-from (for a
// shared pointer: empty, so the queue holds no reference to what it handed out).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <utility>

namespace avatar_telemanip {
namespace control {

template <typename T, std::size_t N>
class SpscQueue {
 public:
  static constexpr std::size_t kCapacity = N;

  SpscQueue() = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer: appends a copy of `value`; false (nothing changed) when the queue is full.
  bool push(const T& value) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N)
      return false;
    slots_[head % N] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  /// Producer: as push(const T&), moving `value` in (left untouched when full).
  bool push(T&& value) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N)
      return false;
    slots_[head % N] = std::move(value);
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer: moves the oldest value into `value`; false when the queue is empty.
  bool pop(T& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire))
      return false;
    value = std::move(slots_[tail % N]);
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Either side: how many values are queued (a snapshot).
  std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::array<T, N> slots_{};
  alignas(64) std::atomic<std::size_t> head_{0};  // written by the producer
  alignas(64) std::atomic<std::size_t> tail_{0};  // written by the consumer
};

}  // namespace control
}  // namespace avatar_telemanip
