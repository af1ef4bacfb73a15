// StationPlant synchronized over /clock (DESIGN.md, Time): tick k is stepped when every input of
// the step is there: the controllers' answers to the states of tick k - 1 (ArmCommand.tick,
// HandCommand and glove-brake stamps) and the remote plant's frames up to tick k - link_delay.
// The manager runs one worker thread (the launch files set it), so callbacks run in the order
// they were queued: the plant publishes the remote messages due at k, then the states of k, then
// queues a marker on its own queue; when the marker runs, every controller of the manager has
// answered, and a second marker runs after the plant has taken those answers. The frame of tick
// k then goes to the other station. An input is waited for once it has answered (a controller
// taring its F/T sensor does not answer yet); one that does not come within sync_timeout (wall
// clock) makes the step proceed as a missed tick (throttled warning, counted in diagnostics) and
// is not waited for again until it answers again. The first tick waits until the controllers and
// the remote plant are connected (at most sync_start_timeout). Stamps and /clock are
// tick * 1 ms. When a tick may be stepped is station::SyncGate's decision; this file carries the
// messages.
//
// Everything here runs on the nodelet's single-threaded callback queue.
#include "station_plant.h"

#include <algorithm>
#include <functional>

#include <boost/make_shared.hpp>

#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

/// A callback the plant puts on its own (single-threaded) queue: it runs after everything queued
/// before it. Preallocated once and queued again each tick.
class QueuedCall : public ros::CallbackInterface {
 public:
  explicit QueuedCall(std::function<void()> f) : f_(std::move(f)) {}
  CallResult call() override {
    f_();
    return Success;
  }

 private:
  std::function<void()> f_;
};

std::string join(const std::string& ns, const std::string& name) {
  return ns.empty() ? name : ns + "/" + name;
}

}  // namespace

void StationPlantNodelet::readSyncParameters(const ros::NodeHandle& pnh) {
  readOptional(pnh, "sync_timeout", sync_parameters_.timeout_s);
  checkRange(pnh, "sync_timeout", sync_parameters_.timeout_s, 0.001, 10.0);
  readOptional(pnh, "sync_start_timeout", sync_parameters_.start_timeout_s);
  checkRange(pnh, "sync_start_timeout", sync_parameters_.start_timeout_s, 0.0, 3600.0);
  readOptional(pnh, "publish_clock", publish_clock_);
  station::LinkModelParameters link;
  station::loadLinkModelParameters(RosParameterSource(pnh), "link_", link);
  link_ = std::make_unique<station::LinkModel>(link);
  // A message answers a state and reaches the other station with its next state at the
  // earliest: 0 ms is one tick.
  sync_parameters_.link_delay_ticks = std::max<std::int64_t>(1, link.delayTicks());
  // Before any input is subscribed; its start timeout runs from setUpSync(), syncWallS() = 0.
  gate_ = station::SyncGate(sync_parameters_, 0.0);
  const bool avatar = station_ == "avatar";
  link_ns_ = avatar ? "" : "link";
  readOptional(pnh, "link_ns", link_ns_);
  remote_ns_ = avatar ? "/operator" : "/avatar";
  readOptional(pnh, "remote_ns", remote_ns_);
}

