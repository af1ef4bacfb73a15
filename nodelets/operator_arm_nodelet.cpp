// avatar_telemanip/OperatorArm: one operator arm (station::OperatorArmStation: the torque
// controller of Eq. (1) with its F/T tare, wrench correction and feedback numbering), answering
// each robot state, and the source of the avatar's pose commands. The station is what
// TeleopSystem runs; this nodelet converts messages around it.
//
// Parameters: side (private, left | right); in the nodelet's (station) namespace:
// robot_description (the operator station), avatar_description (the avatar station's URDF, for the
// predictive avatar model), station/arms/<side>/home (null-space pose), avatar_station/arms/<side>/
// home (the avatar's home, the prediction's seed), controller and controllers/<name>/operator_arm
// (the controller preset, nodelets/controller_preset.h); private, optional: avatar_ns ("/avatar"),
// telemetry_rate (100 Hz), ft_calibration_file, and the keys
// station::loadOperatorArmStationParameters reads (ft_tare_samples, feedback_timeout_s, ...); the
// dynamic_reconfigure values of cfg/OperatorArm.cfg.
//
// Topics: <side>/arm_state, <side>/ft_raw (in, station namespace), <avatar_ns>/<side>/feedback (in,
// tcp_nodelay), <side>/recover (service client: a reflex stop is recovered after reflex_wait_s),
// <side>/arm_command (out, one per state), <avatar_ns>/<side>/hand_pose_command
// (out, 1 kHz: the operator's hand frame in the torso frame, stamped with the robot's sample time,
// seq +1 per pose), <side>/telemetry (std_msgs/Float64MultiArray, rate-gated; the layout's label
// names the fields), predicted_avatar_arm (visualization_msgs/Marker at the telemetry rate, for
// rviz: the predicted avatar arm's link origins in avatar/<side>/link0, namespace per side).
//
// station_stop (in, std_msgs/Bool, StationStop's): while true the arm is held where it is (the
// command term faded out as for a stale sensor).
//
// Feedback source: the first publisher of the feedback is its source (nodelets/single_source.h);
// another one's samples are refused and counted, however long the source has been silent, until
// ~hand_over (std_srvs/Trigger). A restarted avatar is told by the session its feedback carries
// (the station's numbering rule).
//
// Threading model (real time; in the synchronized simulation all of it runs on the nodelet's
// single-threaded queue, in queue order): arm_state on the nodelet's own state queue and its
// thread (real_time/priority/state, nodelets/real_time_thread.h) runs update(), publishes the
// arm_command (intraprocess, direct) and hands the pose command and the telemetry to the
// publishing thread (real_time/priority/publisher, nodelets/deferred_publisher.h), all from
// message pools (no allocation, no lock, no strings); ft_raw and feedback arrive on the
// nodelet's own input queue and its one thread (real_time/priority/inputs,
// nodelets/input_queue.h) and are handed over wait-free; reconfigure and diagnostics have their own
// threads (setting values through the controller's wait-free hand-overs). The cost of update() is
// timed (steady clock) into a wait-free histogram; diagnostics report its median, p99 and max over
// the 1 s since the previous report, and likewise the age of the F/T sample each tick used (the
// state's stamp minus the sample's).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>
#include <std_msgs/Float64MultiArray.h>
#include <visualization_msgs/Marker.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/OperatorArmConfig.h"
#include "avatar_telemanip/nodelets/conversions.h"
#include "avatar_telemanip/nodelets/controller_preset.h"
#include "avatar_telemanip/nodelets/controller_threads.h"
#include "avatar_telemanip/nodelets/deferred_publisher.h"
#include "avatar_telemanip/nodelets/tare_diagnostics.h"
#include "avatar_telemanip/nodelets/ft_calibration_parameter.h"
#include "avatar_telemanip/nodelets/input_queue.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/periodic_diagnostics.h"
#include "avatar_telemanip/nodelets/recover_caller.h"
#include "avatar_telemanip/nodelets/robot_contract.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"
#include "avatar_telemanip/nodelets/source_rule.h"
#include "avatar_telemanip/nodelets/tuning_in_force.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/station/operator_arm_station.h"
#include "avatar_telemanip/station/rate_meter.h"
#include "avatar_telemanip/station/tick_cost_histogram.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

