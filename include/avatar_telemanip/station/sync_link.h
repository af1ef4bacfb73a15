// The delay line of the link between two stations in the synchronized mode (ROS-free): messages
// sent at tick k arrive at tick k + delay_ticks, in the order they were sent. Which messages are
// lost is the link model's decision (link_model.h), taken before send(), so a run with the same
// inputs gives the same deliveries however loaded the machine is. Nothing here reads a clock:
// the driver says which tick it is.
//
// Real time: after construction send() and receive() allocate nothing; the buffer is a fixed
// ring of `capacity` messages. A full link refuses the message and counts it as an overflow (a
// lost message, never a blocked sender).
//
// Threading: not thread-safe; one driver thread sends and receives.
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace avatar_telemanip {
namespace station {

struct SyncLinkParameters {
  int delay_ticks = 0;  // [ticks] of kControlPeriodS each; 0 delivers on the sending tick
  int capacity = 256;   // messages in flight at most

  void validate() const {
    if (delay_ticks < 0 || delay_ticks > 100000)
      throw std::invalid_argument("SyncLinkParameters.delay_ticks = " +
                                  std::to_string(delay_ticks) + " outside [0, 100000]");
    if (capacity < 1 || capacity > 1000000)
      throw std::invalid_argument("SyncLinkParameters.capacity = " + std::to_string(capacity) +
                                  " outside [1, 1000000]");
  }
};

template <typename Message>
class SyncLink {
 public:
  struct Counters {
    std::uint64_t sent = 0;       // messages handed to send()
    std::uint64_t overflow = 0;   // refused because the link was full
    std::uint64_t delivered = 0;  // handed out by receive()
  };

  explicit SyncLink(const SyncLinkParameters& parameters = {}) : parameters_(parameters) {
    parameters_.validate();
    ring_.resize(static_cast<std::size_t>(parameters_.capacity));
  }

  const SyncLinkParameters& parameters() const { return parameters_; }
  const Counters& counters() const { return counters_; }
  /// Messages sent but not yet received.
  int inFlight() const { return size_; }

  /// Sends a message at tick `tick` (ticks must not decrease). Returns false when the message is
  /// refused (link full): it will never arrive.
  bool send(std::int64_t tick, const Message& message) {
    if (tick < last_send_tick_)
      throw std::logic_error("SyncLink::send: tick " + std::to_string(tick) +
                             " earlier than the last send tick " + std::to_string(last_send_tick_));
    last_send_tick_ = tick;
    ++counters_.sent;
    if (size_ == parameters_.capacity) {
      ++counters_.overflow;
      return false;
    }
    Entry& entry = ring_[static_cast<std::size_t>((head_ + size_) % parameters_.capacity)];
    entry.arrival_tick = tick + parameters_.delay_ticks;
    entry.message = message;
    ++size_;
    return true;
  }

  /// Takes the oldest message that has arrived by tick `tick`. Returns false when none has.
  bool receive(std::int64_t tick, Message* message) {
    if (size_ == 0)
      return false;
    Entry& entry = ring_[static_cast<std::size_t>(head_)];
    if (entry.arrival_tick > tick)
      return false;
    *message = std::move(entry.message);
    head_ = (head_ + 1) % parameters_.capacity;
    --size_;
    ++counters_.delivered;
    return true;
  }

  /// Tick at which the oldest message in flight arrives; false when the link is empty.
  bool nextArrivalTick(std::int64_t* tick) const {
    if (size_ == 0)
      return false;
    *tick = ring_[static_cast<std::size_t>(head_)].arrival_tick;
    return true;
  }

 private:
  struct Entry {
    std::int64_t arrival_tick = 0;
    Message message{};
  };

  SyncLinkParameters parameters_;
  std::vector<Entry> ring_;
  int head_ = 0;
  int size_ = 0;
  std::int64_t last_send_tick_ = std::numeric_limits<std::int64_t>::min();
  Counters counters_;
};

}  // namespace station
}  // namespace avatar_telemanip