/// Wiring of the synchronized mode. This station's controllers talk to the other station on
/// <link_ns>/<side>/...: the plant collects what they send there in answer to the states of
/// tick k into one LinkFrame (link_frames, to the remote plant) and republishes the remote
/// plant's frames there, link_delay_ms ticks after the tick they answer.
void StationPlantNodelet::setUpSync(ros::NodeHandle& nh) {
  const bool avatar = station_ == "avatar";
  const int ring = static_cast<int>(2 * sync_parameters_.link_delay_ticks + 64);
  remote_frames_.assign(static_cast<std::size_t>(ring), LinkFrame::ConstPtr());
  const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
  for (int s = 0; s < plant::kNumSides; ++s) {
    const std::string side = plant::toString(static_cast<plant::Side>(s));
    SyncSide& ss = sync_sides_[s];
    if (avatar) {
      // Out: feedback and brakes; in: pose commands and glove samples.
      ss.out_a = subscribeOut(nh, s, "feedback", ss.source_a, &LinkFrame::feedback,
                              &LinkFrame::feedback_valid);
      ss.out_b = subscribeOut(nh, s, "finger_brakes", ss.source_b, &LinkFrame::brakes,
                              &LinkFrame::brakes_valid);
      ss.in_a = nh.advertise<HandPoseCommand>(join(link_ns_, side + "/hand_pose_command"), 10);
      ss.in_b = nh.advertise<GloveState>(join(link_ns_, side + "/glove_state"), 10);
      ss.pose_pool.init(8, HandPoseCommand());
      GloveState glove;
      glove.joints_rad.assign(plant::kGloveJoints, 0.0);
      ss.glove_pool.init(8, glove);
    } else {
      ss.out_a = subscribeOut(nh, s, "hand_pose_command", ss.source_a, &LinkFrame::pose,
                              &LinkFrame::pose_valid);
      ss.out_b = subscribeOut(nh, s, "glove_state", ss.source_b, &LinkFrame::glove,
                              &LinkFrame::glove_valid);
      ss.in_a = nh.advertise<AvatarFeedback>(join(link_ns_, side + "/feedback"), 10);
      ss.in_b = nh.advertise<FingerBrakes>(join(link_ns_, side + "/finger_brakes"), 10);
      ss.feedback_pool.init(8, AvatarFeedback());
      ss.brakes_pool.init(8, FingerBrakes());
    }
  }
  LinkFrame frame_prototype;
  for (int s = 0; s < plant::kNumSides; ++s)
    frame_prototype.glove[s].joints_rad.assign(plant::kGloveJoints, 0.0);
  frame_pool_.init(16, frame_prototype);
  out_frame_ = frame_pool_.acquire();
  frame_pub_ = nh.advertise<LinkFrame>("link_frames", 100);
  frame_sub_ = nh.subscribe<LinkFrame>(remote_ns_ + "/link_frames", 100,
                                       &StationPlantNodelet::onRemoteFrame, this, fast);
  if (publish_clock_)
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
  marker_ = boost::make_shared<QueuedCall>([this]() { onControllersAnswered(); });
  marker2_ = boost::make_shared<QueuedCall>([this]() { onAnswersTaken(); });
  queue_ = nh.getCallbackQueue();
  sync_started_wall_ = ros::WallTime::now();
  watchdog_ =
      nh.createWallTimer(ros::WallDuration(std::min(0.01, sync_parameters_.timeout_s / 4.0)),
                         &StationPlantNodelet::onWatchdog, this);
}

template <typename M>
ros::Subscriber StationPlantNodelet::subscribeOut(
    ros::NodeHandle& nh,
    int side,
    const std::string& name,
    SingleSource& source,
    boost::array<M, plant::kNumSides> LinkFrame::*field,
    boost::array<std::uint8_t, plant::kNumSides> LinkFrame::*valid) {
  const std::string topic = plant::toString(static_cast<plant::Side>(side)) + ("/" + name);
  const boost::function<void(const ros::MessageEvent<const M>&)> into_open_frame =
      [this, side, field, valid, &source](const ros::MessageEvent<const M>& event) {
        if (!source.admit(event.getPublisherName()))
          return;  // not this station's controller: never reaches the other station
        ((*out_frame_).*field)[side] = *event.getConstMessage();
        ((*out_frame_).*valid)[side] = true;
      };
  return nh.subscribe<M>(join(link_ns_, topic), 10, into_open_frame);
}

void StationPlantNodelet::diagnoseSyncSources(diagnostic_updater::DiagnosticStatusWrapper& status) {
  std::uint64_t refused = 0;
  std::string intruder, sources;
  for (SyncSide& ss : sync_sides_) {
    for (SingleSource* source : {&ss.source_a, &ss.source_b}) {
      refused += source->refused();
      if (source->refused() > 0)
        intruder = source->lastRefused();
      const std::string name = source->source();
      if (!name.empty() && sources.find(name) == std::string::npos)
        sources += (sources.empty() ? "" : ", ") + name;
    }
  }
  status.add("sync: link sources", sources);
  status.add("sync: link messages refused (not the source)", refused);
  if (refused > 0)
    status.add("sync: last refused publisher", intruder);
  if (refused > sync_refused_reported_) {
    NODELET_WARN("StationPlant: refused %llu link messages from %s (the sources are %s; call "
                 "~hand_over to hand the streams over)",
                 static_cast<unsigned long long>(refused - sync_refused_reported_),
                 intruder.c_str(), sources.c_str());
  }
  sync_refused_reported_ = refused;
}

double StationPlantNodelet::syncWallS() const {
  return (ros::WallTime::now() - sync_started_wall_).toSec();
}

