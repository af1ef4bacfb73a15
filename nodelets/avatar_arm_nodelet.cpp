// avatar_telemanip/AvatarArm: one avatar arm (station::AvatarArmStation: the Cartesian impedance
// controller of Eq. (9)-(10) with its F/T tare and feedback numbering), answering each robot
// state as the Panda's interface calls its controller. The station is what TeleopSystem runs;
// this nodelet converts messages around it.
//
// Parameters: side (private, left | right); the station's robot_description and
// station/arms/<side>/home (config/stations/avatar.yaml, the null-space posture), controller and
// controllers/<name>/avatar_arm (the controller preset, nodelets/controller_preset.h) in the
// nodelet's namespace; private, optional: ft_calibration_file, and the keys
// station::loadAvatarArmStationParameters reads (ft_tare_samples, reflex_wait_s, ...); the
// dynamic_reconfigure values of cfg/AvatarArm.cfg.
//
// Topics (station namespace): <side>/arm_state (in), <side>/ft_raw (in), <side>/hand_pose_command
// (in, from the operator; tcp_nodelay), <side>/arm_command (out, one per state),
// <side>/feedback (out, 1 kHz, AvatarFeedback), <side>/recover (service client); ~resume
// (std_srvs/Trigger, served: a person's recover after max_contact_stops contact stops);
// ~hand_over (std_srvs/Trigger, served: the next publisher of hand_pose_command commands the arm;
// without it another publisher is refused however long the first one has been silent);
// station_stop (in, std_msgs/Bool, StationStop's: the arm holds while it is true); for rviz, at
// 50 Hz: <side>/hand_goal (geometry_msgs/PoseStamped in avatar/<side>/link0: the goal the hand
// follows) and <side>/wrench_hand (geometry_msgs/WrenchStamped in avatar/<side>/hand: the
// fed-back sensor wrench, bias and load removed).
//
// Start-up: the F/T sensor is tared first (the arm stands braked: the plant holds it until the
// first command): the bias is the mean raw reading minus the weight of the end-effector known from
// the URDF. Only then does the controller answer states.
//
// Threading model (real time; in the synchronized simulation all of it runs on the nodelet's
// single-threaded queue, in queue order):
//  - arm_state callback (the nodelet's own state queue and its thread, at the station's
//    real_time/priority/state, nodelets/real_time_thread.h): update(), the arm_command publish
//    (intraprocess, direct) and the feedback handed to the publishing thread
//    (nodelets/deferred_publisher.h); from message pools; no allocation, no lock, no string
//    building;
//  - ft_raw and hand_pose_command callbacks (the nodelet's own input queue and its one thread at
//    real_time/priority/inputs, nodelets/input_queue.h, which also says why not the
//    multi-threaded queue): converted to fixed-size samples and handed over wait-free;
//  - the publishing thread (real_time/priority/publisher): publishes the feedback, which crosses
//    to the operator station;
//  - the dynamic_reconfigure thread: setTuning();
//  - a diagnostics timer: readDiagnostics() (wait-free snapshot) and the update cost histogram
//    (steady clock around update(); median, p99 and max over the 1 s since the previous report);
//  - a recovery thread: calls the plant's recover service when the loop raised the flag.
#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/AvatarArmConfig.h"
#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/HandPoseCommand.h"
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
#include "avatar_telemanip/nodelets/tuning_in_force.h"
#include "avatar_telemanip/station/avatar_arm_station.h"
#include "avatar_telemanip/station/rate_meter.h"
#include "avatar_telemanip/station/tick_cost_histogram.h"

