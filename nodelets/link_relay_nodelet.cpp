// avatar_telemanip/LinkRelay: the network between the stations in real time, with a delay and
// drops: what one station sends the other passes a delay queue (launch/sim.launch delay_ms, drop;
// the station launches' link_delay_ms, link_drop). The synchronized mode does not use it: there
// the plants carry the link themselves, in ticks (StationPlant, sync:=true).
//
// Parameters (private): direction (to_avatar | to_operator); optional: delay_ms (0, [0, 10000]),
// drop (0, the fraction [0, 1] of messages dropped, decided per message from its stamp's tick,
// its stream and side by station::LinkModel, as in the synchronized mode), drop_seed (1),
// from_ns and to_ns (to_avatar: /operator/link -> /avatar; to_operator: /avatar ->
// /operator/link).
//
// Topics, per side: to_avatar: <from_ns>/<side>/hand_pose_command and glove_state (in) ->
// <to_ns>/<side>/... (out); to_operator: <from_ns>/<side>/feedback and finger_brakes (in) ->
// <to_ns>/<side>/... (out). A message goes out delay_ms after it came in, in arrival order per
// stream; the same message object (zero-copy).
//
// One source per stream (nodelets/single_source.h): the first publisher seen is the stream's
// source, another one's messages are refused (counted, named in diagnostics, logged once per
// diagnostics period), however long the source has been silent; ~hand_over (std_srvs/Trigger)
// makes the next publisher of each stream its source. The receiving station sees one publisher
// (this relay), so the rule is applied here, where the publishers are still told apart.
//
// Threading model: the subscription callbacks (the nodelet's single-threaded queue) push each
// message into its stream's single-producer single-consumer ring (wait-free, preallocated); a
// relay thread (steady clock) publishes what is due. A full ring drops the message (counted).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/real_time_thread.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"
#include "avatar_telemanip/nodelets/single_source.h"
#include "avatar_telemanip/station/link_model.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kRingSize = 2048;  // > 1 s of a 1 kHz stream

/// One delayed stream of one message type.
class DelayedStreamBase {
 public:
  virtual ~DelayedStreamBase() = default;
  /// Publishes every message due at `now`.
  virtual void flush(Clock::time_point now) = 0;
  std::atomic<std::uint64_t> relayed{0}, dropped{0}, overflow{0};
  /// The stream's one source (the station that publishes it); others are refused.
  SingleSource source;
};

template <typename M>
class DelayedStream : public DelayedStreamBase {
 public:
  DelayedStream(ros::NodeHandle& nh,
                const std::string& from,
                const std::string& to,
                Clock::duration delay,
                const station::LinkModel& link,
                station::LinkStream stream,
                int side)
      : delay_(delay), link_(link), stream_(stream), side_(side) {
    ring_.resize(kRingSize);
    pub_ = nh.advertise<M>(to, 10);
    sub_ = nh.subscribe(from, 10, &DelayedStream::onMessage, this,
                           ros::TransportHints().tcpNoDelay());
  }

  void flush(Clock::time_point now) override {
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    while (tail != head && ring_[tail].due <= now) {
      pub_.publish(ring_[tail].msg);
      ring_[tail].msg.reset();
      tail = (tail + 1) % kRingSize;
      relayed.fetch_add(1, std::memory_order_relaxed);
    }
    tail_.store(tail, std::memory_order_release);
  }

 private:
  struct Entry {
    Clock::time_point due;
    boost::shared_ptr<const M> msg;
  };