/// The connections the first tick waits for (bounded by sync_start_timeout): the controllers'
/// and the remote plant's. Writes what is missing into `missing`.
bool StationPlantNodelet::syncConnected(std::string& missing) const {
  missing.clear();
  auto need = [&missing](bool ok, const std::string& what) {
    if (!ok)
      missing += (missing.empty() ? "" : ", ") + what;
  };
  for (int s = 0; s < plant::kNumSides; ++s) {
    const Arm& arm = arms_[s];
    const SyncSide& ss = sync_sides_[s];
    const std::string side = plant::toString(static_cast<plant::Side>(s));
    need(arm.state_pub.getNumSubscribers() > 0 && arm.command_sub.getNumPublishers() > 0,
         side + " arm controller");
    if (arm.hand_state_pub)
      need(
          arm.hand_state_pub.getNumSubscribers() > 0 && arm.hand_command_sub.getNumPublishers() > 0,
          side + " hand controller");
    if (arm.glove_state_pub)
      need(arm.glove_state_pub.getNumSubscribers() > 0 &&
               arm.glove_brakes_sub.getNumPublishers() > 0,
           side + " glove controller");
    need(ss.in_a.getNumSubscribers() > 0 && ss.in_b.getNumSubscribers() > 0 &&
             ss.out_a.getNumPublishers() > 0 && ss.out_b.getNumPublishers() > 0,
         side + " link topics");
  }
  need(frame_pub_.getNumSubscribers() > 0 && frame_sub_.getNumPublishers() > 0,
       "the remote plant (" + remote_ns_ + "/link_frames)");
  return missing.empty();
}

/// The first tick once connected (or after the start bound); later, a tick whose inputs stalled
/// beyond the bound proceeds as a missed tick.
void StationPlantNodelet::onWatchdog(const ros::WallTimerEvent&) {
  const ros::WallTime now = ros::WallTime::now();
  const double now_s = (now - sync_started_wall_).toSec();
  if (!gate_.started()) {
    std::string missing;
    const bool connected = syncConnected(missing);
    if (gate_.startDue(connected, now_s)) {
      if (!connected) {
        NODELET_WARN("StationPlant: synchronized start after %.1f s without %s",
                     gate_.startWaitS(now_s), missing.c_str());
        if (frame_sub_.getNumPublishers() == 0)
          gate_.giveUpRemote();
      }
      syncTick(0);
    } else {
      NODELET_INFO_THROTTLE(2.0, "StationPlant: synchronized start waits for %s", missing.c_str());
    }
    return;
  }
  // Stalled: proceed as a missed tick and say which input did not come.
  if (!gate_.giveUpStalled(now_s))
    return;
  const std::int64_t k = gate_.pendingTick();
  if ((now - last_stall_warning_).toSec() >= 1.0) {
    last_stall_warning_ = now;
    const station::SyncGate::Counters& c = gate_.counters();
    NODELET_WARN(
        "StationPlant %s: tick %lld proceeded after %.0f ms without every input: a missed tick "
        "(missed so far: %llu; stalled by the left arm %llu, right arm %llu, left hand %llu, "
        "right hand %llu, remote station %llu)",
        station_.c_str(), static_cast<long long>(k + 1), 1000.0 * sync_parameters_.timeout_s,
        static_cast<unsigned long long>(c.missed_ticks),
        static_cast<unsigned long long>(c.stalled_arm[0]),
        static_cast<unsigned long long>(c.stalled_arm[1]),
        static_cast<unsigned long long>(c.stalled_hand[0]),
        static_cast<unsigned long long>(c.stalled_hand[1]),
        static_cast<unsigned long long>(c.stalled_remote));
  }
  syncTick(k + 1);
}

void StationPlantNodelet::syncAnswered(int side, station::SyncInput input, std::int64_t tick) {
  gate_.answered(side, input, tick);
  tryAdvance();
}

void StationPlantNodelet::tryAdvance() {
  if (gate_.mayStep())
    syncTick(gate_.pendingTick() + 1);
}

/// One synchronized tick: apply the answers to tick k - 1, step, hand the remote messages
/// due at k to the controllers, then the states of k (in this order on the controllers'
/// queues), then queue the marker that runs after the controllers answered.
void StationPlantNodelet::syncTick(std::int64_t k) {
  gate_.stepping(syncWallS());
  if (k > 0) {
    const std::int64_t answered = k - 1;
    for (int s = 0; s < plant::kNumSides; ++s) {
      const SyncAnswers& in = sync_answers_[s];
      if (gate_.answers(s, station::SyncInput::kArmCommand, answered))
        applyTorqueCommand(s, in.command);
      if (arms_[s].hand_state_pub && gate_.answers(s, station::SyncInput::kFingerCommand, answered))
        applyFingerCommand(s, in.fingers);
      if (arms_[s].glove_state_pub && gate_.answers(s, station::SyncInput::kGloveBrakes, answered))
        simulator_->setGloveBrakes(static_cast<plant::Side>(s), in.brakes);
    }
    if (!guardedStep())
      return;  // the clock and the states stop: the run waits, the controllers hold
  }
  const std::int64_t tick = simulator_->tick();
  ros::Time stamp;
  stamp.fromNSec(static_cast<std::uint64_t>(tick) * 1000000u);
  if (clock_pub_ && tick > 0) {
    clock_msg_.clock = stamp;
    clock_pub_.publish(clock_msg_);
  }
  deliverRemote(tick);
  publishState(stamp, tick % joint_state_every_ == 0, tick % objects_every_ == 0);
  gate_.published(tick, syncWallS());
  queue_->addCallback(marker_, reinterpret_cast<std::uint64_t>(this));
}

