// Calls a robot's recover service (std_srvs/Trigger) off the 1 kHz thread: the loop raises a
// flag (wait-free), a thread of this object makes the blocking call and logs the answer.
#pragma once

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include <ros/ros.h>
#include <std_srvs/Trigger.h>

namespace avatar_telemanip {
namespace nodelets {

class RecoverCaller {
 public:
  RecoverCaller() = default;
  RecoverCaller(const RecoverCaller&) = delete;
  RecoverCaller& operator=(const RecoverCaller&) = delete;
  ~RecoverCaller() { stop(); }

  /// service: the recover service (resolved in nh); label names the arm in the log.
  void start(ros::NodeHandle& nh, const std::string& service, const std::string& label) {
    label_ = label;
    client_ = nh.serviceClient<std_srvs::Trigger>(service);
    running_.store(true);
    thread_ = std::thread(&RecoverCaller::loop, this);
  }
  void stop() {
    running_.store(false);
    if (thread_.joinable())
      thread_.join();
  }
  /// 1 kHz thread: ask for one call. Wait-free.
  void request() { requested_.store(true, std::memory_order_relaxed); }

 private:
  void loop() {
    while (running_.load() && ros::ok()) {
      if (requested_.exchange(false)) {
        std_srvs::Trigger srv;
        if (client_.call(srv)) {
          ROS_WARN("%s: recover: %s (%s)", label_.c_str(), srv.response.success ? "ok" : "refused",
                   srv.response.message.c_str());
        } else {
          ROS_ERROR("%s: the recover service %s did not answer", label_.c_str(),
                    client_.getService().c_str());
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  std::string label_;
  ros::ServiceClient client_;
  std::atomic<bool> requested_{false};
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
