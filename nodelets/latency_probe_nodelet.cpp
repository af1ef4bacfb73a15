// avatar_telemanip/LatencyPublisher and avatar_telemanip/LatencySubscriber: a pair of nodelets
// that measure the message latency, publish to callback, of the package's 1 kHz messages
// (ArmState, HandPoseCommand, AvatarFeedback), and the period error of a 1 kHz steady-clock loop
// run as StationPlant runs its own (sleep_until on a fixed grid, resync after a long overrun).
// Load both into one manager for the intra-process (zero-copy) figure, or into two managers for
// the figure between processes (TCP with tcp_nodelay, or UDP). scripts/bench_ros.sh runs the cases.
//
// The header stamp carries the send time on the steady clock (CLOCK_MONOTONIC, nanoseconds since
// boot, one clock for every process of the host), not ROS time: both ends must run on one host.
//
// LatencyPublisher parameters (private): rate_hz (1000), warmup (500 ticks once every topic has
// a subscriber), samples (10000 ticks recorded after the warm-up), overrun_resync (0.01 s),
// output ("" = the summary is only logged; else a YAML file written once `samples` are recorded).
// Topics (node namespace, out): latency_probe/arm_state (ArmState),
// latency_probe/hand_pose_command (HandPoseCommand), latency_probe/avatar_feedback
// (AvatarFeedback); each is stamped just before its own publish, in that order, every tick. The
// loop keeps publishing after its recording is done, so a subscriber that started late completes.
// Its summary: period_error |wake(k) - wake(k-1) - period|, wake_lateness wake(k) - target(k), and
// publish_duration (wake to the return of the third publish()), the costs inside each latency.
//
// LatencySubscriber parameters (private): transport (tcp_nodelay | tcp | udp; no effect inside a
// manager), queue_size (100, so that a late callback thread queues rather than drops), warmup
// (500 messages per topic), samples (10000 per topic), output (as the publisher's; written once
// every topic has `samples`, or at unload with what was recorded).
//
// Threading model:
//  - publisher: one std::thread (steady clock) runs the loop, fills messages from pools and
//    records the period error into preallocated buffers (no allocation, no lock, no string);
//    a ros::WallTimer (callback thread) sees the subscribers arrive and writes the summary once
//    the loop has stored its last sample (release/acquire on an atomic flag);
//  - subscriber: the nodelet's single-threaded callback queue serves the three topics, so the
//    preallocated buffers need no lock; the summary is written from that thread after the last
//    sample, or from the destructor (the queue is stopped then).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/nodelets/fixed_rate_schedule.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

constexpr int kNumTopics = 3;
constexpr std::array<const char*, kNumTopics> kTopicNames = {"arm_state", "hand_pose_command",
                                                             "avatar_feedback"};
constexpr int kMaxSamples = 1000000;  // 1000 s at 1 kHz

std::int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch())
      .count();
}

/// Durations [ns] in a buffer sized once; push() is wait-free and never allocates.
class DurationRecord {
 public:
  void reserve(std::size_t capacity) { values_ns_.assign(capacity, 0); }
  bool full() const { return count_ >= values_ns_.size(); }
  std::size_t count() const { return count_; }
  void push(std::int64_t value_ns) {
    if (count_ < values_ns_.size())
      values_ns_[count_++] = value_ns;
  }

  struct Summary {
    std::size_t count = 0;
    double median_us = 0.0;  // [us]
    double p99_us = 0.0;     // [us] nearest rank
    double max_us = 0.0;     // [us]
    double mean_us = 0.0;    // [us]
  };

  /// Sorts a copy (called once, after the measurement).
  Summary summarize() const {
    Summary s;
    s.count = count_;
    if (count_ == 0)
      return s;
    std::vector<std::int64_t> sorted(values_ns_.begin(),
                                     values_ns_.begin() + static_cast<std::ptrdiff_t>(count_));
    std::sort(sorted.begin(), sorted.end());
    const auto rank = [&](double q) {
      const std::size_t r = static_cast<std::size_t>(q * static_cast<double>(count_) + 0.999999);
      return sorted[std::min(count_, std::max<std::size_t>(r, 1)) - 1];
    };
    double sum_ns = 0.0;
    for (const std::int64_t v : sorted)
      sum_ns += static_cast<double>(v);
    s.median_us = static_cast<double>(rank(0.5)) * 1e-3;
    s.p99_us = static_cast<double>(rank(0.99)) * 1e-3;
    s.max_us = static_cast<double>(sorted.back()) * 1e-3;
    s.mean_us = sum_ns / static_cast<double>(count_) * 1e-3;
    return s;
  }