namespace avatar_telemanip {
namespace nodelets {

class AvatarArmNodelet : public nodelet::Nodelet {
 public:
  ~AvatarArmNodelet() override {
    state_queue_.shutdown({&state_sub_});
    inputs_.shutdown({&ft_sub_, &pose_sub_});
    publishing_.stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle input_nh = inputs_.handle(nh);  // ordered in the synchronized simulation
    ros::NodeHandle state_nh = state_queue_.handle(nh);
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    configureOrFail(getName(), "AvatarArm", [&] {
      side_ = readSide(pnh);
      const std::string prefix = "avatar/" + side_ + "/";
      const std::string urdf_xml = readRequired<std::string>(nh, "robot_description");
      Vector7d home = Vector7d::Zero();
      readOptionalVector<7>(nh, "station/arms/" + side_ + "/home", home);
      station::AvatarArmStationParameters p;
      station::loadAvatarArmLawParameters(
          controllerPresetSection(nh, station::kAvatarArmPresetSection, controller_),
          p.controller);
      station::loadAvatarArmStationParameters(RosParameterSource(pnh), p);
      // The workspace box (torso frame) of the station file, when it has one.
      const std::string box = "station/arms/" + side_ + "/workspace/";
      readOptionalVector<3>(nh, box + "min", p.controller.workspace_min_m);
      readOptionalVector<3>(nh, box + "max", p.controller.workspace_max_m);
      std::string calibration_file;
      readOptional(pnh, "ft_calibration_file", calibration_file);
      if (!calibration_file.empty())
        p.calibration = loadCalibration(pnh, calibration_file, prefix + "ft_sensor");
      station_ = std::make_unique<station::AvatarArmStation>(
          urdf_xml, side_ == "left" ? plant::Side::kLeft : plant::Side::kRight, home, p);
      threads_.read(nh, {ThreadRole::kState, ThreadRole::kInputs, ThreadRole::kPublisher,
                         ThreadRole::kTransport});
    });

    // --- preallocate ---------------------------------------------------------------------
    command_pool_.init(32, commandPrototype());
    AvatarFeedback feedback_prototype;
    feedback_prototype.header.frame_id = "hand";

    // --- wiring ----------------------------------------------------------------------------
    command_pub_ = nh.advertise<ArmCommand>(side_ + "/arm_command", 10);
    feedback_pub_.init(nh.advertise<AvatarFeedback>(side_ + "/feedback", 10), 32,
                       feedback_prototype, publishing_, !inputs_.threaded());
    // For rviz: the goal the hand follows and the fed-back sensor wrench, at kVisualRateHz.
    geometry_msgs::PoseStamped goal_prototype;
    goal_prototype.header.frame_id = "avatar/" + side_ + "/link0";
    goal_pub_.init(nh.advertise<geometry_msgs::PoseStamped>(side_ + "/hand_goal", 10), 8,
                   goal_prototype, publishing_, !inputs_.threaded());
    geometry_msgs::WrenchStamped wrench_prototype;
    wrench_prototype.header.frame_id = "avatar/" + side_ + "/hand";
    wrench_pub_.init(nh.advertise<geometry_msgs::WrenchStamped>(side_ + "/wrench_hand", 10), 8,
                     wrench_prototype, publishing_, !inputs_.threaded());
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    state_sub_ =
        state_nh.subscribe(side_ + "/arm_state", 10, &AvatarArmNodelet::onState, this, fast);
    ft_sub_ =
        input_nh.subscribe(side_ + "/ft_raw", 10, &AvatarArmNodelet::onForceTorque, this, fast);
    pose_sub_ = input_nh.subscribe(side_ + "/hand_pose_command", 10,
                                   &AvatarArmNodelet::onPoseCommand, this, fast);
    const std::string who = "AvatarArm " + side_;
    startControllerThreads(threads_, publishing_, inputs_, state_queue_, who);

    reconfigure_ =
        std::make_unique<dynamic_reconfigure::Server<AvatarArmConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback(boost::bind(&AvatarArmNodelet::onReconfigure, this,
                                          boost::placeholders::_1, boost::placeholders::_2));

    diagnostics_.start(nh, getName(), "avatar_" + side_ + "_arm", "avatar " + side_ + " arm",
                       [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); },
                       controllerDiagnostics(publishing_, inputs_));

    recover_caller_.start(nh, side_ + "/recover", "AvatarArm " + side_);
    resume_server_ = pnh.advertiseService("resume", &AvatarArmNodelet::onResume, this);
    hand_over_server_ = pnh.advertiseService("hand_over", &AvatarArmNodelet::onHandOver, this);
    station_stop_sub_ = nh.subscribe("station_stop", 1, &AvatarArmNodelet::onStationStop, this);
    NODELET_INFO("AvatarArm %s: controller %s; taring the F/T sensor (%.2f kg mounted), then "
                 "answering states",
                 side_.c_str(), controller_.c_str(), station_->tare().result().mass_kg);
  }

