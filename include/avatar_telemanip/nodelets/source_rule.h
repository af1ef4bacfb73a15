// The one-source rule of one input stream of a nodelet, with what people need around it: the
// rule itself (SingleSource, nodelets/single_source.h), the ~hand_over service that hands the
// stream to the next publisher (logged), and the diagnostics and throttled warning that name a
// refused publisher.
//
// Threading: admit() on the stream's subscriber thread; the service on the nodelet's queue;
// report() on the diagnostics callback (one thread).
#pragma once

#include <cstdint>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include "avatar_telemanip/nodelets/single_source.h"

namespace avatar_telemanip {
namespace nodelets {

class SourceRule {
 public:
  /// `stream`: what the diagnostics call it (e.g. "glove samples"); `who`: the log prefix
  /// (e.g. "AvatarHand right"); `topic`: the stream's topic, for the messages.
  void start(ros::NodeHandle& pnh, const std::string& stream, const std::string& topic,
             const std::string& who) {
    stream_ = stream;
    topic_ = topic;
    who_ = who;
    server_ = pnh.advertiseService("hand_over", &SourceRule::onHandOver, this);
  }

  /// On the subscriber thread: true when `publisher` (ros::MessageEvent::getPublisherName()) is
  /// the stream's source.
  bool admit(const std::string& publisher) { return source_.admit(publisher); }

  /// Adds the rule's state to the status; true when a publisher was refused since the last call.
  bool report(diagnostic_updater::DiagnosticStatusWrapper& status) {
    const std::uint64_t refused = source_.refused();
    status.add(stream_ + " source", source_.source());
    status.add(stream_ + " refused (not the source)", refused);
    status.add(stream_ + " hand-overs", source_.handOvers());
    if (refused > 0)
      status.add(stream_ + ": last refused publisher", source_.lastRefused());
    const bool refused_now = refused > reported_;
    if (refused_now) {
      ROS_WARN_THROTTLE(1.0, "%s: refused %llu %s from %s on %s (the source is %s; call "
                             "~hand_over to hand the stream over)",
                        who_.c_str(), static_cast<unsigned long long>(refused - reported_),
                        stream_.c_str(), source_.lastRefused().c_str(), topic_.c_str(),
                        source_.source().c_str());
    }
    reported_ = refused;
    return refused_now;
  }

  std::uint64_t refused() const { return source_.refused(); }

 private:
  bool onHandOver(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    source_.handOver();
    res.success = true;
    res.message = "the next publisher of " + topic_ + " is the source of the " + stream_;
    ROS_WARN("%s: %s handed over by a hand_over call: the next publisher of %s is followed",
             who_.c_str(), stream_.c_str(), topic_.c_str());
    return true;
  }

  SingleSource source_;
  std::string stream_, topic_, who_;
  ros::ServiceServer server_;
  std::uint64_t reported_ = 0;  // report()'s
};

}  // namespace nodelets
}  // namespace avatar_telemanip