 private:
  std::vector<std::int64_t> values_ns_;
  std::size_t count_ = 0;
};

void writeSummary(std::FILE* out, const char* key, const DurationRecord::Summary& s) {
  std::fprintf(out,
               "  %s: {samples: %zu, median_us: %.2f, p99_us: %.2f, max_us: %.2f, "
               "mean_us: %.2f}\n",
               key, s.count, s.median_us, s.p99_us, s.max_us, s.mean_us);
}

/// Opens `path` for the summary; an empty path or a failure returns nullptr (then only logged).
std::FILE* openOutput(const std::string& path) {
  if (path.empty())
    return nullptr;
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr)
    ROS_ERROR("latency probe: cannot write %s", path.c_str());
  return out;
}

void readSampleCounts(const ros::NodeHandle& pnh, int& warmup, int& samples) {
  readOptional(pnh, "warmup", warmup);
  readOptional(pnh, "samples", samples);
  checkRange(pnh, "warmup", warmup, 0, kMaxSamples);
  checkRange(pnh, "samples", samples, 1, kMaxSamples);
}

}  // namespace

class LatencyPublisher : public nodelet::Nodelet {
 public:
  ~LatencyPublisher() override {
    running_.store(false);
    if (loop_.joinable())
      loop_.join();
    if (!written_ && period_error_.count() > 0)
      write();  // unloaded before `samples`: what was recorded
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    configureOrFail(getName(), "LatencyPublisher", [&] {
      readOptional(pnh, "rate_hz", rate_hz_);
      checkRange(pnh, "rate_hz", rate_hz_, 1.0, 10000.0);
      readOptional(pnh, "overrun_resync", overrun_resync_s_);
      checkRange(pnh, "overrun_resync", overrun_resync_s_, 0.001, 1.0);
      readSampleCounts(pnh, warmup_, samples_);
      readOptional(pnh, "output", output_);
    });

    // --- preallocate ---------------------------------------------------------------------
    // More slots than a subscriber queue holds, so a slow callback thread never forces a copy.
    constexpr std::size_t kPoolSize = 128;
    ArmState arm_state;
    arm_state.header.frame_id = "avatar/left/link0";
    arm_state_pool_.init(kPoolSize, arm_state);
    HandPoseCommand hand_pose;
    hand_pose.header.frame_id = "torso";
    hand_pose.pose_torso_hand.orientation.w = 1.0;
    hand_pose_pool_.init(kPoolSize, hand_pose);
    AvatarFeedback feedback;
    feedback.header.frame_id = "avatar/left/hand";
    feedback_pool_.init(kPoolSize, feedback);
    period_error_.reserve(static_cast<std::size_t>(samples_));
    wake_lateness_.reserve(static_cast<std::size_t>(samples_));
    publish_duration_.reserve(static_cast<std::size_t>(samples_));

    // --- wiring ----------------------------------------------------------------------------
    arm_state_pub_ = nh.advertise<ArmState>(std::string("latency_probe/") + kTopicNames[0], 100);
    hand_pose_pub_ =
        nh.advertise<HandPoseCommand>(std::string("latency_probe/") + kTopicNames[1], 100);
    feedback_pub_ =
        nh.advertise<AvatarFeedback>(std::string("latency_probe/") + kTopicNames[2], 100);
    watch_timer_ = nh.createWallTimer(ros::WallDuration(0.05),
                                      [this](const ros::WallTimerEvent&) { watch(); });
    running_.store(true);
    loop_ = std::thread(&LatencyPublisher::loop, this);
    NODELET_INFO("LatencyPublisher: %.0f Hz, %d warm-up ticks, %d samples -> %s", rate_hz_, warmup_,
                 samples_, output_.empty() ? "(log)" : output_.c_str());
  }

  // --- callback thread -------------------------------------------------------------------
  void watch() {
    if (!connected_.load() && arm_state_pub_.getNumSubscribers() > 0 &&
        hand_pose_pub_.getNumSubscribers() > 0 && feedback_pub_.getNumSubscribers() > 0) {
      connected_.store(true);
    }
    if (done_.load(std::memory_order_acquire) && !written_)
      write();
  }