/// Telemetry fields, in this order.
constexpr const char* kTelemetryLabel =
    "beta,v,amplitude_norm,amplitude_x,amplitude_y,amplitude_z,feedback_fade,feedback_age_s,"
    "alpha_min,alpha_avatar_min,prediction_status,ik_iterations";
constexpr int kTelemetrySize = 12;

}  // namespace

class OperatorArmNodelet : public nodelet::Nodelet {
 public:
  ~OperatorArmNodelet() override {
    state_queue_.shutdown({&state_sub_});
    inputs_.shutdown({&ft_sub_, &feedback_sub_});
    publishing_.stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle input_nh = inputs_.handle(nh);  // ordered in the synchronized simulation
    ros::NodeHandle state_nh = state_queue_.handle(nh);
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string avatar_ns = "/avatar";
    configureOrFail(getName(), "OperatorArm", [&] {
      side_ = readSide(pnh);
      readOptional(pnh, "avatar_ns", avatar_ns);
      readOptional(pnh, "telemetry_rate", telemetry_rate_hz_);
      checkRange(pnh, "telemetry_rate", telemetry_rate_hz_, 1.0, 1000.0);
      const std::string operator_xml = readRequired<std::string>(nh, "robot_description");
      const std::string avatar_xml = readRequired<std::string>(nh, "avatar_description");
      Vector7d operator_home = Vector7d::Zero();
      Vector7d avatar_home = Vector7d::Zero();
      readOptionalVector<7>(nh, "station/arms/" + side_ + "/home", operator_home);
      readOptionalVector<7>(nh, "avatar_station/arms/" + side_ + "/home", avatar_home);
      station::OperatorArmStationParameters p;
      station::loadOperatorArmLawParameters(
          controllerPresetSection(nh, station::kOperatorArmPresetSection, controller_),
          p.controller);
      station::loadOperatorArmStationParameters(RosParameterSource(pnh), p);
      std::string calibration_file;
      readOptional(pnh, "ft_calibration_file", calibration_file);
      if (!calibration_file.empty()) {
        p.calibration =
            loadCalibration(pnh, calibration_file, "operator/" + side_ + "/ft_sensor");
      }
      // The predicted avatar arm drawn in rviz: the chain's link origins at the predicted joints.
      const std::string av = "avatar/" + side_ + "/";
      predicted_model_ = std::make_unique<plant::ArmModel>(avatar_xml, av + "link0", av + "hand");
      const std::vector<std::string>& links = predicted_model_->linkNames();
      for (std::size_t i = 0; i < links.size(); ++i)
        predicted_links_.push_back(static_cast<int>(i));
      station_ = std::make_unique<station::OperatorArmStation>(
          operator_xml, avatar_xml, side_ == "left" ? plant::Side::kLeft : plant::Side::kRight,
          operator_home, avatar_home, p);
      threads_.read(nh, {ThreadRole::kState, ThreadRole::kInputs, ThreadRole::kPublisher,
                         ThreadRole::kTransport});
    });

    // --- preallocate ---------------------------------------------------------------------
    command_pool_.init(32, commandPrototype());
    HandPoseCommand pose_prototype;
    pose_prototype.header.frame_id = station_->controller().params().pose_frame_id;
    std_msgs::Float64MultiArray telemetry_prototype;
    telemetry_prototype.layout.dim.resize(1);
    telemetry_prototype.layout.dim[0].label = kTelemetryLabel;
    telemetry_prototype.layout.dim[0].size = kTelemetrySize;
    telemetry_prototype.layout.dim[0].stride = kTelemetrySize;
    telemetry_prototype.data.assign(kTelemetrySize, 0.0);
    telemetry_every_ = std::max(1, static_cast<int>(1000.0 / telemetry_rate_hz_ + 0.5));

    // --- wiring ----------------------------------------------------------------------------
    const std::string remote = avatar_ns + "/" + side_ + "/";
    command_pub_ = nh.advertise<ArmCommand>(side_ + "/arm_command", 10);
    const bool direct = !inputs_.threaded();  // the synchronized simulation
    pose_pub_.init(nh.advertise<HandPoseCommand>(remote + "hand_pose_command", 10), 32,
                   pose_prototype, publishing_, direct);
    telemetry_pub_.init(nh.advertise<std_msgs::Float64MultiArray>(side_ + "/telemetry", 10), 8,
                        telemetry_prototype, publishing_, direct);
    visualization_msgs::Marker arm_prototype;
    arm_prototype.header.frame_id = "avatar/" + side_ + "/link0";
    arm_prototype.ns = "predicted avatar " + side_ + " arm";
    arm_prototype.type = visualization_msgs::Marker::LINE_STRIP;
    arm_prototype.action = visualization_msgs::Marker::ADD;
    arm_prototype.pose.orientation.w = 1.0;
    arm_prototype.scale.x = 0.02;  // [m] line width
    arm_prototype.color.r = 1.0;
    arm_prototype.color.g = 0.6;
    arm_prototype.color.a = 0.8;
    arm_prototype.lifetime = ros::Duration(0.5);  // gone when the arm stops answering
    arm_prototype.points.resize(predicted_links_.size());
    predicted_arm_pub_.init(
        nh.advertise<visualization_msgs::Marker>("predicted_avatar_arm", 10), 8, arm_prototype,
        publishing_, direct);
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    state_sub_ =
        state_nh.subscribe(side_ + "/arm_state", 10, &OperatorArmNodelet::onState, this, fast);
    ft_sub_ =
        input_nh.subscribe(side_ + "/ft_raw", 10, &OperatorArmNodelet::onForceTorque, this, fast);
    feedback_sub_ =
        input_nh.subscribe(remote + "feedback", 10, &OperatorArmNodelet::onFeedback, this, fast);
    const std::string who = "OperatorArm " + side_;
    startControllerThreads(threads_, publishing_, inputs_, state_queue_, who);

    seedTuning(pnh);
    reconfigure_ =
        std::make_unique<dynamic_reconfigure::Server<OperatorArmConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback(boost::bind(&OperatorArmNodelet::onReconfigure, this,
                                          boost::placeholders::_1, boost::placeholders::_2));

    recover_caller_.start(nh, side_ + "/recover", "OperatorArm " + side_);
    feedback_source_.start(pnh, "feedback", remote + "feedback", "OperatorArm " + side_);
    station_stop_sub_ = nh.subscribe("station_stop", 1, &OperatorArmNodelet::onStationStop, this);
    diagnostics_.start(nh, getName(), "operator_" + side_ + "_arm", "operator " + side_ + " arm",
                       [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); },
                       controllerDiagnostics(publishing_, inputs_));
    NODELET_INFO("OperatorArm %s: controller %s; taring the F/T sensor (%.2f kg mounted), then "
                 "answering states",
                 side_.c_str(), controller_.c_str(), station_->tare().result().mass_kg);
  }

  // --- the robot's thread (arm_state) ----------------------------------------------------
  void onState(const ArmState::ConstPtr& msg) {
    control::OperatorRobotState& state = state_scratch_;
    state.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    state.tick = static_cast<std::int64_t>(msg->tick);
    jointsFromMsg(*msg, state.q_rad, state.qd_rad_per_s);
    state.mode = fromMsgMode(msg->mode);
    const auto update_start = std::chrono::steady_clock::now();
    const station::OperatorArmStationOutput& station_out = station_->update(state);
    if (!station_out.command_valid)
      return;  // taring: the robot stays braked until the first command
    update_cost_.recordSince(update_start);
    if (station_out.ft_stamp_ns > 0)
      ft_age_.record(state.stamp_ns - station_out.ft_stamp_ns);
    const control::OperatorArmOutput& out = station_->controllerOutput();
    if (out.request_recover)
      recover_caller_.request();

    boost::shared_ptr<ArmCommand> command = command_pool_.acquire();
    answerState(*msg, out.tau_nm, *command);
    command_pub_.publish(boost::shared_ptr<const ArmCommand>(command));

    if (out.pose_command_valid) {
      const control::PoseCommand& c = out.pose_command;
      boost::shared_ptr<HandPoseCommand> pose = pose_pub_.acquire();
      pose->header.stamp.fromNSec(static_cast<std::uint64_t>(c.stamp_ns));
      pose->seq = c.sequence;
      poseToMsg(c.position_torso_hand_m, c.orientation_torso_hand, pose->pose_torso_hand);
      pose_pub_.publish(std::move(pose));
    }

    ticks_.fetch_add(1, std::memory_order_relaxed);
    if (++telemetry_counter_ >= telemetry_every_) {
      telemetry_counter_ = 0;
      const control::OperatorArmTelemetry& t = out.telemetry;
      boost::shared_ptr<std_msgs::Float64MultiArray> msg_out = telemetry_pub_.acquire();
      double* d = msg_out->data.data();
      d[0] = t.beta;
      d[1] = t.v;
      d[2] = t.amplitude_norm;
      d[3] = t.bin_amplitudes.x();
      d[4] = t.bin_amplitudes.y();
      d[5] = t.bin_amplitudes.z();
      d[6] = t.feedback_fade;
      d[7] = t.feedback_age_s;
      d[8] = t.alpha.minCoeff();
      d[9] = t.alpha_avatar.minCoeff();
      d[10] = static_cast<double>(t.prediction_status);
      d[11] = static_cast<double>(t.ik_iterations);
      telemetry_pub_.publish(std::move(msg_out));
      publishPredictedArm(t.q_avatar_predicted_rad, state.stamp_ns);
      // The diagnostics thread reads these scalars.
      beta_.store(t.beta, std::memory_order_relaxed);
      ft_share_.store(station_out.ft_share, std::memory_order_relaxed);
      feedback_fade_.store(t.feedback_fade, std::memory_order_relaxed);
      status_.store(static_cast<int>(out.status), std::memory_order_relaxed);
      feedback_accepted_.store(t.feedback_accepted, std::memory_order_relaxed);
      feedback_rejected_.store(t.feedback_rejected, std::memory_order_relaxed);
      feedback_timeouts_.store(t.feedback_timeouts, std::memory_order_relaxed);
      bad_states_.store(t.bad_states, std::memory_order_relaxed);
      non_finite_.store(t.non_finite_terms, std::memory_order_relaxed);
      ik_not_converged_.store(t.ik_not_converged, std::memory_order_relaxed);
      feedback_fresh_.store(t.feedback_fresh, std::memory_order_relaxed);
      last_feedback_status_.store(static_cast<int>(t.last_feedback_status),
                                  std::memory_order_relaxed);
    }
  }

  // --- subscriber threads ----------------------------------------------------------------
  void onForceTorque(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
    station::RawWrench raw;
    raw.wrench_in_sensor = wrenchFromMsg(msg->wrench);
    raw.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    station_->submitForceTorque(raw);
  }

  void onFeedback(const ros::MessageEvent<const AvatarFeedback>& event) {
    if (!feedback_source_.admit(event.getPublisherName()))
      return;  // not the avatar station that feeds this arm back: never felt
    const AvatarFeedback::ConstPtr& msg = event.getConstMessage();
    control::AvatarFeedback& f = feedback_scratch_;
    f.frame_id.assign(msg->header.frame_id.data(), msg->header.frame_id.size());
    f.joint_count = kArmDof;
    f.sequence = msg->header.seq;
    f.session = msg->session;
    f.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    f.last_command_stamp_ns = static_cast<std::int64_t>(msg->last_command_stamp.toNSec());
    f.sensor_wrench_in_hand = wrenchFromMsg(msg->wrench_sensor_hand);
    f.panda_wrench_in_hand = wrenchFromMsg(msg->wrench_estimate_hand);
    f.sensor_stale = msg->sensor_stale;
    f.sensor_age_s = msg->sensor_age;
    for (int j = 0; j < kArmDof; ++j)
      f.q_rad[j] = msg->q[j];
    const int stopped = static_cast<int>(AvatarFeedback::STATE_STOPPED);
    f.state = static_cast<control::AvatarArmState>(std::min(static_cast<int>(msg->state), stopped));
    station_->submitFeedback(f);
  }

  /// The predicted avatar arm for rviz (the robot's thread, telemetry rate): allocation-free
  /// (the model's state and the pooled marker's points are sized at start).
  void publishPredictedArm(const Vector7d& q_rad, std::int64_t stamp_ns) {
    if (predicted_model_->setState(q_rad, Vector7d::Zero(), false) != plant::StateStatus::kOk)
      return;
    boost::shared_ptr<visualization_msgs::Marker> m = predicted_arm_pub_.acquire();
    m->header.stamp.fromNSec(static_cast<std::uint64_t>(stamp_ns));
    for (std::size_t i = 0; i < predicted_links_.size(); ++i) {
      const Eigen::Vector3d p = predicted_model_->linkPose(predicted_links_[i]).translation();
      m->points[i].x = p.x();
      m->points[i].y = p.y();
      m->points[i].z = p.z();
    }
    predicted_arm_pub_.publish(std::move(m));
  }

  /// The station stop (StationStop): the arm is held while it is set.
  void onStationStop(const std_msgs::Bool::ConstPtr& msg) {
    station_->setStationStop(msg->data);
    station_stopped_.store(msg->data);
  }

  /// The loaded values of the keys cfg/OperatorArm.cfg tunes (the preset's, or this arm's own)
  /// start the tuning: the server takes its start values from the private namespace.
  void seedTuning(ros::NodeHandle& pnh) {
    const control::OperatorArmControllerParams& c = station_->controller().params();
    auto seed = [&pnh](const char* key, double value) {
      if (!pnh.hasParam(key))
        pnh.setParam(key, value);
    };
    seed("command_gain", c.command_gain);
    seed("feedback_gain", c.force_feedback.feedback_gain);
    seed("torque_feedback_scale", c.force_feedback.torque_scale);
    seed("feedback_cutoff", c.force_feedback.sensor_cutoff_hz);
    seed("avatar_velocity_threshold", c.avatar_model.limits.velocity_threshold_rad_per_s);
  }

  void onReconfigure(OperatorArmConfig& config, std::uint32_t) {
    control::OperatorArmTuning t = station_->controller().params().initialTuning();
    t.command_gain = config.command_gain;
    t.feedback_gain = config.feedback_gain;
    t.torque_feedback_scale = config.torque_feedback_scale;
    t.feedback_cutoff_hz = config.feedback_cutoff;
    t.operator_position_threshold_rad = config.position_threshold;
    t.operator_velocity_threshold_rad_per_s = config.velocity_threshold;
    t.operator_limit_gain_scale = config.limit_gain_scale;
    t.avatar_position_threshold_rad = config.avatar_position_threshold;
    t.avatar_velocity_threshold_rad_per_s = config.avatar_velocity_threshold;
    t.avatar_limit_gain_scale = config.avatar_limit_gain_scale;
    t.observer_amplitude_min = config.observer_min;
    t.observer_amplitude_max = config.observer_max;
    t.observer_fall_time_s = config.observer_fall_time;
    t.observer_rise_time_s = config.observer_rise_time;
    t.observer_bin = config.observer_bin;
    t.null_space_stiffness_nm_per_rad = config.nullspace_stiffness;
    tuning_.apply(config, "OperatorArm " + side_, [&] {
      station_->submitTuning(t);
      station_->setForceFeedbackEnabled(config.force_feedback);
    });
  }

  // --- diagnostics -----------------------------------------------------------------------
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    if (!station_->started()) {
      reportTare(station_->tare(), status);
      return;
    }
    const std::uint64_t ticks = ticks_.load();
    const double rate_hz = loop_rate_.update(ticks, ros::WallTime::now().toSec());
    const auto controller_status = static_cast<control::OperatorControllerStatus>(status_.load());
    status.add("status", control::toString(controller_status));
    status.add("controller", controller_);
    status.add("loop rate [Hz]", rate_hz);
    status.add("ticks", ticks);
    status.add("beta", beta_.load());
    status.add("F/T share", ft_share_.load());
    status.add("feedback fade", feedback_fade_.load());
    status.add("feedback fresh", feedback_fresh_.load());
    status.add("feedback accepted", feedback_accepted_.load());
    status.add("feedback rejected", feedback_rejected_.load());
    status.add(
        "last feedback verdict",
        control::toString(static_cast<control::FeedbackStatus>(last_feedback_status_.load())));
    status.add("feedback timeouts", feedback_timeouts_.load());
    status.add("station stop", station_stopped_.load());
    feedback_source_.report(status);
    status.add("avatar sessions seen", station_->feedbackSessions());
    status.add("bad robot states", bad_states_.load());
    status.add("non-finite terms", non_finite_.load());
    status.add("avatar IK not converged", ik_not_converged_.load());
    status.add("F/T force bias [N]", station_->tare().result().force_bias_n.norm());
    status.add("message pool misses",
               command_pool_.misses() + pose_pub_.poolMisses() + telemetry_pub_.poolMisses());
    status.add("pose commands sent", pose_pub_.published());
    status.add("pose commands dropped (publishing thread behind)", pose_pub_.dropped());
    threads_.report(status);
    station::addWindow(status, "update cost", update_cost_.takeWindow());
    station::addWindow(status, "F/T sample age", ft_age_.takeWindow());
    if (controller_status == control::OperatorControllerStatus::kBadState ||
        controller_status == control::OperatorControllerStatus::kNonFiniteTerm) {
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                     control::toString(controller_status));
    } else if (station_stopped_.load()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "held by the station stop (StationStop ~release on each station)");
    } else if (ft_share_.load() < 1.0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "wrist F/T sensor stale: the command term is faded out; the arm is held");
    } else if (rate_hz < 900.0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "robot states below 1 kHz");
    } else if (!feedback_fresh_.load()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no fresh avatar feedback");
    } else if (threads_.refused()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "real-time scheduling not in effect (see the scheduling problem)");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, control::toString(controller_status));
    }
  }

  std::string side_;
  std::string controller_;  // the controller preset
  double telemetry_rate_hz_ = 100.0;  // [Hz]
  int telemetry_every_ = 10;          // [ticks]
  int telemetry_counter_ = 0;
  std::unique_ptr<station::OperatorArmStation> station_;
  station::TickCostHistogram update_cost_;  // station_->update() [ns], the robot's thread
  station::TickCostHistogram ft_age_;  // [ns] the state's stamp minus that of its F/T sample

  ThreadPlan threads_;      // before the threads that refer to it
  InputQueue state_queue_;  // state_sub_ (real time: a thread of its own)
  InputQueue inputs_;       // ft_sub_, feedback_sub_
  ros::Subscriber state_sub_, ft_sub_, feedback_sub_;
  ros::Publisher command_pub_;
  MessagePool<ArmCommand> command_pool_;
  DeferredPublisher<HandPoseCommand> pose_pub_;
  DeferredPublisher<std_msgs::Float64MultiArray> telemetry_pub_;
  DeferredPublisher<visualization_msgs::Marker> predicted_arm_pub_;
  std::unique_ptr<plant::ArmModel> predicted_model_;  // the robot's thread
  std::vector<int> predicted_links_;
  PublishingThread publishing_;  // after the streams it publishes
  control::OperatorRobotState state_scratch_;
  control::AvatarFeedback feedback_scratch_;
  SourceRule feedback_source_;  // the avatar station whose feedback is felt
  ros::Subscriber station_stop_sub_;
  std::atomic<bool> station_stopped_{false};

  boost::recursive_mutex reconfigure_mutex_;
  TuningInForce<OperatorArmConfig> tuning_{OperatorArmConfig::__getDefault__()};
  std::unique_ptr<dynamic_reconfigure::Server<OperatorArmConfig>> reconfigure_;
  PeriodicDiagnostics diagnostics_;
  station::RateMeter loop_rate_;  // [Hz] robot states between diagnostics reports
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<double> beta_{1.0};
  std::atomic<double> feedback_fade_{0.0};  // [0, 1] of the force feedback applied (telemetry)
  std::atomic<double> ft_share_{1.0};  // [0, 1] of the wrist wrench applied (0: sensor stale)
  std::atomic<int> status_{0};
  std::atomic<int> last_feedback_status_{0};
  std::atomic<bool> feedback_fresh_{false};
  std::atomic<std::uint64_t> feedback_accepted_{0}, feedback_rejected_{0}, feedback_timeouts_{0},
      bad_states_{0}, non_finite_{0}, ik_not_converged_{0};
  RecoverCaller recover_caller_;  // last member: its thread stops first
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::OperatorArmNodelet, nodelet::Nodelet)