  // --- the robot's thread (arm_state) ----------------------------------------------------
  void onState(const ArmState::ConstPtr& msg) {
    plant::RobotState& state = state_scratch_;
    state.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    state.tick = static_cast<std::int64_t>(msg->tick);
    jointsFromMsg(*msg, state.q_rad, state.qd_rad_per_s);
    for (int j = 0; j < kArmDof; ++j)
      state.tau_measured_nm[j] = msg->tau_measured[j];
    state.external_wrench_in_hand = wrenchFromMsg(msg->wrench_ext_hand);
    state.mode = fromMsgMode(msg->mode);
    state.reflex = fromMsgReflex(msg->reflex);
    const auto update_start = std::chrono::steady_clock::now();
    const station::AvatarArmStationOutput& out = station_->update(state);
    if (!out.command_valid)
      return;  // taring: the robot stays braked until the first command
    update_cost_.recordSince(update_start);

    boost::shared_ptr<ArmCommand> command = command_pool_.acquire();
    answerState(*msg, out.tau_nm, *command);
    command_pub_.publish(boost::shared_ptr<const ArmCommand>(command));
    if (out.request_recover)
      recover_caller_.request();

    const control::AvatarFeedback& fb = out.feedback;
    const control::AvatarArmFeedback& f = station_->controller().feedback();
    boost::shared_ptr<AvatarFeedback> feedback = feedback_pub_.acquire();
    feedback->header.seq = static_cast<std::uint32_t>(fb.sequence);
    feedback->header.stamp.fromNSec(static_cast<std::uint64_t>(fb.stamp_ns));
    wrenchToMsg(fb.sensor_wrench_in_hand, feedback->wrench_sensor_hand);
    wrenchToMsg(fb.panda_wrench_in_hand, feedback->wrench_estimate_hand);
    feedback->sensor_stale = fb.sensor_stale;
    feedback->session = fb.session;
    feedback->sensor_age = fb.sensor_age_s;
    for (int j = 0; j < kArmDof; ++j)
      feedback->q[j] = fb.q_rad[j];
    feedback->state = static_cast<std::uint8_t>(fb.state);
    feedback->stop_reason = toMsgReflex(f.last_stop_reason);
    if (f.has_applied_command) {
      feedback->last_command_stamp.fromNSec(static_cast<std::uint64_t>(fb.last_command_stamp_ns));
      feedback->last_command_seq = f.last_command_sequence;
    }
    feedback_pub_.publish(std::move(feedback));

    if (++visual_counter_ >= kVisualEveryTicks) {
      visual_counter_ = 0;
      const control::AvatarArmOutput& o = station_->controller().output();
      boost::shared_ptr<geometry_msgs::PoseStamped> goal = goal_pub_.acquire();
      goal->header.stamp.fromNSec(static_cast<std::uint64_t>(fb.stamp_ns));
      poseToMsg(o.goal_position_in_base_m, o.goal_orientation_in_base, goal->pose);
      goal_pub_.publish(std::move(goal));
      boost::shared_ptr<geometry_msgs::WrenchStamped> wrench = wrench_pub_.acquire();
      wrench->header.stamp.fromNSec(static_cast<std::uint64_t>(fb.stamp_ns));
      wrenchToMsg(fb.sensor_wrench_in_hand, wrench->wrench);
      wrench_pub_.publish(std::move(wrench));
    }
  }

  // --- subscriber threads ----------------------------------------------------------------
  void onForceTorque(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
    control::ForceTorqueSample sample;
    sample.stamp_ns = static_cast<std::int64_t>(msg->header.stamp.toNSec());
    sample.wrench_in_sensor = wrenchFromMsg(msg->wrench);
    station_->submitForceTorque(sample);
  }