  void write() {
    written_ = true;
    const DurationRecord::Summary period = period_error_.summarize();
    const DurationRecord::Summary lateness = wake_lateness_.summarize();
    NODELET_INFO("LatencyPublisher: period error median %.1f us, p99 %.1f us, max %.1f us",
                 period.median_us, period.p99_us, period.max_us);
    std::FILE* out = openOutput(output_);
    if (out != nullptr) {
      std::fprintf(out, "# LatencyPublisher: the %.0f Hz steady-clock loop [us]\n", rate_hz_);
      std::fprintf(out, "rate_hz: %.1f\nwarmup: %d\nresyncs: %" PRIu64 "\nloop:\n", rate_hz_,
                   warmup_, resyncs_.load());
      writeSummary(out, "period_error", period);
      writeSummary(out, "wake_lateness", lateness);
      writeSummary(out, "publish_duration", publish_duration_.summarize());
      std::fclose(out);
    }
  }

  // --- the loop thread -------------------------------------------------------------------
  void loop() {
    FixedRateSchedule schedule(steadyDuration(1.0 / rate_hz_), steadyDuration(overrun_resync_s_));
    const std::int64_t period_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(schedule.period()).count();
    auto last_wake = schedule.start();
    int warm_ticks = 0;
    while (running_.load(std::memory_order_relaxed) && ros::ok()) {
      const auto wake = schedule.sleep(resyncs_);
      const bool record = recording_;
      if (record) {
        const std::int64_t actual_ns =
            std::chrono::duration_cast<std::chrono::nanoseconds>(wake - last_wake).count();
        period_error_.push(std::abs(actual_ns - period_ns));
        wake_lateness_.push(
            std::chrono::duration_cast<std::chrono::nanoseconds>(wake - schedule.target()).count());
      } else if (!done_.load(std::memory_order_relaxed) &&
                 connected_.load(std::memory_order_relaxed) && ++warm_ticks > warmup_) {
        recording_ = true;  // from the next tick, which has a previous wake-up to compare with
      }
      last_wake = wake;
      publishAll();
      if (record) {
        publish_duration_.push(
            std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now() - wake)
                .count());
        if (period_error_.full()) {
          recording_ = false;
          done_.store(true, std::memory_order_release);  // the watch timer may read the records
        }
      }
    }
  }

  void publishAll() {
    boost::shared_ptr<ArmState> arm_state = arm_state_pool_.acquire();
    ++tick_;
    arm_state->tick = tick_;
    arm_state->header.stamp.fromNSec(static_cast<std::uint64_t>(steadyNowNs()));
    arm_state_pub_.publish(boost::shared_ptr<const ArmState>(arm_state));

    boost::shared_ptr<HandPoseCommand> hand_pose = hand_pose_pool_.acquire();
    hand_pose->seq = tick_;
    hand_pose->header.stamp.fromNSec(static_cast<std::uint64_t>(steadyNowNs()));
    hand_pose_pub_.publish(boost::shared_ptr<const HandPoseCommand>(hand_pose));

    boost::shared_ptr<AvatarFeedback> feedback = feedback_pool_.acquire();
    feedback->last_command_seq = tick_;
    feedback->header.stamp.fromNSec(static_cast<std::uint64_t>(steadyNowNs()));
    feedback_pub_.publish(boost::shared_ptr<const AvatarFeedback>(feedback));
  }

  double rate_hz_ = 1000.0;         // [Hz]
  double overrun_resync_s_ = 0.01;  // [s]
  int warmup_ = 500;                // [ticks]
  int samples_ = 10000;             // [ticks]
  std::string output_;
  ros::Publisher arm_state_pub_, hand_pose_pub_, feedback_pub_;
  ros::WallTimer watch_timer_;
  MessagePool<ArmState> arm_state_pool_;
  MessagePool<HandPoseCommand> hand_pose_pool_;
  MessagePool<AvatarFeedback> feedback_pool_;
  // Loop thread only, until done_ is set; then the watch timer reads them.
  DurationRecord period_error_;      // |wake(k) - wake(k-1) - period| [ns]
  DurationRecord wake_lateness_;     // wake(k) - target(k) [ns]
  DurationRecord publish_duration_;  // wake(k) -> the three publish() calls returned [ns]
  bool recording_ = false;
  std::uint64_t tick_ = 0;
  bool written_ = false;  // watch timer only, then the destructor
  std::atomic<bool> connected_{false}, done_{false}, running_{false};
  std::atomic<std::uint64_t> resyncs_{0};
  std::thread loop_;
};

