// Publishing off the 1 kHz thread: the topics that cross to the other station (AvatarFeedback,
// HandPoseCommand) and the telemetry for people and tools (telemetry, joint_states, objects).
//
// Why: ros::Publisher::publish takes roscpp's topic-manager and publication locks (blocking, and
// shared with every other publisher and subscriber of the process), allocates a callback per
// intraprocess subscriber and, for each subscriber over TCP (the other station, rviz,
// robot_state_publisher, rosbag), serialises the message into a newly allocated buffer. On the
// 1 kHz thread that is unbounded time and allocation.
//
// What this guarantees instead, on the 1 kHz thread (acquire() and publish()): no lock, no
// allocation while the pool has a free slot (a miss allocates and is counted, as MessagePool's),
// no system call except a semaphore post (sem_post: a futex wake when the publishing thread
// sleeps, never a wait). A message that finds the stream's queue full is dropped and counted
// (dropped(); the diagnostics report it): the 1 kHz thread never waits for the publishing thread.
// The publishing thread (one per nodelet, PublishingThread) publishes every stream's messages in
// the order they were handed over, each stream's at most `kCapacity` behind.
//
// What stays direct (published on the 1 kHz thread): the robot contract inside a manager
// (arm_state, arm_command, ft_raw, hand_state, hand_command): intraprocess, no serialisation
// (unless someone subscribes over TCP, e.g. rosbag: then that subscriber's serialisation runs on
// the publishing thread of the robot contract, the 1 kHz thread).
//
// In the synchronized simulation every stream publishes directly (start(direct = true)): the
// synchronized plant relies on each tick's messages being queued before the tick's marker
// (DESIGN.md, Time), which a second thread would not keep.
#pragma once

#include <semaphore.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>

#include <boost/shared_ptr.hpp>
#include <ros/publisher.h>

#include "avatar_telemanip/control/spsc_queue.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/real_time_thread.h"

namespace avatar_telemanip {
namespace nodelets {

/// The type-erased side of a stream, for the publishing thread.
class DeferredStreamBase {
 public:
  virtual ~DeferredStreamBase() = default;
  /// On the publishing thread: publishes what was handed over; returns how many.
  virtual int drain() = 0;
};

/// One thread that publishes the deferred streams of a nodelet, woken by their publish().
class PublishingThread {
 public:
  PublishingThread() { sem_init(&wake_, 0, 0); }
  PublishingThread(const PublishingThread&) = delete;
  PublishingThread& operator=(const PublishingThread&) = delete;
  ~PublishingThread() {
    stop();
    sem_destroy(&wake_);
  }

  static constexpr int kMaxStreams = 16;

  /// Registers a stream, before or after start(), from one thread (the nodelet's onInit or its
  /// single-threaded queue); throws std::length_error beyond kMaxStreams.
  void add(DeferredStreamBase* stream) {
    const int n = count_.load(std::memory_order_relaxed);
    if (n >= kMaxStreams)
      throw std::length_error("PublishingThread: more than " + std::to_string(kMaxStreams) +
                              " streams");
    streams_[static_cast<std::size_t>(n)] = stream;
    count_.store(n + 1, std::memory_order_release);
  }

  /// Starts the thread, which applies the scheduling of `role` in `plan` to itself.
  void start(ThreadPlan& plan, ThreadRole role, const std::string& who) {
    if (thread_.joinable())
      return;
    running_.store(true);
    thread_ = std::thread([this, &plan, role, who] {
      plan.applyOnThisThread(role, who);
      while (true) {
        while (sem_wait(&wake_) != 0) {
        }  // EINTR: wait again
        const int n = count_.load(std::memory_order_acquire);
        for (int i = 0; i < n; ++i)
          streams_[static_cast<std::size_t>(i)]->drain();
        if (!running_.load(std::memory_order_acquire))
          break;
      }
    });
  }

  /// Publishes what is queued, then ends the thread; idempotent.
  void stop() {
    if (!thread_.joinable())
      return;
    running_.store(false, std::memory_order_release);
    sem_post(&wake_);
    thread_.join();
  }

  /// On the 1 kHz thread: wakes the publishing thread (never blocks).
  void notify() { sem_post(&wake_); }

 private:
  sem_t wake_;
  std::array<DeferredStreamBase*, kMaxStreams> streams_{};
  std::atomic<int> count_{0};
  std::thread thread_;
  std::atomic<bool> running_{false};
};

/// One topic published from a 1 kHz thread through a PublishingThread (or directly). Publisher:
/// ros::Publisher, or anything with publish(const boost::shared_ptr<const M>&) (the tests').
template <typename M, typename Publisher = ros::Publisher>
class DeferredPublisher : public DeferredStreamBase {
 public:
  static constexpr std::size_t kCapacity = 64;  // messages queued at most (64 ms at 1 kHz)

  /// `pool_size` preallocated copies of `prototype`; with `direct`, publish() publishes on the
  /// calling thread (the synchronized simulation) and `thread` is not used.
  void init(const Publisher& publisher, std::size_t pool_size, const M& prototype,
            PublishingThread& thread, bool direct) {
    publisher_ = publisher;
    // The queue and the publishing thread each hold one message per queued slot, beyond what
    // the subscribers hold.
    pool_.init(pool_size + (direct ? 0 : kCapacity), prototype);
    direct_ = direct;
    thread_ = &thread;
    if (!direct)
      thread.add(this);
  }

  /// On the 1 kHz thread: a message to fill (from the pool).
  boost::shared_ptr<M> acquire() { return pool_.acquire(); }

  /// On the 1 kHz thread: hands the filled message over (or publishes it, direct). Returns false
  /// when the queue was full and the message dropped.
  bool publish(boost::shared_ptr<M> message) {
    return publishShared(boost::shared_ptr<const M>(std::move(message)));
  }

  /// On the 1 kHz thread: hands over a message that is not the pool's (e.g. one received, to be
  /// passed on unchanged; zero-copy). As publish().
  bool publishShared(boost::shared_ptr<const M> message) {
    if (direct_) {
      publisher_.publish(message);
      return true;
    }
    if (!queue_.push(std::move(message))) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    thread_->notify();
    return true;
  }

  int drain() override {
    int published = 0;
    boost::shared_ptr<const M> message;
    while (queue_.pop(message)) {
      publisher_.publish(message);
      message.reset();  // back to the pool once the subscribers let go
      ++published;
    }
    published_.fetch_add(static_cast<std::uint64_t>(published), std::memory_order_relaxed);
    return published;
  }

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  std::uint64_t poolMisses() const { return pool_.misses(); }

 private:
  Publisher publisher_;
  MessagePool<M> pool_;
  PublishingThread* thread_ = nullptr;
  bool direct_ = true;
  control::SpscQueue<boost::shared_ptr<const M>, kCapacity> queue_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> published_{0};
};

}  // namespace nodelets
}  // namespace avatar_telemanip