  void onMessage(const ros::MessageEvent<const M>& event) {
    if (!source.admit(event.getPublisherName()))
      return;  // not the station this stream comes from: never forwarded
    const boost::shared_ptr<const M>& msg = event.getConstMessage();
    const std::int64_t tick = station::LinkModel::tickOfStampNs(
        static_cast<std::int64_t>(msg->header.stamp.toNSec()));
    if (!link_.delivers(tick, stream_, side_)) {
      dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = (head + 1) % kRingSize;
    if (next == tail_.load(std::memory_order_acquire)) {
      overflow.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    ring_[head].due = Clock::now() + delay_;
    ring_[head].msg = msg;
    head_.store(next, std::memory_order_release);
  }

  Clock::duration delay_;
  const station::LinkModel& link_;  // the nodelet's
  station::LinkStream stream_;
  int side_;
  std::vector<Entry> ring_;
  std::atomic<std::size_t> head_{0}, tail_{0};
  ros::Publisher pub_;
  ros::Subscriber sub_;
};

}  // namespace

class LinkRelayNodelet : public nodelet::Nodelet {
 public:
  ~LinkRelayNodelet() override {
    running_.store(false);
    if (thread_.joinable())
      thread_.join();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    station::LinkModelParameters link;
    link.delay_s = 0.0;
    std::string from_ns, to_ns;
    configureOrFail(getName(), "LinkRelay", [&] {
      direction_ = readRequired<std::string>(pnh, "direction");
      if (direction_ != "to_avatar" && direction_ != "to_operator") {
        throw ParameterError("parameter '" + qualified(pnh, "direction") + "' = '" + direction_ +
                             "' must be to_avatar or to_operator");
      }
      station::loadLinkModelParameters(RosParameterSource(pnh), "", link);
      link_ = std::make_unique<station::LinkModel>(link);
      const bool to_avatar = direction_ == "to_avatar";
      from_ns = to_avatar ? "/operator/link" : "/avatar";
      to_ns = to_avatar ? "/avatar" : "/operator/link";
      readOptional(pnh, "from_ns", from_ns);
      readOptional(pnh, "to_ns", to_ns);
      threads_.read(nh, {ThreadRole::kInputs});  // the flush thread: on the command path
    });
    delay_ms_ = link.delay_s * 1000.0;
    const auto delay = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(link.delay_s));
    const station::LinkModel& l = *link_;
    for (int side = 0; side < 2; ++side) {
      const std::string name = side == 0 ? "left" : "right";
      const std::string from = from_ns + "/" + name + "/";
      const std::string to = to_ns + "/" + name + "/";
      if (direction_ == "to_avatar") {
        streams_.push_back(std::make_unique<DelayedStream<HandPoseCommand>>(
            nh, from + "hand_pose_command", to + "hand_pose_command", delay, l, station::LinkStream::kArm, side));
        streams_.push_back(std::make_unique<DelayedStream<GloveState>>(
            nh, from + "glove_state", to + "glove_state", delay, l, station::LinkStream::kHand, side));
      } else {
        streams_.push_back(std::make_unique<DelayedStream<AvatarFeedback>>(
            nh, from + "feedback", to + "feedback", delay, l, station::LinkStream::kArm, side));
        streams_.push_back(std::make_unique<DelayedStream<FingerBrakes>>(
            nh, from + "finger_brakes", to + "finger_brakes", delay, l, station::LinkStream::kHand, side));
      }
    }
    hand_over_server_ = pnh.advertiseService("hand_over", &LinkRelayNodelet::onHandOver, this);
    diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    diagnostics_->setHardwareID("link_" + direction_);
    diagnostics_->add("link " + direction_, this, &LinkRelayNodelet::diagnose);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0),
                           [this](const ros::WallTimerEvent&) { diagnostics_->force_update(); });
    running_.store(true);
    thread_ = std::thread(&LinkRelayNodelet::loop, this);
    NODELET_INFO("LinkRelay %s: %s -> %s, delay %.1f ms, drop %.3f", direction_.c_str(),
                 from_ns.c_str(), to_ns.c_str(), delay_ms_, link.drop);
  }

  /// A person's explicit hand-over: on every stream the next publisher seen is the source.
  bool onHandOver(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    for (auto& stream : streams_)
      stream->source.handOver();
    res.success = true;
    res.message = "the next publisher of each stream is its source";
    NODELET_WARN("LinkRelay %s: streams handed over by a hand_over call", direction_.c_str());
    return true;
  }

  void loop() {
    threads_.applyOnThisThread(ThreadRole::kInputs, "LinkRelay " + direction_);
    const auto period = std::chrono::microseconds(250);
    auto next = Clock::now();
    while (running_.load(std::memory_order_relaxed) && ros::ok()) {
      next = std::max(next + period, Clock::now() - period);
      std::this_thread::sleep_until(next);
      const Clock::time_point now = Clock::now();
      for (auto& stream : streams_)
        stream->flush(now);
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    std::uint64_t relayed = 0, dropped = 0, overflow = 0, refused = 0;
    std::string source, intruder;
    for (const auto& stream : streams_) {
      relayed += stream->relayed.load();
      dropped += stream->dropped.load();
      overflow += stream->overflow.load();
      refused += stream->source.refused();
      if (source.empty())
        source = stream->source.source();
      if (intruder.empty())
        intruder = stream->source.lastRefused();
    }
    status.add("source", source);
    status.add("messages refused (not the source)", refused);
    if (!intruder.empty())
      status.add("last refused publisher", intruder);
    status.add("delay [ms]", delay_ms_);
    status.add("messages relayed", relayed);
    status.add("messages dropped (as told)", dropped);
    status.add("messages lost (queue full)", overflow);
    threads_.report(status);
    if (refused > last_refused_) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "refusing another publisher than the source: " + intruder);
      NODELET_WARN("LinkRelay %s: refused %llu messages from %s (the source is %s; call "
                   "~hand_over to hand the streams over)",
                   direction_.c_str(), static_cast<unsigned long long>(refused - last_refused_),
                   intruder.c_str(), source.c_str());
    } else if (overflow > 0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "delay queue overflowed");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "relaying");
    }
    last_refused_ = refused;
  }

  std::string direction_;
  double delay_ms_ = 0.0;  // [ms]
  std::unique_ptr<station::LinkModel> link_;  // which messages arrive (streams_ refer to it)
  std::vector<std::unique_ptr<DelayedStreamBase>> streams_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  ros::WallTimer diagnostics_timer_;
  ros::ServiceServer hand_over_server_;
  std::uint64_t last_refused_ = 0;  // the diagnostics thread's
  std::atomic<bool> running_{false};
  ThreadPlan threads_;  // before the thread that refers to it
  std::thread thread_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::LinkRelayNodelet, nodelet::Nodelet)
