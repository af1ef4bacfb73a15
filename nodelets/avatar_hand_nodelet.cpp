// avatar_telemanip/AvatarHand: the avatar hand controller (control::AvatarHandController) for one
// hand, answering each hand state with channel targets and the per-finger glove brakes.
//
// Parameters: side (private, left | right); station/arms/<side>/end_effector (svh | sih, from
// config/stations/avatar.yaml) in the nodelet's namespace names the hand: its description file
// config/hands/<end_effector>.yaml gives the channels and the glove mapping
// (HandMapping::fromDescription); private, optional: comm_timeout_s (0.1),
// max_sample_age_s (0.05), future_stamp_tolerance_s (0.01), brake_on_current_a and
// brake_off_current_a (5 values each, thumb .. pinky [A]; 0.3 / 0.15); the operator's
// calibration, all three or none: calibration/open_hand, calibration/fist,
// calibration/thumb_opposed (20 glove readings each [rad]; HandMapping::calibrate sets each
// channel's gain and offset from them; without them the nominal ranges apply).
//
// Topics (station namespace): <side>/glove_state (in, GloveState from the operator station,
// tcp_nodelay; one source: the first publisher seen, another one's samples are refused, counted
// and named in diagnostics, however long the source has been silent, nodelets/single_source.h), <side>/hand_state (in, HandState from the hand), <side>/hand_command (out,
// HandCommand, one per hand state), <side>/finger_brakes (out, FingerBrakes, one per hand state,
// to the operator station). Services (private): ~hand_over (std_srvs/Trigger: the next publisher
// of glove_state is the source; logged).
//
// Threading model (real time; in the synchronized simulation all of it runs on the nodelet's
// single-threaded queue, in queue order):
//  - hand_state callback (the nodelet's own state queue and its thread, real_time/priority/state,
//    nodelets/real_time_thread.h): update(), the hand_command publish (intraprocess, direct) and
//    the finger brakes handed to the publishing thread (they cross to the operator station,
//    nodelets/deferred_publisher.h); from message pools; no allocation, no lock, no string
//    building. At 1 kHz on the manager's shared SCHED_OTHER worker threads, these publishes held
//    roscpp's process-wide topic lock while a busy machine preempted them, and the plant's
//    SCHED_FIFO loop waited for that lock;
//  - glove_state callback (the nodelet's own input queue and its one thread,
//    real_time/priority/inputs, nodelets/input_queue.h): converted to a fixed-size sample and
//    handed over wait-free;
//  - a diagnostics timer: readDiagnostics() (wait-free snapshot); rejected samples are reported
//    there and in a throttled warning, never from the hand-state path.
#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/package.h>

#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandCommand.h"
#include "avatar_telemanip/HandState.h"
#include "avatar_telemanip/control/avatar_hand_controller.h"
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