/// Runs after every callback queued before it: the controllers have answered tick k and their
/// answers are queued; the second marker runs after those.
void StationPlantNodelet::onControllersAnswered() {
  queue_->addCallback(marker2_, reinterpret_cast<std::uint64_t>(this));
}

void StationPlantNodelet::onAnswersTaken() {
  gate_.answersTaken(syncWallS());
  out_frame_->tick = static_cast<std::uint64_t>(gate_.pendingTick());
  frame_pub_.publish(boost::shared_ptr<const LinkFrame>(out_frame_));
  out_frame_ = frame_pool_.acquire();
  for (int s = 0; s < plant::kNumSides; ++s) {
    out_frame_->pose_valid[s] = false;
    out_frame_->glove_valid[s] = false;
    out_frame_->feedback_valid[s] = false;
    out_frame_->brakes_valid[s] = false;
  }
  tryAdvance();
}

void StationPlantNodelet::onRemoteFrame(const LinkFrame::ConstPtr& msg) {
  const std::int64_t tick = static_cast<std::int64_t>(msg->tick);
  frames_received_.fetch_add(1, std::memory_order_relaxed);
  if (tick <= delivered_up_to_) {
    // Past its tick (the run went on without it): handed over with the next tick.
    late_frames_.fetch_add(1, std::memory_order_relaxed);
    if (late_count_ < static_cast<int>(late_.size()))
      late_[static_cast<std::size_t>(late_count_++)] = msg;
  } else {
    remote_frames_[static_cast<std::size_t>(tick) % remote_frames_.size()] = msg;
  }
  gate_.remoteFrame(tick);
  tryAdvance();
}

/// The remote frames of ticks up to k - delay, in tick order, to this station's controllers.
void StationPlantNodelet::deliverRemote(std::int64_t k) {
  for (int i = 0; i < late_count_; ++i) {
    relay(*late_[static_cast<std::size_t>(i)]);
    late_[static_cast<std::size_t>(i)].reset();
  }
  late_count_ = 0;
  const std::int64_t due = k - sync_parameters_.link_delay_ticks;
  for (std::int64_t t = delivered_up_to_ + 1; t <= due; ++t) {
    LinkFrame::ConstPtr& slot = remote_frames_[static_cast<std::size_t>(t) % remote_frames_.size()];
    if (slot && static_cast<std::int64_t>(slot->tick) == t)
      relay(*slot);
    slot.reset();
  }
  delivered_up_to_ = std::max(delivered_up_to_, due);
}

bool StationPlantNodelet::dropped(std::uint64_t tick, station::LinkStream stream, int side) {
  if (link_->delivers(static_cast<std::int64_t>(tick), stream, side))
    return false;
  messages_dropped_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void StationPlantNodelet::relay(const LinkFrame& frame) {
  using station::LinkStream;
  for (int s = 0; s < plant::kNumSides; ++s) {
    SyncSide& ss = sync_sides_[s];
    relayOne(frame.pose_valid[s], frame.pose[s], frame.tick, LinkStream::kArm, s, ss.pose_pool,
             ss.in_a);
    relayOne(frame.glove_valid[s], frame.glove[s], frame.tick, LinkStream::kHand, s, ss.glove_pool,
             ss.in_b);
    relayOne(frame.feedback_valid[s], frame.feedback[s], frame.tick, LinkStream::kArm, s,
             ss.feedback_pool, ss.in_a);
    relayOne(frame.brakes_valid[s], frame.brakes[s], frame.tick, LinkStream::kHand, s,
             ss.brakes_pool, ss.in_b);
  }
}

template <typename M>
void StationPlantNodelet::relayOne(bool valid,
                                   const M& message,
                                   std::uint64_t tick,
                                   station::LinkStream stream,
                                   int side,
                                   MessagePool<M>& pool,
                                   ros::Publisher& publisher) {
  if (!valid || dropped(tick, stream, side))
    return;
  boost::shared_ptr<M> m = pool.acquire();
  *m = message;
  publisher.publish(boost::shared_ptr<const M>(m));
}

}  // namespace nodelets
}  // namespace avatar_telemanip
