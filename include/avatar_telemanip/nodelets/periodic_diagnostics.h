// A component's diagnostics, published once a second (ROS time, so /clock paces it in the
// synchronized simulation): one diagnostic_updater task with the component's hardware id.
//
// Threading: the task runs on the timer's callback queue (the nodelet's).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>

namespace avatar_telemanip {
namespace nodelets {

class PeriodicDiagnostics {
 public:
  using Task = std::function<void(diagnostic_updater::DiagnosticStatusWrapper&)>;

  void start(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name,
             const std::string& hardware_id, const std::string& task_name, Task task) {
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, node_name);
    updater_->setHardwareID(hardware_id);
    updater_->add(task_name, std::move(task));
    timer_ = nh.createTimer(ros::Duration(1.0),
                            [this](const ros::TimerEvent&) { updater_->force_update(); });
  }

 private:
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::Timer timer_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