class LatencySubscriber : public nodelet::Nodelet {
 public:
  ~LatencySubscriber() override {
    for (ros::Subscriber& sub : subs_)
      sub.shutdown();
    if (!written_)
      write();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    int queue_size = 100;
    configureOrFail(getName(), "LatencySubscriber", [&] {
      readOptional(pnh, "transport", transport_);
      if (transport_ != "tcp_nodelay" && transport_ != "tcp" && transport_ != "udp") {
        throw ParameterError("parameter '" + qualified(pnh, "transport") + "' = '" + transport_ +
                             "' must be tcp_nodelay, tcp or udp");
      }
      readOptional(pnh, "queue_size", queue_size);
      checkRange(pnh, "queue_size", queue_size, 1, 10000);
      readSampleCounts(pnh, warmup_, samples_);
      readOptional(pnh, "output", output_);
    });

    // --- preallocate ---------------------------------------------------------------------
    for (DurationRecord& record : latency_)
      record.reserve(static_cast<std::size_t>(samples_));

    // --- wiring ----------------------------------------------------------------------------
    ros::TransportHints hints;
    if (transport_ == "udp")
      hints = ros::TransportHints().udp();
    else if (transport_ == "tcp_nodelay")
      hints = ros::TransportHints().tcpNoDelay();
    const auto topic = [](int i) { return std::string("latency_probe/") + kTopicNames[i]; };
    const auto q = static_cast<std::uint32_t>(queue_size);
    subs_[0] = nh.subscribe<ArmState>(
        topic(0), q,
        boost::bind(&LatencySubscriber::onMessage<ArmState>, this, 0, boost::placeholders::_1),
        ros::VoidConstPtr(), hints);
    subs_[1] =
        nh.subscribe<HandPoseCommand>(topic(1), q,
                                      boost::bind(&LatencySubscriber::onMessage<HandPoseCommand>,
                                                  this, 1, boost::placeholders::_1),
                                      ros::VoidConstPtr(), hints);
    subs_[2] =
        nh.subscribe<AvatarFeedback>(topic(2), q,
                                     boost::bind(&LatencySubscriber::onMessage<AvatarFeedback>,
                                                 this, 2, boost::placeholders::_1),
                                     ros::VoidConstPtr(), hints);
    NODELET_INFO("LatencySubscriber: %s, %d warm-up messages, %d samples per topic -> %s",
                 transport_.c_str(), warmup_, samples_,
                 output_.empty() ? "(log)" : output_.c_str());
  }

  // --- callback thread (single-threaded queue) -------------------------------------------
  template <typename M>
  void onMessage(int topic, const boost::shared_ptr<const M>& msg) {
    const std::int64_t now_ns = steadyNowNs();
    ++received_[topic];
    if (received_[topic] <= static_cast<std::uint64_t>(warmup_) || written_)
      return;
    latency_[topic].push(now_ns - static_cast<std::int64_t>(msg->header.stamp.toNSec()));
    if (std::all_of(latency_.begin(), latency_.end(),
                    [](const DurationRecord& r) { return r.full(); })) {
      write();
    }
  }

  void write() {
    written_ = true;
    std::FILE* out = openOutput(output_);
    if (out != nullptr) {
      std::fprintf(out, "# LatencySubscriber: publish -> callback latency [us]\n");
      std::fprintf(out, "transport: %s\nwarmup: %d\nlatency:\n", transport_.c_str(), warmup_);
    }
    for (int i = 0; i < kNumTopics; ++i) {
      const DurationRecord::Summary s = latency_[i].summarize();
      NODELET_INFO("LatencySubscriber: %s median %.1f us, p99 %.1f us, max %.1f us (%zu)",
                   kTopicNames[i], s.median_us, s.p99_us, s.max_us, s.count);
      if (out != nullptr)
        writeSummary(out, kTopicNames[i], s);
    }
    if (out != nullptr) {
      std::fprintf(out, "received: {");
      for (int i = 0; i < kNumTopics; ++i)
        std::fprintf(out, "%s%s: %" PRIu64, i > 0 ? ", " : "", kTopicNames[i], received_[i]);
      std::fprintf(out, "}\n");
      std::fclose(out);
    }
  }

  std::string transport_ = "tcp_nodelay";
  int warmup_ = 500;     // [messages per topic]
  int samples_ = 10000;  // [messages per topic]
  std::string output_;
  std::array<ros::Subscriber, kNumTopics> subs_;
  // Callback thread only (single-threaded queue), then the destructor.
  std::array<DurationRecord, kNumTopics> latency_;  // publish -> callback [ns]
  std::array<std::uint64_t, kNumTopics> received_{};
  bool written_ = false;
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::LatencyPublisher, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::LatencySubscriber, nodelet::Nodelet)