class AvatarHandNodelet : public nodelet::Nodelet {
 public:
  ~AvatarHandNodelet() override {
    state_queue_.shutdown({&state_sub_});
    inputs_.shutdown({&glove_sub_});
    publishing_.stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle input_nh = inputs_.handle(nh);  // ordered in the synchronized simulation
    ros::NodeHandle state_nh = state_queue_.handle(nh);
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    configureOrFail(getName(), "AvatarHand", [&] {
      threads_.read(nh, {ThreadRole::kState, ThreadRole::kInputs, ThreadRole::kPublisher});
      side_ = readSide(pnh);
      const std::string hand_param = "station/arms/" + side_ + "/end_effector";
      hand_ = readRequired<std::string>(nh, hand_param);
      station::AvatarHandStationParameters p;
      station::loadAvatarHandParameters(RosParameterSource(pnh), p);
      calibrated_ = p.calibration.has_value();
      try {
        controller_ = std::make_unique<control::AvatarHandController>(
            station::avatarHandMapping(ros::package::getPath("avatar_telemanip"), hand_, p),
            p.controller);
      } catch (const std::invalid_argument& e) {
        throw ParameterError("parameter '" + qualified(nh, hand_param) + "' = '" + hand_ +
                             "': " + e.what());
      }
    });

    // --- preallocate ---------------------------------------------------------------------
    const int channels = controller_->channels();
    HandCommand command_prototype;
    command_prototype.header.frame_id = "avatar/" + side_ + "/hand";
    command_prototype.target_rad.assign(static_cast<std::size_t>(channels), 0.0);
    command_pool_.init(32, command_prototype);
    FingerBrakes brakes_prototype;
    brakes_prototype.header.frame_id = "avatar/" + side_ + "/hand";
    position_scratch_ = Eigen::VectorXd::Zero(channels);
    current_scratch_ = Eigen::VectorXd::Zero(channels);

    // --- wiring ----------------------------------------------------------------------------
    command_pub_ = nh.advertise<HandCommand>(side_ + "/hand_command", 10);
    const bool direct = !inputs_.threaded();  // the synchronized simulation
    brakes_pub_.init(nh.advertise<FingerBrakes>(side_ + "/finger_brakes", 10), 32,
                     brakes_prototype, publishing_, direct);
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    state_sub_ =
        state_nh.subscribe(side_ + "/hand_state", 10, &AvatarHandNodelet::onHandState, this, fast);
    glove_sub_ =
        input_nh.subscribe(side_ + "/glove_state", 10, &AvatarHandNodelet::onGlove, this, fast);
    const std::string who = "AvatarHand " + side_;
    startControllerThreads(threads_, publishing_, inputs_, state_queue_, who);
    glove_source_.start(pnh, "glove samples", side_ + "/glove_state", who);

    diagnostics_.start(nh, getName(), "avatar_" + side_ + "_hand", "avatar " + side_ + " hand",
                       [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); },
                       controllerDiagnostics(publishing_, inputs_));
    NODELET_INFO("AvatarHand %s: %s, %d channels, %s", side_.c_str(), hand_.c_str(), channels,
                 calibrated_ ? "calibrated to the operator" : "nominal glove ranges");
  }

  // --- the hand's thread (hand_state) ----------------------------------------------------
  void onHandState(const HandState::ConstPtr& msg) {
    const int n = controller_->channels();
    const bool sized = static_cast<int>(msg->position_rad.size()) == n &&
                       static_cast<int>(msg->current_a.size()) == n;
    if (sized) {
      for (int c = 0; c < n; ++c) {
        position_scratch_[c] = msg->position_rad[c];
        current_scratch_[c] = msg->current_a[c];
      }
    }
    // The controller's clock is the time the state is handled, not its stamp: a hand state that
    // waited in the queue must not make a fresh glove sample look as if it came from the future.
    const std::int64_t now_ns = static_cast<std::int64_t>(ros::Time::now().toNSec());
    // A wrong-size hand state is passed on as such: the controller counts it and holds.
    const Eigen::VectorXd& targets =
        sized ? controller_->update(now_ns, position_scratch_, current_scratch_)
              : controller_->update(now_ns, position_scratch_.head(0), current_scratch_);

    boost::shared_ptr<HandCommand> command = command_pool_.acquire();
    command->header.stamp = msg->header.stamp;
    for (int c = 0; c < n; ++c)
      command->target_rad[c] = targets[c];
    command_pub_.publish(boost::shared_ptr<const HandCommand>(command));

    const std::array<bool, control::kGloveFingers> brakes = controller_->brakes();
    boost::shared_ptr<FingerBrakes> out = brakes_pub_.acquire();
    out->header.stamp = msg->header.stamp;
    for (int f = 0; f < control::kGloveFingers; ++f)
      out->brake[f] = brakes[f];
    brakes_pub_.publish(std::move(out));
  }

  // --- subscriber thread -----------------------------------------------------------------
  void onGlove(const ros::MessageEvent<const GloveState>& event) {
    if (!glove_source_.admit(event.getPublisherName()))
      return;  // not the operator station this hand follows
    const GloveState::ConstPtr& msg = event.getConstMessage();
    glove_scratch_.assign(msg->joints_rad.data(), msg->joints_rad.size());
    glove_scratch_.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    glove_scratch_.receipt_ns = static_cast<std::int64_t>(event.getReceiptTime().toNSec());
    glove_scratch_.sequence = msg->header.seq;
    controller_->submitGlove(glove_scratch_);
  }

  // --- diagnostics -----------------------------------------------------------------------
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    controller_->readDiagnostics(snapshot_);
    const control::AvatarHandDiagnostics& d = snapshot_;
    status.add("state", control::toString(d.state));
    status.add("ticks", d.ticks);
    status.add("glove samples accepted", d.accepted);
    std::uint64_t rejected = 0;
    for (int i = 1; i < control::kGloveStatusCount; ++i) {
      const auto reason = static_cast<control::GloveStatus>(i);
      status.add(std::string("rejected: ") + control::toString(reason), d.rejected[i]);
      rejected += d.rejected[i];
    }
    status.add("last glove status", control::toString(d.last_status));
    const bool intruded = glove_source_.report(status);
    status.add("sequence gaps", d.sequence_gaps);
    status.add("communication losses", d.comm_losses);
    status.add("invalid hand states", d.invalid_hand_states);
    status.add("brakes (bit per finger)", d.brake_mask);
    status.add("message pool misses", command_pool_.misses() + brakes_pub_.poolMisses());
    status.add("finger brakes dropped (publishing thread behind)", brakes_pub_.dropped());
    threads_.report(status);
    if (rejected > last_rejected_) {
      NODELET_WARN_THROTTLE(1.0, "AvatarHand %s: %llu glove samples rejected (last: %s)",
                            side_.c_str(), static_cast<unsigned long long>(rejected),
                            control::toString(d.last_status));
    }
    last_rejected_ = rejected;
    if (d.state == control::AvatarHandState::kHolding) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "no glove samples: holding, brakes released");
    } else if (d.state == control::AvatarHandState::kWaiting) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "waiting for the glove");
    } else if (intruded) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "glove samples from another publisher refused");
    } else if (d.last_status != control::GloveStatus::kOk) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     std::string("glove sample rejected: ") + control::toString(d.last_status));
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, control::toString(d.state));
    }
  }

  std::string side_, hand_;
  bool calibrated_ = false;
  std::unique_ptr<control::AvatarHandController> controller_;
  ThreadPlan threads_;      // before the threads that refer to it
  InputQueue state_queue_;  // state_sub_ (real time: a thread of its own)
  InputQueue inputs_;       // glove_sub_
  ros::Subscriber state_sub_, glove_sub_;
  ros::Publisher command_pub_;
  MessagePool<HandCommand> command_pool_;
  DeferredPublisher<FingerBrakes> brakes_pub_;
  PublishingThread publishing_;  // after the streams it publishes
  Eigen::VectorXd position_scratch_, current_scratch_;
  control::GloveSample glove_scratch_;
  PeriodicDiagnostics diagnostics_;
  control::AvatarHandDiagnostics snapshot_;
  std::uint64_t last_rejected_ = 0;
  SourceRule glove_source_;  // admit(): the input thread
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::AvatarHandNodelet, nodelet::Nodelet)
