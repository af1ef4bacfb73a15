// avatar_telemanip/OperatorHand: the operator side of one hand. It passes the glove's readings to
// the avatar station (all hand-specific knowledge is there) and applies the avatar's per-finger
// brake states to the glove (control::OperatorHandController: stale or missing brake states
// release every brake).
//
// Parameters (private): side (left | right); optional: avatar_ns ("/avatar"), brake_timeout_s
// (0.1), brake_max_age_s (0.1).
//
// Topics: <side>/glove_state (in, GloveState from the glove, station namespace),
// <avatar_ns>/<side>/glove_state (out, the same message; its subscribers ask for tcp_nodelay),
// <avatar_ns>/<side>/finger_brakes (in, FingerBrakes, tcp_nodelay; one source: the first
// publisher seen, another one's brake states are refused, counted and named in diagnostics,
// however long the source has been silent, nodelets/single_source.h), <side>/glove_brakes (out,
// FingerBrakes to the glove, one per glove sample). Services (private): ~hand_over
// (std_srvs/Trigger: the next publisher of finger_brakes is the source; logged).
//
// Threading model (real time; in the synchronized simulation all of it runs on the nodelet's
// single-threaded queue, in queue order):
//  - glove_state callback (the nodelet's own state queue and its thread,
//    real_time/priority/state, nodelets/real_time_thread.h): hands the message to the
//    publishing thread for the avatar station (zero-copy, never touched again,
//    nodelets/deferred_publisher.h), update() and the glove_brakes publish (intraprocess,
//    direct) from a message pool; no allocation, no lock;
//  - finger_brakes callback (the nodelet's own input queue and its one thread,
//    real_time/priority/inputs, nodelets/input_queue.h): handed over wait-free;
//  - a diagnostics timer reads counters the glove path stores atomically.
#include <array>
#include <atomic>
#include <memory>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "avatar_telemanip/nodelets/controller_threads.h"
#include "avatar_telemanip/nodelets/deferred_publisher.h"
#include "avatar_telemanip/nodelets/input_queue.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/periodic_diagnostics.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"
#include "avatar_telemanip/nodelets/source_rule.h"
#include "avatar_telemanip/station/hand_parameters.h"

namespace avatar_telemanip {
namespace nodelets {

class OperatorHandNodelet : public nodelet::Nodelet {
 public:
  ~OperatorHandNodelet() override {
    state_queue_.shutdown({&glove_sub_});
    inputs_.shutdown({&brakes_sub_});
    publishing_.stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle input_nh = inputs_.handle(nh);  // ordered in the synchronized simulation
    ros::NodeHandle state_nh = state_queue_.handle(nh);
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string avatar_ns = "/avatar";
    configureOrFail(getName(), "OperatorHand", [&] {
      threads_.read(nh, {ThreadRole::kState, ThreadRole::kInputs, ThreadRole::kPublisher});
      side_ = readSide(pnh);
      readOptional(pnh, "avatar_ns", avatar_ns);
      control::OperatorHandParameters p;
      station::loadOperatorHandParameters(RosParameterSource(pnh), p);
      controller_ = std::make_unique<control::OperatorHandController>(p);
    });

    // --- preallocate ---------------------------------------------------------------------
    FingerBrakes prototype;
    prototype.header.frame_id = "operator/" + side_ + "/hand";
    brakes_pool_.init(32, prototype);

    // --- wiring ----------------------------------------------------------------------------
    const std::string remote = avatar_ns + "/" + side_ + "/";
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    const bool direct = !inputs_.threaded();  // the synchronized simulation
    remote_glove_pub_.init(nh.advertise<GloveState>(remote + "glove_state", 10), 0, GloveState(),
                           publishing_, direct);
    glove_brakes_pub_ = nh.advertise<FingerBrakes>(side_ + "/glove_brakes", 10);
    glove_sub_ =
        state_nh.subscribe(side_ + "/glove_state", 10, &OperatorHandNodelet::onGlove, this, fast);
    brakes_sub_ = input_nh.subscribe(remote + "finger_brakes", 10, &OperatorHandNodelet::onBrakes,
                                     this, fast);
    const std::string who = "OperatorHand " + side_;
    startControllerThreads(threads_, publishing_, inputs_, state_queue_, who);
    brakes_source_.start(pnh, "brake states", remote + "finger_brakes", who);

    diagnostics_.start(nh, getName(), "operator_" + side_ + "_hand", "operator " + side_ + " hand",
                       [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); },
                       controllerDiagnostics(publishing_, inputs_));
    NODELET_INFO("OperatorHand %s: glove -> %sglove_state, %sfinger_brakes -> glove", side_.c_str(),
                 remote.c_str(), remote.c_str());
  }

