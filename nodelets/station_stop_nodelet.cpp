// avatar_telemanip/StationStop: the stop a person can always reach, one per station (the station
// launch files run it standalone, a process of its own). A stop on either station holds every arm
// of both; each station holds its own arms from its own service, so a stop works with the link
// down (the station that is reached stops its own at once, and the other as soon as it hears).
//
// Parameters (private): remote_ns (the other station's namespace; avatar: /operator, operator:
// /avatar).
// Services (private): ~stop, ~release (std_srvs/Trigger): this station's request on or off. A
// release clears only this station's request: while the other station's stands, the arms hold.
// Topics (station namespace): station_stop_request (out, std_msgs/Bool, latched: this station's
// request), <remote_ns>/station_stop_request (in: the other station's; its last value stands while
// the link is down), station_stop (out, std_msgs/Bool, latched: either request; the arm nodelets
// of the station hold while it is true). Every change is logged.
#include <mutex>
#include <string>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>

#include "avatar_telemanip/nodelets/params.h"

namespace avatar_telemanip {
namespace nodelets {

class StationStopNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    configureOrFail(getName(), "StationStop", [&] {
      remote_ns_ = readRequired<std::string>(pnh, "remote_ns");
      if (remote_ns_.empty() || remote_ns_[0] != '/')
        throw ParameterError("parameter '" + qualified(pnh, "remote_ns") + "' = '" + remote_ns_ +
                             "' must be an absolute namespace (/avatar or /operator)");
    });
    request_pub_ = nh.advertise<std_msgs::Bool>("station_stop_request", 1, true);
    stop_pub_ = nh.advertise<std_msgs::Bool>("station_stop", 1, true);
    remote_sub_ = nh.subscribe(remote_ns_ + "/station_stop_request", 1,
                               &StationStopNodelet::onRemoteRequest, this);
    stop_srv_ = pnh.advertiseService("stop", &StationStopNodelet::onStop, this);
    release_srv_ = pnh.advertiseService("release", &StationStopNodelet::onRelease, this);
    std::lock_guard<std::mutex> lock(mutex_);
    publishLocked();
  }

  bool onStop(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    local_ = true;
    NODELET_WARN("StationStop: stop requested here: every arm of both stations holds");
    publishLocked();
    res.success = true;
    res.message = "stopped: every arm holds until released on each station that stopped";
    return true;
  }

  bool onRelease(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    local_ = false;
    NODELET_WARN("StationStop: this station's stop released%s",
                 remote_ ? "; the other station's stop stands, the arms hold" : "");
    publishLocked();
    res.success = !remote_;
    res.message = remote_ ? "released here; the other station's stop still holds the arms"
                          : "released: the arms fade in with fresh commands";
    return true;
  }

  void onRemoteRequest(const std_msgs::Bool::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->data != remote_)
      NODELET_WARN("StationStop: the other station's stop %s", msg->data ? "set" : "released");
    remote_ = msg->data;
    publishLocked();
  }

  void publishLocked() {
    std_msgs::Bool request;
    request.data = local_;
    request_pub_.publish(request);
    std_msgs::Bool stop;
    stop.data = local_ || remote_;
    stop_pub_.publish(stop);
  }

  std::string remote_ns_;
  std::mutex mutex_;  // the service and subscriber threads (not a control path)
  bool local_ = false;
  bool remote_ = false;
  ros::Publisher request_pub_, stop_pub_;
  ros::Subscriber remote_sub_;
  ros::ServiceServer stop_srv_, release_srv_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::StationStopNodelet, nodelet::Nodelet)