  void onPoseCommand(const ros::MessageEvent<const HandPoseCommand>& event) {
    const HandPoseCommand& msg = *event.getConstMessage();
    control::PoseCommand& c = command_scratch_;
    c.position_torso_hand_m =
        Eigen::Vector3d(msg.pose_torso_hand.position.x, msg.pose_torso_hand.position.y,
                        msg.pose_torso_hand.position.z);
    const auto& o = msg.pose_torso_hand.orientation;
    c.orientation_torso_hand = Eigen::Quaterniond(o.w, o.x, o.y, o.z);
    c.frame_id.assign(msg.header.frame_id.data(), msg.header.frame_id.size());
    c.stamp_ns = static_cast<std::int64_t>(msg.header.stamp.toNSec());
    c.receipt_ns = static_cast<std::int64_t>(event.getReceiptTime().toNSec());
    c.sequence = msg.seq;
    const std::string& publisher = event.getPublisherName();
    c.publisher_id.assign(publisher.data(), publisher.size());
    c.publisher_count = static_cast<int>(pose_sub_.getNumPublishers());
    station_->submitCommand(c);
  }

  /// A person's explicit recover after max_contact_stops contact stops (the arm stays stopped
  /// until then): the controller asks the robot to recover again.
  bool onResume(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    station_->controller().releaseRecovery();
    res.success = true;
    res.message = "automatic recovery released";
    NODELET_WARN("AvatarArm %s: automatic recovery released by a resume call", side_.c_str());
    return true;
  }

  /// The station stop (StationStop): hold while it is set.
  void onStationStop(const std_msgs::Bool::ConstPtr& msg) {
    station_->controller().setStationStop(msg->data);
  }

  /// A person's explicit hand-over of the command stream to the next publisher.
  bool onHandOver(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    station_->controller().handOverCommand();
    res.success = true;
    res.message = "the next publisher of hand_pose_command commands the arm";
    NODELET_WARN("AvatarArm %s: command stream handed over by a hand_over call: the next "
                 "publisher commands the arm", side_.c_str());
    return true;
  }

  void onReconfigure(AvatarArmConfig& config, std::uint32_t) {
    control::AvatarArmTuning t;
    t.translational_stiffness_n_per_m = config.translational_stiffness;
    t.rotational_stiffness_nm_per_rad = config.rotational_stiffness;
    t.damping_ratio = config.damping_ratio;
    t.nullspace_stiffness_nm_per_rad = config.nullspace_stiffness;
    t.command_timeout_s = config.command_timeout;
    t.fade_time_s = config.fade_time;
    t.jump_threshold_m = config.jump_threshold_translation;
    t.jump_threshold_rad = config.jump_threshold_rotation;
    // The server clamps to the cfg's limits but lets a NaN through: refused by the station.
    tuning_.apply(config, "AvatarArm " + side_, [&] { station_->setTuning(t); });
  }