  // --- the glove's thread ----------------------------------------------------------------
  void onGlove(const GloveState::ConstPtr& msg) {
    remote_glove_pub_.publishShared(msg);  // the glove's own message, to the avatar station
    const std::array<bool, control::kGloveFingers>& brakes =
        controller_->update(static_cast<std::int64_t>(ros::Time::now().toNSec()));
    boost::shared_ptr<FingerBrakes> out = brakes_pool_.acquire();
    out->header.stamp = msg->header.stamp;
    for (int f = 0; f < control::kGloveFingers; ++f)
      out->brake[f] = brakes[f];
    glove_brakes_pub_.publish(boost::shared_ptr<const FingerBrakes>(out));
    fresh_.store(controller_->fresh(), std::memory_order_relaxed);
    accepted_.store(controller_->acceptedSamples(), std::memory_order_relaxed);
    stale_.store(controller_->staleSamples(), std::memory_order_relaxed);
    timeouts_.store(controller_->timeouts(), std::memory_order_relaxed);
    glove_samples_.fetch_add(1, std::memory_order_relaxed);
  }

  // --- subscriber thread -----------------------------------------------------------------
  void onBrakes(const ros::MessageEvent<const FingerBrakes>& event) {
    if (!brakes_source_.admit(event.getPublisherName()))
      return;  // not the avatar station whose hand this glove feels
    const FingerBrakes::ConstPtr& msg = event.getConstMessage();
    control::BrakeSample sample;
    for (int f = 0; f < control::kGloveFingers; ++f)
      sample.brake[f] = msg->brake[f];
    sample.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    controller_->submitBrakes(sample);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    status.add("glove samples forwarded", glove_samples_.load());
    status.add("brake states accepted", accepted_.load());
    status.add("brake states stale", stale_.load());
    status.add("brake timeouts (all released)", timeouts_.load());
    status.add("glove samples dropped (publishing thread behind)", remote_glove_pub_.dropped());
    const bool intruded = brakes_source_.report(status);
    threads_.report(status);
    if (glove_samples_.load() == 0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no glove samples");
    } else if (!fresh_.load()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "no brake states from the avatar: brakes released");
    } else if (intruded) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "brake states from another publisher refused");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "forwarding, brakes applied");
    }
  }

  std::string side_;
  std::unique_ptr<control::OperatorHandController> controller_;
  ThreadPlan threads_;      // before the threads that refer to it
  InputQueue state_queue_;  // glove_sub_ (real time: a thread of its own)
  InputQueue inputs_;       // brakes_sub_
  ros::Subscriber glove_sub_, brakes_sub_;
  DeferredPublisher<GloveState> remote_glove_pub_;  // to the avatar station
  ros::Publisher glove_brakes_pub_;
  MessagePool<FingerBrakes> brakes_pool_;
  PeriodicDiagnostics diagnostics_;
  std::atomic<bool> fresh_{false};
  std::atomic<std::uint64_t> accepted_{0}, stale_{0}, timeouts_{0}, glove_samples_{0};
  PublishingThread publishing_;  // after the stream it publishes
  SourceRule brakes_source_;     // admit(): the input thread
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::OperatorHandNodelet, nodelet::Nodelet)
