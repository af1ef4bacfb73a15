// A nodelet's own callback queue with one spinner thread, for the inputs that are handed over
// wait-free to the 1 kHz path (F/T samples, commands, feedback, glove readings) and must not wait
// behind the nodelet's single-threaded queue (the robot-state callback, publishers, timers,
// dynamic_reconfigure and diagnostics).
//
// Why not the nodelet's multi-threaded queue: a nodelet that is unloaded while one of its
// callbacks runs is destroyed by that worker thread once the callback returns (nodelet's queues
// hold the nodelet as their tracked object), after the manager has already dropped both of the
// nodelet's queues; the queue of the running callback stays alive with it, the other one does not.
// A nodelet with subscriptions on both of its queues then unsubscribes, in its destructor, from a
// destroyed queue, and a plant publishing in between enqueues into it (AddressSanitizer: SEGV in
// ros::Subscription::removeCallback and ros::Subscription::handleMessage during the teardown of
// sim_launch.test). A queue of the nodelet's own holds no reference to the nodelet, so the
// nodelet's destructor stops its thread (waiting for a running callback) and unsubscribes while
// the queue still exists; everything else stays on the single-threaded queue.
//
// In the synchronized simulation (the station parameter ordered_inputs, set by the launch files
// from sync) the inputs stay on the nodelet's single-threaded queue instead: its manager runs one
// worker thread and relies on every callback running in the order it was queued (DESIGN.md,
// Time; the plant's markers), which a thread of this queue would not keep; with one queue per
// nodelet the unload is safe there too.
//
// The same class carries each controller's robot-state subscription in real time (its own queue
// and thread, so that the 1 kHz answer does not wait behind the manager's shared worker threads
// and their other nodelets): the thread sets its own scheduling at its start
// (nodelets/real_time_thread.h), which a roscpp spinner thread could not.
//
// Usage: handle() gives a NodeHandle for the subscriptions; start() after subscribing, with the
// thread's scheduling; the nodelet's destructor calls shutdown() with those subscribers first.
#pragma once

#include <atomic>
#include <initializer_list>
#include <memory>
#include <string>
#include <thread>

#include <ros/callback_queue.h>
#include <ros/ros.h>

#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/real_time_thread.h"

namespace avatar_telemanip {
namespace nodelets {

class InputQueue {
 public:
  InputQueue() = default;
  InputQueue(const InputQueue&) = delete;
  InputQueue& operator=(const InputQueue&) = delete;
  ~InputQueue() { stop(); }

  /// A copy of `base` (its namespace and remappings) whose callbacks go to this queue; with
  /// `ordered`, `base` itself (the nodelet's single-threaded queue) and no thread of its own.
  ros::NodeHandle handle(const ros::NodeHandle& base, bool ordered) {
    ordered_ = ordered;
    if (ordered)
      return base;
    ros::NodeHandle h(base);
    h.setCallbackQueue(&queue_);
    return h;
  }
  /// As above, ordered as the station parameter ordered_inputs of `base` says (the synchronized
  /// simulation; false when absent).
  ros::NodeHandle handle(const ros::NodeHandle& base) {
    bool ordered = false;
    readOptional(base, "ordered_inputs", ordered);
    return handle(base, ordered);
  }
  /// Starts the thread (once; none with ordered inputs), which applies the scheduling of `role`
  /// in `plan` to itself (recording the outcome there) before it takes the first callback.
  void start(ThreadPlan& plan, ThreadRole role, const std::string& who) {
    run([&plan, role, who] { plan.applyOnThisThread(role, who); });
  }
  /// Starts the thread at the default scheduling (SCHED_OTHER).
  void start() {
    run([] {});
  }
  /// Stops the thread (returns once a running callback has returned); idempotent.
  void stop() {
    running_.store(false);
    if (thread_.joinable())
      thread_.join();
  }
  /// Whether callbacks run on a thread of this queue (false with ordered inputs).
  bool threaded() const { return !ordered_; }
  /// Stops the thread, then unsubscribes `subscribers` from this queue while it exists.
  void shutdown(std::initializer_list<ros::Subscriber*> subscribers) {
    stop();
    for (ros::Subscriber* s : subscribers)
      s->shutdown();
  }

 private:
  ros::CallbackQueue queue_;
  /// The thread: `setup` on it first, then the queue's callbacks until stop().
  template <typename Setup>
  void run(Setup setup) {
    if (thread_.joinable() || ordered_)
      return;
    running_.store(true);
    thread_ = std::thread([this, setup] {
      setup();
      while (running_.load(std::memory_order_relaxed))
        queue_.callAvailable(ros::WallDuration(0.05));
    });
  }

  std::thread thread_;
  std::atomic<bool> running_{false};
  bool ordered_ = false;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
