// A component's diagnostics on /diagnostics, once a second: one status (named "<node>: <task>",
// as diagnostic_updater names it, with the component's hardware id) built by the component's
// task on the timer's callback queue (the nodelet's single-threaded one, so the task sees the
// nodelet's members as its other callbacks do).
//
// Where the status is published: in real time, on the nodelet's publishing thread
// (nodelets/deferred_publisher.h), not on the manager's SCHED_OTHER worker thread that ran the
// timer. ros::Publisher::publish holds roscpp's process-wide topic lock while it serialises; a
// worker thread that a busy machine preempts inside it keeps the SCHED_FIFO 1 kHz threads of the
// whole manager waiting for that lock (a priority inversion: the plant's loop stalled for
// milliseconds with two busy processes). The publishing thread runs at an RT priority below the
// 1 kHz threads, so nothing at normal priority preempts it inside the lock. In the synchronized
// simulation (no publishing thread) the timer's thread publishes.
//
// Time: ROS time (/clock paces it in the synchronized simulation), or the wall clock, for a
// component that must report while /clock stands still (the synchronized plant).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <boost/make_shared.hpp>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/ros.h>

#include "avatar_telemanip/nodelets/deferred_publisher.h"

namespace avatar_telemanip {
namespace nodelets {

class PeriodicDiagnostics {
 public:
  using Task = std::function<void(diagnostic_updater::DiagnosticStatusWrapper&)>;

  struct Options {
    PublishingThread* publishing = nullptr;  // publish there (real time); nullptr: directly
    bool wall_clock = false;                 // a wall timer instead of a ROS-time one
  };

  /// Starts the timer. `node_name` is the nodelet's (getName(), with its leading '/').
  void start(ros::NodeHandle& nh, const std::string& node_name, const std::string& hardware_id,
             const std::string& task_name, Task task, Options options) {
    name_ = (!node_name.empty() && node_name[0] == '/' ? node_name.substr(1) : node_name) + ": " +
            task_name;
    hardware_id_ = hardware_id;
    task_ = std::move(task);
    const ros::Publisher publisher = nh.advertise<diagnostic_msgs::DiagnosticArray>(
        "/diagnostics", 10);
    diagnostic_msgs::DiagnosticArray prototype;
    prototype.status.resize(1);
    publisher_.init(publisher, 2, prototype,
                    options.publishing != nullptr ? *options.publishing : unused_thread_,
                    options.publishing == nullptr);
    if (options.wall_clock) {
      wall_timer_ = nh.createWallTimer(ros::WallDuration(1.0),
                                       [this](const ros::WallTimerEvent&) { publishNow(); });
    } else {
      timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { publishNow(); });
    }
  }

  /// Builds and publishes the status now (the timer's callback queue).
  void publishNow() {
    diagnostic_updater::DiagnosticStatusWrapper status;
    status.name = name_;
    status.level = diagnostic_msgs::DiagnosticStatus::ERROR;
    status.message = "No message was set";
    status.hardware_id = hardware_id_;
    task_(status);
    auto message = boost::make_shared<diagnostic_msgs::DiagnosticArray>();
    message->header.stamp = ros::Time::now();
    message->status.push_back(std::move(status));
    publisher_.publishShared(std::move(message));
  }

  /// Statuses the publishing thread had no room for (it was more than a minute behind).
  std::uint64_t dropped() const { return publisher_.dropped(); }

 private:
  std::string name_, hardware_id_;
  Task task_;
  PublishingThread unused_thread_;  // never started: the direct case
  DeferredPublisher<diagnostic_msgs::DiagnosticArray> publisher_;
  ros::Timer timer_;
  ros::WallTimer wall_timer_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