  // --- diagnostics -----------------------------------------------------------------------
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    if (!station_->started()) {
      reportTare(station_->tare(), status);
      return;
    }
    station_->controller().readDiagnostics(diagnostics_snapshot_);
    const control::AvatarArmDiagnostics& d = diagnostics_snapshot_;
    const double rate_hz = loop_rate_.update(d.ticks, ros::WallTime::now().toSec());
    status.add("state", control::toString(d.state));
    status.add("controller", controller_);
    status.add("loop rate [Hz]", rate_hz);
    status.add("ticks", d.ticks);
    status.add("last status", control::toString(d.last_status));
    status.add("commands accepted", d.commands.accepted());
    for (int i = 1; i < control::kCommandStatusCount; ++i) {
      const auto reason = static_cast<control::CommandStatus>(i);
      status.add(std::string("rejected: ") + control::toString(reason), d.commands.count(reason));
    }
    status.add("publisher conflict", d.publisher_conflict);
    status.add("active publisher", d.active_publisher.c_str());
    if (d.publisher_conflict)
      status.add("other publisher", d.other_publisher.c_str());
    for (int k = 0; k < control::kSafetyStopKindCount; ++k) {
      const auto kind = static_cast<control::SafetyStopKind>(k);
      status.add(std::string("safety stops: ") + control::toString(kind),
                 d.safety_stops.count(kind));
    }
    status.add("last stop reason", plant::toString(d.last_stop_reason));
    status.add("invalid robot states", d.invalid_robot_states);
    status.add("model refusals", d.model_refusals);
    status.add("non-finite terms", d.non_finite_terms);
    status.add("command timeouts", d.command_timeouts);
    status.add("fades started", d.fades_started);
    status.add("goal jumps (fade started again)", d.goal_jumps);
    status.add("commands outside the workspace (clamped)", d.commands_clamped);
    status.add("commands superseded (taken with a newer one in one tick)", d.commands_superseded);
    status.add("commands stamped under a tick apart (differentiated over a tick)",
               d.command_stamps_too_close);
    status.add("commands lost (queue full: robot ticks stalled)", d.commands_overflowed);
    status.add("clock steps back (command order restarted)", d.clock_steps);
    status.add("command hand-overs", d.hand_overs);
    status.add("station stop", d.station_stopped);
    status.add("goal limited: episodes", d.goal_limit_episodes);
    status.add("goal limited: ticks", d.goal_limited_ticks);
    status.add("pose error saturated: ticks", d.error_saturated_ticks);
    status.add("recover requests", d.recover_requests);
    status.add("automatic recovery capped", d.recovery_capped);
    status.add("F/T samples rejected", d.sensor_samples_rejected);
    status.add("F/T force bias [N]", station_->tare().result().force_bias_n.norm());
    status.add("translational stiffness [N/m]", d.tuning_applied.translational_stiffness_n_per_m);
    status.add("message pool misses", command_pool_.misses() + feedback_pub_.poolMisses());
    status.add("feedback dropped (publishing thread behind)", feedback_pub_.dropped());
    threads_.report(status);
    station::addWindow(status, "update cost", update_cost_.takeWindow());
    if (d.state == control::AvatarArmState::kStopped && d.recovery_capped) {
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                     "stopped after repeated contact: call ~resume to recover");
    } else if (d.state == control::AvatarArmState::kStopped) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "stopped by a safety reflex");
    } else if (d.station_stopped) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "held by the station stop (StationStop ~release on each station)");
    } else if (d.publisher_conflict) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "two publishers command the arm");
    } else if (d.last_command_clamped) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "the commanded hand pose is outside the workspace box (clamped)");
    } else if (rate_hz < 900.0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "robot states below 1 kHz");
    } else if (threads_.refused()) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "real-time scheduling not in effect (see the scheduling problem)");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, control::toString(d.state));
    }
  }

  std::string side_;
  std::string controller_;  // the controller preset
  std::unique_ptr<station::AvatarArmStation> station_;
  station::TickCostHistogram update_cost_;  // station_->update() [ns], the robot's thread

  ThreadPlan threads_;  // before the threads that refer to it
  InputQueue state_queue_;  // state_sub_ (real time: a thread of its own)
  InputQueue inputs_;       // ft_sub_, pose_sub_
  ros::Subscriber state_sub_, ft_sub_, pose_sub_;
  ros::Publisher command_pub_;
  MessagePool<ArmCommand> command_pool_;
  DeferredPublisher<AvatarFeedback> feedback_pub_;
  DeferredPublisher<geometry_msgs::PoseStamped> goal_pub_;
  DeferredPublisher<geometry_msgs::WrenchStamped> wrench_pub_;
  static constexpr int kVisualEveryTicks = 20;  // 50 Hz: hand_goal, wrench_hand
  int visual_counter_ = 0;
  PublishingThread publishing_;  // after the streams it publishes
  plant::RobotState state_scratch_;
  control::PoseCommand command_scratch_;

  boost::recursive_mutex reconfigure_mutex_;
  TuningInForce<AvatarArmConfig> tuning_{AvatarArmConfig::__getDefault__()};
  std::unique_ptr<dynamic_reconfigure::Server<AvatarArmConfig>> reconfigure_;
  PeriodicDiagnostics diagnostics_;
  control::AvatarArmDiagnostics diagnostics_snapshot_;
  station::RateMeter loop_rate_;  // [Hz] robot states between diagnostics reports

  ros::ServiceServer resume_server_;
  ros::ServiceServer hand_over_server_;
  ros::Subscriber station_stop_sub_;
  RecoverCaller recover_caller_;  // last member: its thread stops first
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::AvatarArmNodelet, nodelet::Nodelet)
