// avatar_telemanip/StationPlant: one simulated station (plant::StationSimulator) behind the robot
// contract, in real time (paced by the wall clock, for people watching in rviz) or synchronized
// over /clock (deterministic and faster than real time, for tests and evaluation).
//
// Parameters (private): station (avatar | operator), joint_state_rate (100 Hz), overrun_resync
// (0.01 s, real time), min_answer_time (0.0002 s, real time: a tick that begins sooner after the
// last states were published, the loop catching up on its own lateness, does not count a missing
// command toward the communication reflex, ArmInterface::excuseMissedCommand), scenario (a name of
// config/scenarios/*.yaml, "" none: the operator's simulated human follows it, the avatar world
// holds the objects it places; a scenario without objects leaves the bare table), scenario_start (0
// s: simulator time of the scenario's t = 0), objects_rate (100 Hz); synchronized mode: sync
// (false), sync_timeout (1 s wall), sync_start_timeout (60 s wall), publish_clock (true),
// link_delay_ms (1 ms; one tick at least), link_drop (0, fraction of the remote messages dropped),
// link_drop_seed (1), link_ns ("" for the avatar, "link" for the operator: where this station's
// controllers talk to the other station), remote_ns ("/operator" or "/avatar": the other plant).
// The URDF is the robot_description parameter of the nodelet's namespace (the station's);
// config/ is found through ros::package::getPath. The plant sets ~object_names (list of strings).
//
// Topics (in the station namespace), per side: <side>/arm_command (in, ArmCommand),
// <side>/arm_state (ArmState, 1 kHz), <side>/ft_raw (WrenchStamped, 500 Hz, sensor frame),
// <side>/recover (std_srvs/Trigger); joint_states (arm and finger joints, mimic joints included).
// Hands: avatar, per side with a hand: <side>/hand_command (in, HandCommand: channel targets),
// <side>/hand_state (HandState, 1 kHz: channel positions and motor currents, in the order of
// config/hands/<hand>.yaml); operator: <side>/glove_state (GloveState, 1 kHz: the 20 glove
// readings, header.seq = tick), <side>/glove_brakes (in, FingerBrakes). Avatar: objects
// (geometry_msgs/PoseArray, 100 Hz, frame avatar/world, in the order of ~object_names).
// Synchronized: /clock (rosgraph_msgs/Clock, when publish_clock), link_frames (out, LinkFrame:
// what this station's controllers sent the other station in answer to one tick) and
// <remote_ns>/link_frames (in); the remote messages are republished on <link_ns>/<side>/...
// (avatar: hand_pose_command, glove_state; operator: feedback, finger_brakes), the controllers'
// messages to the other station are taken from there (avatar: feedback, finger_brakes; operator:
// hand_pose_command, glove_state).
//
// Synchronized mode (DESIGN.md, Time): tick k is stepped when every input of the step is there:
// the controllers' answers to the states of tick k - 1 (ArmCommand.tick, HandCommand and
// glove-brake stamps) and the remote plant's frames up to tick k - link_delay. The manager runs
// one worker thread (the launch files set it), so callbacks run in the order they were queued:
// the plant publishes the remote messages due at k, then the states of k, then queues a marker
// on its own queue; when the marker runs, every controller of the manager has answered, and a
// second marker runs after the plant has taken those answers. The frame of tick k then goes to
// the other station. An input is waited for once it has answered (a controller taring its F/T
// sensor does not answer yet); one that does not come within sync_timeout (wall clock) makes the
// step proceed as a missed tick (throttled warning, counted in diagnostics) and is not waited for
// again until it answers again. The first tick waits until the controllers and the remote plant
// are connected (at most sync_start_timeout). Stamps and /clock are tick * 1 ms.
//
// Threading model:
//  - real time: the loop thread (std::thread, steady clock, sleep_until) owns the simulator: it
//    takes the newest command per arm from a wait-free RealtimeBuffer, steps 1 ms, and publishes
//    from message pools (no allocation, no lock, no string building on that path); the
//    nodelet's callback threads receive ArmCommand, HandCommand and FingerBrakes (converted to
//    fixed-size values and written into wait-free buffers) and serve recover (a request flag the
//    loop takes at the top of the next tick; the service thread waits for the loop's answer);
//    a ros::Timer publishes diagnostics from counters the loop updates atomically (with the
//    loop's period error and wake-up lateness per report window, wait-free histograms);
//  - synchronized: no thread of its own; everything (steps, inputs, recover, diagnostics on a
//    wall timer) runs on the nodelet's single-threaded callback queue.
#include <unistd.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/callback_queue_interface.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/Trigger.h>
#include <urdf_parser/urdf_parser.h>
#include <boost/make_shared.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/AvatarFeedback.h"
#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandCommand.h"
#include "avatar_telemanip/HandPoseCommand.h"
#include "avatar_telemanip/HandState.h"
#include "avatar_telemanip/LinkFrame.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/ros_parameter_source.h"
#include "avatar_telemanip/station/link_model.h"
#include "avatar_telemanip/nodelets/robot_contract.h"
#include "avatar_telemanip/station/rate_meter.h"
#include "avatar_telemanip/station/tick_cost_histogram.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

constexpr int kMaxCommandSize = 16;  // larger commands are refused as wrong-size anyway

/// An ArmCommand as the loop takes it: fixed size, the received length kept so the arm's own
/// check refuses a wrong size.
struct TorqueCommand {
  std::array<double, kMaxCommandSize> tau_nm{};  // [Nm]
  int size = 0;
};

/// A HandCommand as the loop takes it (the simulator refuses a wrong size).
struct FingerCommand {
  std::array<double, kMaxCommandSize> target_rad{};  // [rad]
  int size = 0;
};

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

std::int64_t tickOfStamp(const ros::Time& stamp) {
  return station::LinkModel::tickOfStampNs(static_cast<std::int64_t>(stamp.toNSec()));
}

/// StationSimulatorConfig::load reads the URDF from a file: hand it the parameter's text through
/// a temporary file.
std::string writeTemporaryUrdf(const std::string& xml) {
  char path[] = "/tmp/avatar_telemanip_station_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0)
    throw std::runtime_error("cannot create a temporary file for the URDF");
  close(fd);
  std::ofstream out(path);
  out << xml;
  if (!out)
    throw std::runtime_error(std::string("cannot write ") + path);
  return path;
}

}  // namespace

class StationPlantNodelet : public nodelet::Nodelet {
 public:
  ~StationPlantNodelet() override {
    running_.store(false);
    if (loop_.joinable())
      loop_.join();
  }

 private:
  // Where each joint_states entry comes from.
  struct JointSource {
    enum class Kind { kArm, kFinger, kFixedZero } kind = Kind::kFixedZero;
    int side = 0;
    int index = 0;  // arm joint or finger channel
    double multiplier = 1.0;
    double offset_rad = 0.0;
  };

  struct Arm {
    ros::Subscriber command_sub;
    ros::Publisher state_pub;
    ros::Publisher ft_pub;
    ros::ServiceServer recover_srv;
    std::unique_ptr<control::RealtimeBuffer<TorqueCommand>> commands;
    MessagePool<ArmState> state_pool;
    MessagePool<geometry_msgs::WrenchStamped> ft_pool;
    std::atomic<int> recover_request{0};  // 1: the loop shall call recover()
    std::atomic<int> recover_result{0};   // 0 pending, 1 recovered, 2 not stopped
    std::atomic<std::uint64_t> commands_received{0};
    std::atomic<std::uint64_t> refused{0};
    std::atomic<std::uint64_t> missed{0};
    std::atomic<std::uint64_t> missed_excused{0};
    std::atomic<std::uint64_t> reflexes{0};
    std::atomic<int> mode{0};
    std::atomic<int> reflex{0};
    std::atomic<int> last_reflex{0};      // the reason of the latest reflex stop
    std::uint64_t reflexes_reported = 0;  // diagnostics thread only
    // Hand (avatar) or glove (operator).
    ros::Subscriber hand_command_sub, glove_brakes_sub;
    ros::Publisher hand_state_pub, glove_state_pub;
    std::unique_ptr<control::RealtimeBuffer<FingerCommand>> finger_commands;
    std::unique_ptr<control::RealtimeBuffer<std::array<bool, plant::kNumFingers>>> glove_brakes;
    MessagePool<HandState> hand_state_pool;
    MessagePool<GloveState> glove_state_pool;
    Eigen::VectorXd finger_targets;  // [rad] preallocated
    std::atomic<std::uint64_t> hand_commands_refused{0};
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      station_ = readRequired<std::string>(pnh, "station");
      if (station_ != "avatar" && station_ != "operator") {
        throw ParameterError("parameter '" + qualified(pnh, "station") + "' = '" + station_ +
                             "' must be avatar or operator");
      }
      readOptional(pnh, "sync", sync_);
      readSyncParameters(pnh);
      readOptional(pnh, "joint_state_rate", joint_state_rate_hz_);
      checkRange(pnh, "joint_state_rate", joint_state_rate_hz_, 1.0, 1000.0);
      readOptional(pnh, "overrun_resync", overrun_resync_s_);
      checkRange(pnh, "overrun_resync", overrun_resync_s_, 0.001, 1.0);
      readOptional(pnh, "min_answer_time", min_answer_time_s_);
      checkRange(pnh, "min_answer_time", min_answer_time_s_, 0.0, 0.001);
      readOptional(pnh, "objects_rate", objects_rate_hz_);
      checkRange(pnh, "objects_rate", objects_rate_hz_, 1.0, 1000.0);
      std::string scenario_name;
      readOptional(pnh, "scenario", scenario_name);
      readOptional(pnh, "scenario_start", scenario_start_s_);
      checkRange(pnh, "scenario_start", scenario_start_s_, 0.0, 3600.0);

      const std::string urdf_xml = readRequired<std::string>(nh, "robot_description");
      const std::string source_dir = ros::package::getPath("avatar_telemanip");
      if (source_dir.empty())
        throw std::runtime_error("package avatar_telemanip not found");
      const std::string urdf_path = writeTemporaryUrdf(urdf_xml);
      plant::StationSimulatorConfig config;
      try {
        config = plant::StationSimulatorConfig::load(
            station_ == "avatar" ? plant::StationKind::kAvatar : plant::StationKind::kOperator,
            source_dir, urdf_path);
      } catch (...) {
        std::remove(urdf_path.c_str());
        throw;
      }
      std::remove(urdf_path.c_str());
      if (!scenario_name.empty()) {
        scenario_ = std::make_unique<plant::Scenario>(loadScenario(pnh, source_dir, scenario_name));
        // Avatar: the world holds the objects the scenario places (none: the bare table), as
        // the synchronized harness builds it.
        if (station_ == "avatar") {
          if (scenario_->objects().empty())
            config.objects.clear();
          else
            config.applyScenario(*scenario_);
        }
      }
      config.validate();
      simulator_ = std::make_unique<plant::StationSimulator>(config);
      // Operator: the simulated human follows the scenario from the plant's start (simulator
      // time 0) plus scenario_start.
      if (scenario_ && station_ == "operator")
        simulator_->setScenario(scenario_.get(), scenario_start_s_);
      buildJointStateMap(urdf_xml);
    } catch (const std::exception& e) {
      NODELET_FATAL("StationPlant: %s", e.what());
      throw;
    }

    // --- preallocate ---------------------------------------------------------------------
    constexpr std::size_t kPoolSize = 32;
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      Arm& arm = arms_[s];
      arm.commands = std::make_unique<control::RealtimeBuffer<TorqueCommand>>();
      ArmState state_prototype;
      state_prototype.header.frame_id = station_ + "/" + side + "/link0";
      arm.state_pool.init(kPoolSize, state_prototype);
      geometry_msgs::WrenchStamped ft_prototype;
      ft_prototype.header.frame_id = station_ + "/" + side + "/ft_sensor";
      arm.ft_pool.init(kPoolSize, ft_prototype);
      const plant::Side ps = static_cast<plant::Side>(s);
      const std::size_t channels = simulator_->fingerChannelNames(ps).size();
      arm.finger_commands = std::make_unique<control::RealtimeBuffer<FingerCommand>>();
      arm.glove_brakes =
          std::make_unique<control::RealtimeBuffer<std::array<bool, plant::kNumFingers>>>();
      arm.finger_targets = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(channels));
      HandState hand_prototype;
      hand_prototype.header.frame_id = station_ + "/" + side + "/hand";
      hand_prototype.position_rad.assign(channels, 0.0);
      hand_prototype.current_a.assign(channels, 0.0);
      arm.hand_state_pool.init(kPoolSize, hand_prototype);
      GloveState glove_prototype;
      glove_prototype.header.frame_id = station_ + "/" + side + "/hand";
      glove_prototype.joints_rad.assign(plant::kGloveJoints, 0.0);
      arm.glove_state_pool.init(kPoolSize, glove_prototype);
    }
    sensor_msgs::JointState joints_prototype;
    joints_prototype.name = joint_names_;
    joints_prototype.position.assign(joint_names_.size(), 0.0);
    joints_prototype.velocity.assign(joint_names_.size(), 0.0);
    joint_pool_.init(8, joints_prototype);
    std::vector<std::string> object_names;
    for (int i = 0; i < simulator_->objectCount(); ++i)
      object_names.push_back(simulator_->objectName(i));
    if (!object_names.empty()) {
      geometry_msgs::PoseArray objects_prototype;
      objects_prototype.header.frame_id = station_ + "/world";
      objects_prototype.poses.resize(object_names.size());
      objects_pool_.init(8, objects_prototype);
    }
    pnh.setParam("object_names", object_names);

    // --- wiring ------------------------------------------------------------------------
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      Arm& arm = arms_[s];
      // Synchronized: a recorder over TCP may lag a few hundred ticks behind a fast run.
      arm.state_pub = nh.advertise<ArmState>(side + "/arm_state", sync_ ? 2000 : 10);
      arm.ft_pub = nh.advertise<geometry_msgs::WrenchStamped>(side + "/ft_raw", 10);
      arm.command_sub = nh.subscribe<ArmCommand>(
          side + "/arm_command", 10,
          boost::bind(&StationPlantNodelet::onCommand, this, s, boost::placeholders::_1),
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      const plant::Side ps = static_cast<plant::Side>(s);
      if (!simulator_->fingerChannelNames(ps).empty()) {
        arm.hand_state_pub = nh.advertise<HandState>(side + "/hand_state", 10);
        arm.hand_command_sub = nh.subscribe<HandCommand>(
            side + "/hand_command", 10,
            boost::bind(&StationPlantNodelet::onHandCommand, this, s, boost::placeholders::_1),
            ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      }
      if (station_ == "operator") {
        arm.glove_state_pub = nh.advertise<GloveState>(side + "/glove_state", 10);
        arm.glove_brakes_sub = nh.subscribe<FingerBrakes>(
            side + "/glove_brakes", 10,
            boost::bind(&StationPlantNodelet::onGloveBrakes, this, s, boost::placeholders::_1),
            ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
      }
      arm.recover_srv =
          nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
              side + "/recover", boost::bind(&StationPlantNodelet::onRecover, this, s,
                                             boost::placeholders::_1, boost::placeholders::_2));
    }
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 10);
    if (simulator_->objectCount() > 0)
      objects_pub_ = nh.advertise<geometry_msgs::PoseArray>("objects", 10);

    diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    diagnostics_->setHardwareID(station_ + "_plant");
    diagnostics_->add("plant", this, &StationPlantNodelet::diagnose);
    if (sync_) {
      // Wall clock: a stalled run still reports.
      diagnostics_wall_timer_ =
          nh.createWallTimer(ros::WallDuration(1.0),
                             [this](const ros::WallTimerEvent&) { diagnostics_->force_update(); });
    } else {
      diagnostics_timer_ = nh.createTimer(
          ros::Duration(1.0), [this](const ros::TimerEvent&) { diagnostics_->force_update(); });
    }

    joint_state_every_ = std::max(1, static_cast<int>(1000.0 / joint_state_rate_hz_ + 0.5));
    objects_every_ = std::max(1, static_cast<int>(1000.0 / objects_rate_hz_ + 0.5));
    if (sync_) {
      setUpSync(nh);
    } else {
      running_.store(true);
      loop_ = std::thread(&StationPlantNodelet::loop, this);
    }
    NODELET_INFO("StationPlant: %s station %s, %zu joint states, %d objects%s%s", station_.c_str(),
                 sync_ ? "synchronized over /clock" : "in real time", joint_names_.size(),
                 simulator_->objectCount(), scenario_ ? ", scenario " : "",
                 scenario_ ? scenario_->name().c_str() : "");
  }

  /// config/scenarios/<name>.yaml; a name that is not a file or a file with a bad field stops
  /// the nodelet with a message naming the parameter (and the field).
  static plant::Scenario loadScenario(const ros::NodeHandle& pnh,
                                      const std::string& source_dir,
                                      const std::string& name) {
    const std::string path = source_dir + "/config/scenarios/" + name + ".yaml";
    if (!std::ifstream(path).good()) {
      throw ParameterError("parameter '" + qualified(pnh, "scenario") + "' = '" + name +
                           "': no file " + path + " (a name of config/scenarios/*.yaml)");
    }
    try {
      return plant::Scenario::fromFile(path);
    } catch (const plant::ScenarioError& e) {
      throw ParameterError("parameter '" + qualified(pnh, "scenario") + "' = '" + name +
                           "': " + e.what());
    }
  }

  /// joint_states: every movable joint of the URDF, from the arms, the finger channels, or the
  /// channel a mimic joint follows.
  void buildJointStateMap(const std::string& urdf_xml) {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
    if (!model)
      throw std::invalid_argument("robot_description is not a valid URDF");
    std::map<std::string, JointSource> direct;  // arm joints and channel joints
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string prefix =
          station_ + "/" + plant::toString(static_cast<plant::Side>(s)) + "/";
      for (int j = 0; j < kArmDof; ++j) {
        JointSource src;
        src.kind = JointSource::Kind::kArm;
        src.side = s;
        src.index = j;
        direct[prefix + "joint" + std::to_string(j + 1)] = src;
      }
      const auto& channels = simulator_->fingerChannelNames(static_cast<plant::Side>(s));
      const std::string hand = simulator_->config().end_effector[s];
      for (std::size_t c = 0; c < channels.size(); ++c) {
        JointSource src;
        src.kind = JointSource::Kind::kFinger;
        src.side = s;
        src.index = static_cast<int>(c);
        direct[prefix + hand + "/" + channels[c]] = src;
      }
    }
    for (const auto& entry : model->joints_) {
      const urdf::Joint& joint = *entry.second;
      if (joint.type == urdf::Joint::FIXED || joint.type == urdf::Joint::FLOATING ||
          joint.type == urdf::Joint::PLANAR) {
        continue;
      }
      JointSource src;
      auto it = direct.find(joint.name);
      if (it != direct.end()) {
        src = it->second;
      } else if (joint.mimic) {
        auto followed = direct.find(joint.mimic->joint_name);
        if (followed != direct.end()) {
          src = followed->second;
          src.multiplier = joint.mimic->multiplier;
          src.offset_rad = joint.mimic->offset;
        }
      }
      if (src.kind == JointSource::Kind::kFixedZero) {
        NODELET_WARN("StationPlant: joint %s has no simulated source; published at 0",
                     joint.name.c_str());
      }
      joint_names_.push_back(joint.name);
      joint_sources_.push_back(src);
    }
  }

  // --- callback threads ------------------------------------------------------------------
  void onCommand(int side, const ArmCommand::ConstPtr& msg) {
    TorqueCommand command;
    command.size = static_cast<int>(msg->tau.size() > static_cast<std::size_t>(kMaxCommandSize)
                                        ? kMaxCommandSize
                                        : msg->tau.size());
    for (int i = 0; i < command.size; ++i)
      command.tau_nm[i] = msg->tau[i];
    arms_[side].commands_received.fetch_add(1, std::memory_order_relaxed);
    if (sync_) {
      SyncInputs& in = sync_inputs_[side];
      in.command = command;
      in.command_tick = static_cast<std::int64_t>(msg->tick);
      in.command_expected.arrived();
      tryAdvance();
      return;
    }
    arms_[side].commands->write(command);
  }

  void onHandCommand(int side, const HandCommand::ConstPtr& msg) {
    FingerCommand command;
    // A longer command is refused as wrong-size by the simulator: keep one value too many.
    command.size = static_cast<int>(std::min<std::size_t>(msg->target_rad.size(), kMaxCommandSize));
    for (int i = 0; i < command.size; ++i)
      command.target_rad[i] = msg->target_rad[i];
    if (sync_) {
      SyncInputs& in = sync_inputs_[side];
      in.fingers = command;
      in.fingers_tick = tickOfStamp(msg->header.stamp);
      in.fingers_expected.arrived();
      tryAdvance();
      return;
    }
    arms_[side].finger_commands->write(command);
  }

  void onGloveBrakes(int side, const FingerBrakes::ConstPtr& msg) {
    std::array<bool, plant::kNumFingers> brakes{};
    for (int f = 0; f < plant::kNumFingers; ++f)
      brakes[f] = msg->brake[f];
    if (sync_) {
      SyncInputs& in = sync_inputs_[side];
      in.brakes = brakes;
      in.brakes_tick = tickOfStamp(msg->header.stamp);
      in.brakes_expected.arrived();
      tryAdvance();
      return;
    }
    arms_[side].glove_brakes->write(brakes);
  }

  bool onRecover(int side, std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    Arm& arm = arms_[side];
    if (sync_) {
      // The callback queue's one thread owns the simulator: recover between two ticks.
      const bool ok = simulator_->arm(static_cast<plant::Side>(side)).recover();
      res.success = ok;
      res.message = ok ? "recovered: the arm stays braked until the next command"
                       : "the arm was not stopped by a reflex";
      return true;
    }
    arm.recover_result.store(0);
    arm.recover_request.store(1);
    for (int i = 0; i < 500 && arm.recover_result.load() == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const int result = arm.recover_result.load();
    res.success = result == 1;
    res.message = result == 1   ? "recovered: the arm stays braked until the next command"
                  : result == 2 ? "the arm was not stopped by a reflex"
                                : "the plant loop did not answer";
    return true;
  }

  // --- synchronized mode (all on the nodelet's callback queue) ---------------------------
  void readSyncParameters(const ros::NodeHandle& pnh) {
    readOptional(pnh, "sync_timeout", sync_timeout_s_);
    checkRange(pnh, "sync_timeout", sync_timeout_s_, 0.001, 10.0);
    readOptional(pnh, "sync_start_timeout", sync_start_timeout_s_);
    checkRange(pnh, "sync_start_timeout", sync_start_timeout_s_, 0.0, 3600.0);
    readOptional(pnh, "publish_clock", publish_clock_);
    station::LinkModelParameters link;
    station::loadLinkModelParameters(RosParameterSource(pnh), "link_", link);
    link_ = std::make_unique<station::LinkModel>(link);
    // A message answers a state and reaches the other station with its next state at the
    // earliest: 0 ms is one tick.
    link_delay_ticks_ = std::max<std::int64_t>(1, link.delayTicks());
    const bool avatar = station_ == "avatar";
    link_ns_ = avatar ? "" : "link";
    readOptional(pnh, "link_ns", link_ns_);
    remote_ns_ = avatar ? "/operator" : "/avatar";
    readOptional(pnh, "remote_ns", remote_ns_);
  }

  static std::string join(const std::string& ns, const std::string& name) {
    return ns.empty() ? name : ns + "/" + name;
  }

  /// Wiring of the synchronized mode. This station's controllers talk to the other station on
  /// <link_ns>/<side>/...: the plant collects what they send there in answer to the states of
  /// tick k into one LinkFrame (link_frames, to the remote plant) and republishes the remote
  /// plant's frames there, link_delay_ms ticks after the tick they answer.
  void setUpSync(ros::NodeHandle& nh) {
    const bool avatar = station_ == "avatar";
    const int ring = static_cast<int>(2 * link_delay_ticks_ + 64);
    remote_frames_.assign(static_cast<std::size_t>(ring), LinkFrame::ConstPtr());
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      SyncSide& ss = sync_sides_[s];
      if (avatar) {
        // Out: feedback and brakes; in: pose commands and glove samples.
        ss.out_a = nh.subscribe<AvatarFeedback>(
            join(link_ns_, side + "/feedback"), 10,
            boost::bind(&StationPlantNodelet::onOutFeedback, this, s, boost::placeholders::_1));
        ss.out_b = nh.subscribe<FingerBrakes>(
            join(link_ns_, side + "/finger_brakes"), 10,
            boost::bind(&StationPlantNodelet::onOutBrakes, this, s, boost::placeholders::_1));
        ss.in_a = nh.advertise<HandPoseCommand>(join(link_ns_, side + "/hand_pose_command"), 10);
        ss.in_b = nh.advertise<GloveState>(join(link_ns_, side + "/glove_state"), 10);
        HandPoseCommand pose;
        ss.pose_pool.init(8, pose);
        GloveState glove;
        glove.joints_rad.assign(plant::kGloveJoints, 0.0);
        ss.glove_pool.init(8, glove);
      } else {
        ss.out_a = nh.subscribe<HandPoseCommand>(
            join(link_ns_, side + "/hand_pose_command"), 10,
            boost::bind(&StationPlantNodelet::onOutPose, this, s, boost::placeholders::_1));
        ss.out_b = nh.subscribe<GloveState>(
            join(link_ns_, side + "/glove_state"), 10,
            boost::bind(&StationPlantNodelet::onOutGlove, this, s, boost::placeholders::_1));
        ss.in_a = nh.advertise<AvatarFeedback>(join(link_ns_, side + "/feedback"), 10);
        ss.in_b = nh.advertise<FingerBrakes>(join(link_ns_, side + "/finger_brakes"), 10);
        AvatarFeedback feedback;
        ss.feedback_pool.init(8, feedback);
        FingerBrakes brakes;
        ss.brakes_pool.init(8, brakes);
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
    watchdog_ = nh.createWallTimer(ros::WallDuration(std::min(0.01, sync_timeout_s_ / 4.0)),
                                   &StationPlantNodelet::onWatchdog, this);
  }

  /// The connections the first tick waits for (bounded by sync_start_timeout): the controllers'
  /// and the remote plant's. Writes what is missing into `missing`.
  bool syncConnected(std::string& missing) const {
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
        need(arm.hand_state_pub.getNumSubscribers() > 0 &&
                 arm.hand_command_sub.getNumPublishers() > 0,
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

  void onWatchdog(const ros::WallTimerEvent&) {
    const ros::WallTime now = ros::WallTime::now();
    if (pending_tick_ < 0) {
      std::string missing;
      const bool connected = syncConnected(missing);
      const double waited_s = (now - sync_started_wall_).toSec();
      if (connected || waited_s > sync_start_timeout_s_) {
        if (!connected) {
          NODELET_WARN("StationPlant: synchronized start after %.1f s without %s", waited_s,
                       missing.c_str());
          remote_lost_ = frame_sub_.getNumPublishers() == 0;
        }
        run_started_wall_ = now;
        syncTick(0);
      } else {
        NODELET_INFO_THROTTLE(2.0, "StationPlant: synchronized start waits for %s",
                              missing.c_str());
      }
      return;
    }
    // Until the remote plant's first frame came (it may still be starting), the start bound.
    const double bound_s = remote_received_tick_ < 0 && !remoteReady(pending_tick_ + 1)
                               ? sync_start_timeout_s_
                               : sync_timeout_s_;
    if (!local_closed_ || (now - waiting_since_).toSec() < bound_s)
      return;
    // Stalled: proceed as a missed tick and say which input did not come.
    // Each missing input is not waited for again until it answers again.
    stalled_ticks_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t k = pending_tick_;
    if (!remoteReady(k + 1)) {
      stalled_remote_.fetch_add(1, std::memory_order_relaxed);
      remote_lost_ = true;
    }
    for (int s = 0; s < plant::kNumSides; ++s) {
      SyncInputs& in = sync_inputs_[s];
      if (in.command_expected.waitedFor() && in.command_tick != k) {
        stalled_arm_[s].fetch_add(1, std::memory_order_relaxed);
        in.command_expected.lost = true;
      }
      const bool fingers = in.fingers_expected.waitedFor() && in.fingers_tick != k;
      const bool brakes = in.brakes_expected.waitedFor() && in.brakes_tick != k;
      if (fingers || brakes) {
        stalled_hand_[s].fetch_add(1, std::memory_order_relaxed);
        in.fingers_expected.lost = in.fingers_expected.lost || fingers;
        in.brakes_expected.lost = in.brakes_expected.lost || brakes;
      }
    }
    if ((now - last_stall_warning_).toSec() >= 1.0) {
      last_stall_warning_ = now;
      NODELET_WARN(
          "StationPlant %s: tick %lld proceeded after %.0f ms without every input: a missed tick "
          "(missed so far: %llu; stalled by the left arm %llu, right arm %llu, left hand %llu, "
          "right hand %llu, remote station %llu)",
          station_.c_str(), static_cast<long long>(k + 1), 1000.0 * sync_timeout_s_,
          static_cast<unsigned long long>(stalled_ticks_.load()),
          static_cast<unsigned long long>(stalled_arm_[0].load()),
          static_cast<unsigned long long>(stalled_arm_[1].load()),
          static_cast<unsigned long long>(stalled_hand_[0].load()),
          static_cast<unsigned long long>(stalled_hand_[1].load()),
          static_cast<unsigned long long>(stalled_remote_.load()));
    }
    syncTick(k + 1);
  }

  /// The remote frames a station needs before it publishes the states of tick `next`.
  bool remoteReady(std::int64_t next) const {
    const std::int64_t due = next - link_delay_ticks_;
    return remote_lost_ || due < 0 || remote_received_tick_ >= due;
  }

  bool localReady(std::int64_t k) const {
    for (int s = 0; s < plant::kNumSides; ++s) {
      const SyncInputs& in = sync_inputs_[s];
      if (in.command_expected.waitedFor() && in.command_tick != k)
        return false;
      if (in.fingers_expected.waitedFor() && in.fingers_tick != k)
        return false;
      if (in.brakes_expected.waitedFor() && in.brakes_tick != k)
        return false;
    }
    return true;
  }

  void tryAdvance() {
    if (pending_tick_ < 0 || !local_closed_)
      return;
    if (localReady(pending_tick_) && remoteReady(pending_tick_ + 1))
      syncTick(pending_tick_ + 1);
  }

  /// One synchronized tick: apply the answers to tick k - 1, step, hand the remote messages
  /// due at k to the controllers, then the states of k (in this order on the controllers'
  /// queues), then queue the marker that runs after the controllers answered.
  void syncTick(std::int64_t k) {
    const ros::WallTime start = ros::WallTime::now();
    if (pending_tick_ >= 0)
      wait_wall_s_ += (start - closed_at_).toSec();
    if (k > 0) {
      const std::int64_t answered = k - 1;
      for (int s = 0; s < plant::kNumSides; ++s) {
        const plant::Side side = static_cast<plant::Side>(s);
        SyncInputs& in = sync_inputs_[s];
        if (in.command_tick == answered) {
          simulator_->arm(side).setTorqueCommand(
              Eigen::Map<const Eigen::VectorXd>(in.command.tau_nm.data(), in.command.size));
        }
        if (arms_[s].hand_state_pub && in.fingers_tick == answered) {
          const bool ok = in.fingers.size == arms_[s].finger_targets.size() &&
                          simulator_->setFingerTargets(
                              side, Eigen::Map<const Eigen::VectorXd>(in.fingers.target_rad.data(),
                                                                      in.fingers.size));
          if (!ok)
            arms_[s].hand_commands_refused.fetch_add(1, std::memory_order_relaxed);
        }
        if (arms_[s].glove_state_pub && in.brakes_tick == answered)
          simulator_->setGloveBrakes(side, in.brakes);
      }
      simulator_->step();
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
    pending_tick_ = tick;
    local_closed_ = false;
    waiting_since_ = ros::WallTime::now();
    step_wall_s_ += (waiting_since_ - start).toSec();
    queue_->addCallback(marker_, reinterpret_cast<std::uint64_t>(this));
  }

  /// Runs after every callback queued before it: the controllers have answered tick k and their
  /// answers are queued; the second marker runs after those.
  void onControllersAnswered() {
    queue_->addCallback(marker2_, reinterpret_cast<std::uint64_t>(this));
  }

  void onAnswersTaken() {
    const ros::WallTime now = ros::WallTime::now();
    answer_wall_s_ += (now - waiting_since_).toSec();
    closed_at_ = now;
    out_frame_->tick = static_cast<std::uint64_t>(pending_tick_);
    frame_pub_.publish(boost::shared_ptr<const LinkFrame>(out_frame_));
    out_frame_ = frame_pool_.acquire();
    for (int s = 0; s < plant::kNumSides; ++s) {
      out_frame_->pose_valid[s] = false;
      out_frame_->glove_valid[s] = false;
      out_frame_->feedback_valid[s] = false;
      out_frame_->brakes_valid[s] = false;
    }
    local_closed_ = true;
    tryAdvance();
  }

  // What this station's controllers send the other station: into the open frame.
  void onOutPose(int side, const HandPoseCommand::ConstPtr& msg) {
    out_frame_->pose[side] = *msg;
    out_frame_->pose_valid[side] = true;
  }
  void onOutGlove(int side, const GloveState::ConstPtr& msg) {
    out_frame_->glove[side] = *msg;
    out_frame_->glove_valid[side] = true;
  }
  void onOutFeedback(int side, const AvatarFeedback::ConstPtr& msg) {
    out_frame_->feedback[side] = *msg;
    out_frame_->feedback_valid[side] = true;
  }
  void onOutBrakes(int side, const FingerBrakes::ConstPtr& msg) {
    out_frame_->brakes[side] = *msg;
    out_frame_->brakes_valid[side] = true;
  }

  void onRemoteFrame(const LinkFrame::ConstPtr& msg) {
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
    remote_received_tick_ = std::max(remote_received_tick_, tick);
    remote_lost_ = false;
    tryAdvance();
  }

  /// The remote frames of ticks up to k - delay, in tick order, to this station's controllers.
  void deliverRemote(std::int64_t k) {
    for (int i = 0; i < late_count_; ++i) {
      relay(*late_[static_cast<std::size_t>(i)]);
      late_[static_cast<std::size_t>(i)].reset();
    }
    late_count_ = 0;
    const std::int64_t due = k - link_delay_ticks_;
    for (std::int64_t t = delivered_up_to_ + 1; t <= due; ++t) {
      LinkFrame::ConstPtr& slot =
          remote_frames_[static_cast<std::size_t>(t) % remote_frames_.size()];
      if (slot && static_cast<std::int64_t>(slot->tick) == t)
        relay(*slot);
      slot.reset();
    }
    delivered_up_to_ = std::max(delivered_up_to_, due);
  }

  bool dropped(std::uint64_t tick, station::LinkStream stream, int side) {
    if (link_->delivers(static_cast<std::int64_t>(tick), stream, side))
      return false;
    messages_dropped_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  void relay(const LinkFrame& frame) {
    for (int s = 0; s < plant::kNumSides; ++s) {
      SyncSide& ss = sync_sides_[s];
      if (frame.pose_valid[s] && !dropped(frame.tick, station::LinkStream::kArm, s)) {
        boost::shared_ptr<HandPoseCommand> m = ss.pose_pool.acquire();
        *m = frame.pose[s];
        ss.in_a.publish(boost::shared_ptr<const HandPoseCommand>(m));
      }
      if (frame.glove_valid[s] && !dropped(frame.tick, station::LinkStream::kHand, s)) {
        boost::shared_ptr<GloveState> m = ss.glove_pool.acquire();
        *m = frame.glove[s];
        ss.in_b.publish(boost::shared_ptr<const GloveState>(m));
      }
      if (frame.feedback_valid[s] && !dropped(frame.tick, station::LinkStream::kArm, s)) {
        boost::shared_ptr<AvatarFeedback> m = ss.feedback_pool.acquire();
        *m = frame.feedback[s];
        ss.in_a.publish(boost::shared_ptr<const AvatarFeedback>(m));
      }
      if (frame.brakes_valid[s] && !dropped(frame.tick, station::LinkStream::kHand, s)) {
        boost::shared_ptr<FingerBrakes> m = ss.brakes_pool.acquire();
        *m = frame.brakes[s];
        ss.in_b.publish(boost::shared_ptr<const FingerBrakes>(m));
      }
    }
  }

  // --- the loop thread -------------------------------------------------------------------
  void loop() {
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::microseconds(1000);
    const auto resync = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(overrun_resync_s_));
    const int joint_state_every =
        std::max(1, static_cast<int>(1000.0 / joint_state_rate_hz_ + 0.5));
    const int objects_every = std::max(1, static_cast<int>(1000.0 / objects_rate_hz_ + 0.5));
    const auto min_answer = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(min_answer_time_s_));
    auto next = Clock::now();
    auto published = next - period;
    auto last_wake = next;
    std::int64_t ticks = 0;
    while (running_.load(std::memory_order_relaxed) && ros::ok()) {
      next += period;
      const auto now = Clock::now();
      if (now > next + resync) {
        // Too far behind (the machine was busy): drop the backlog instead of racing through it.
        next = now;
        overruns_.fetch_add(1, std::memory_order_relaxed);
      }
      std::this_thread::sleep_until(next);
      const auto wake = Clock::now();
      wake_lateness_.record(
          std::chrono::duration_cast<std::chrono::nanoseconds>(wake - next).count());
      if (ticks > 0)
        period_error_.record(
            std::abs(std::chrono::duration_cast<std::chrono::nanoseconds>(wake - last_wake - period)
                         .count()));
      last_wake = wake;
      // Catching up, this tick follows the last states too soon for any controller to answer
      // them: a missing command is this loop's lateness, not the controller's.
      const bool excuse = wake - published < min_answer;
      tick(ticks % joint_state_every == 0, ticks % objects_every == 0, excuse);
      published = Clock::now();
      ++ticks;
    }
  }

  void tick(bool publish_joints, bool publish_objects, bool excuse_missed) {
    takeRealTimeInputs();
    if (excuse_missed) {
      late_ticks_.fetch_add(1, std::memory_order_relaxed);
      for (int s = 0; s < plant::kNumSides; ++s)
        simulator_->arm(static_cast<plant::Side>(s)).excuseMissedCommand();
    }
    simulator_->step();
    publishState(ros::Time::now(), publish_joints, publish_objects);
  }

  /// Real time: the newest command of each input, handed over by the callback threads.
  void takeRealTimeInputs() {
    for (int s = 0; s < plant::kNumSides; ++s) {
      Arm& arm = arms_[s];
      plant::ArmInterface& iface = simulator_->arm(static_cast<plant::Side>(s));
      if (arm.recover_request.exchange(0) == 1) {
        arm.recover_result.store(iface.recover() ? 1 : 2);
      }
      if (arm.commands->pull()) {
        const TorqueCommand& command = arm.commands->latest();
        iface.setTorqueCommand(
            Eigen::Map<const Eigen::VectorXd>(command.tau_nm.data(), command.size));
      }
      if (arm.finger_commands->pull()) {
        const FingerCommand& command = arm.finger_commands->latest();
        const bool ok = command.size == arm.finger_targets.size() &&
                        simulator_->setFingerTargets(static_cast<plant::Side>(s),
                                                     Eigen::Map<const Eigen::VectorXd>(
                                                         command.target_rad.data(), command.size));
        if (!ok)
          arm.hand_commands_refused.fetch_add(1, std::memory_order_relaxed);
      }
      if (arm.glove_brakes->pull())
        simulator_->setGloveBrakes(static_cast<plant::Side>(s), arm.glove_brakes->latest());
    }
  }

  /// Everything the station reports after a step, stamped `stamp`.
  void publishState(const ros::Time& stamp, bool publish_joints, bool publish_objects) {
    for (int s = 0; s < plant::kNumSides; ++s) {
      const plant::Side side = static_cast<plant::Side>(s);
      Arm& arm = arms_[s];
      const plant::ArmState& state = simulator_->armState(side);
      // The F/T sample before the state it belongs with: the controller answering the state
      // then has the newest sample (on one ordered queue, as in the synchronized mode, it is
      // taken before the state; TeleopSystem hands them over in the same order).
      if (simulator_->ftSampleReady(side)) {
        const Vector6d& w = simulator_->ftSample(side);
        boost::shared_ptr<geometry_msgs::WrenchStamped> msg = arm.ft_pool.acquire();
        msg->header.stamp = stamp;
        msg->wrench.force.x = w[0];
        msg->wrench.force.y = w[1];
        msg->wrench.force.z = w[2];
        msg->wrench.torque.x = w[3];
        msg->wrench.torque.y = w[4];
        msg->wrench.torque.z = w[5];
        arm.ft_pub.publish(boost::shared_ptr<const geometry_msgs::WrenchStamped>(msg));
      }
      {
        boost::shared_ptr<ArmState> msg = arm.state_pool.acquire();
        msg->header.stamp = stamp;
        msg->tick = static_cast<std::uint64_t>(state.tick);
        const Vector7d tau_measured = state.tauMeasuredWithoutGravity();
        for (int j = 0; j < kArmDof; ++j) {
          msg->q[j] = state.q[j];
          msg->dq[j] = state.qd[j];
          msg->tau_measured[j] = tau_measured[j];
        }
        const Vector6d& w = state.wrench_external_in_hand;
        msg->wrench_ext_hand.force.x = w[0];
        msg->wrench_ext_hand.force.y = w[1];
        msg->wrench_ext_hand.force.z = w[2];
        msg->wrench_ext_hand.torque.x = w[3];
        msg->wrench_ext_hand.torque.y = w[4];
        msg->wrench_ext_hand.torque.z = w[5];
        msg->mode = toMsgMode(state.mode);
        msg->reflex = toMsgReflex(state.reflex_reason);
        arm.state_pub.publish(boost::shared_ptr<const ArmState>(msg));
      }
      if (arm.hand_state_pub) {
        const auto& channels = simulator_->fingerChannels(side);
        boost::shared_ptr<HandState> msg = arm.hand_state_pool.acquire();
        msg->header.stamp = stamp;
        msg->header.seq = static_cast<std::uint32_t>(state.tick);
        for (std::size_t c = 0; c < channels.size(); ++c) {
          msg->position_rad[c] = channels[c].position_rad;
          msg->current_a[c] = channels[c].current_a;
        }
        arm.hand_state_pub.publish(boost::shared_ptr<const HandState>(msg));
      }
      if (arm.glove_state_pub) {
        const plant::GloveReadings glove = simulator_->gloveReadings(side);
        boost::shared_ptr<GloveState> msg = arm.glove_state_pool.acquire();
        msg->header.stamp = stamp;
        msg->header.seq = static_cast<std::uint32_t>(state.tick);
        for (int j = 0; j < plant::kGloveJoints; ++j)
          msg->joints_rad[j] = glove[j];
        arm.glove_state_pub.publish(boost::shared_ptr<const GloveState>(msg));
      }
      arm.refused.store(state.refused_total, std::memory_order_relaxed);
      arm.missed.store(state.missed_total, std::memory_order_relaxed);
      arm.missed_excused.store(state.missed_excused_total, std::memory_order_relaxed);
      arm.reflexes.store(state.reflex_count, std::memory_order_relaxed);
      arm.mode.store(static_cast<int>(state.mode), std::memory_order_relaxed);
      arm.reflex.store(static_cast<int>(state.reflex_reason), std::memory_order_relaxed);
      if (state.reflex_reason != plant::ReflexReason::kNone)
        arm.last_reflex.store(static_cast<int>(state.reflex_reason), std::memory_order_relaxed);
    }

    if (publish_joints) {
      boost::shared_ptr<sensor_msgs::JointState> msg = joint_pool_.acquire();
      msg->header.stamp = stamp;
      for (std::size_t i = 0; i < joint_sources_.size(); ++i) {
        const JointSource& src = joint_sources_[i];
        double q = 0.0, qd = 0.0;
        if (src.kind == JointSource::Kind::kArm) {
          const plant::ArmState& state = simulator_->armState(static_cast<plant::Side>(src.side));
          q = state.q[src.index];
          qd = state.qd[src.index];
        } else if (src.kind == JointSource::Kind::kFinger) {
          const plant::FingerChannelState& channel =
              simulator_->fingerChannels(static_cast<plant::Side>(src.side))[src.index];
          q = channel.position_rad;
          qd = channel.velocity_rad_per_s;
        }
        msg->position[i] = src.multiplier * q + src.offset_rad;
        msg->velocity[i] = src.multiplier * qd;
      }
      joint_pub_.publish(boost::shared_ptr<const sensor_msgs::JointState>(msg));
    }
    if (publish_objects && objects_pub_)
      publishObjects(stamp);
    ticks_done_.fetch_add(1, std::memory_order_relaxed);
  }

  /// The objects' poses in the station world, in the order of the object_names parameter.
  void publishObjects(const ros::Time& stamp) {
    boost::shared_ptr<geometry_msgs::PoseArray> msg = objects_pool_.acquire();
    msg->header.stamp = stamp;
    for (int i = 0; i < simulator_->objectCount(); ++i) {
      const Eigen::Isometry3d pose = simulator_->objectPoseInWorld(i);
      const Eigen::Quaterniond q(pose.linear());
      geometry_msgs::Pose& p = msg->poses[static_cast<std::size_t>(i)];
      p.position.x = pose.translation().x();
      p.position.y = pose.translation().y();
      p.position.z = pose.translation().z();
      p.orientation.w = q.w();
      p.orientation.x = q.x();
      p.orientation.y = q.y();
      p.orientation.z = q.z();
    }
    objects_pub_.publish(boost::shared_ptr<const geometry_msgs::PoseArray>(msg));
  }

  // --- diagnostics (timer thread) --------------------------------------------------------
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    const std::uint64_t ticks = ticks_done_.load();
    const double rate_hz = loop_rate_.update(ticks, ros::WallTime::now().toSec());
    bool reflex = false;
    for (int s = 0; s < plant::kNumSides; ++s) {
      Arm& arm = arms_[s];
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      const auto mode = static_cast<plant::ArmMode>(arm.mode.load());
      reflex = reflex || mode == plant::ArmMode::kReflex;
      status.add(side + " mode", plant::toString(mode));
      status.add(side + " reflex",
                 plant::toString(static_cast<plant::ReflexReason>(arm.reflex.load())));
      status.add(side + " reflex stops", arm.reflexes.load());
      status.add(side + " last reflex",
                 plant::toString(static_cast<plant::ReflexReason>(arm.last_reflex.load())));
      const std::uint64_t reflexes = arm.reflexes.load();
      if (reflexes > arm.reflexes_reported) {
        // Reported here, once per diagnostics period, not from the 1 kHz loop.
        NODELET_WARN("StationPlant: %s arm stopped by a reflex: %s (%llu reflex stops so far)",
                     side.c_str(),
                     plant::toString(static_cast<plant::ReflexReason>(arm.last_reflex.load())),
                     static_cast<unsigned long long>(reflexes));
        arm.reflexes_reported = reflexes;
      }
      status.add(side + " commands received", arm.commands_received.load());
      status.add(side + " commands refused", arm.refused.load());
      status.add(side + " missed ticks", arm.missed.load());
      if (!sync_)
        status.add(side + " missed ticks excused", arm.missed_excused.load());
      status.add(side + " message pool misses", arm.state_pool.misses() + arm.ft_pool.misses() +
                                                    arm.hand_state_pool.misses() +
                                                    arm.glove_state_pool.misses());
      if (arm.hand_state_pub)
        status.add(side + " hand commands refused", arm.hand_commands_refused.load());
    }
    status.add("loop rate [Hz]", rate_hz);
    status.add("ticks", ticks);
    status.add("overruns (resynchronised)", overruns_.load());
    if (!sync_) {
      status.add("ticks too soon to answer (misses excused)", late_ticks_.load());
      station::addWindow(status, "loop period error", period_error_.takeWindow());
      station::addWindow(status, "loop wake-up lateness", wake_lateness_.takeWindow());
    }
    if (sync_) {
      status.add("sync: tick", pending_tick_);
      status.add("sync: real-time factor", rate_hz / 1000.0);
      status.add("sync: missed ticks (stalled inputs)", stalled_ticks_.load());
      for (int s = 0; s < plant::kNumSides; ++s) {
        const std::string side = plant::toString(static_cast<plant::Side>(s));
        status.add("sync: stalled by the " + side + " arm controller", stalled_arm_[s].load());
        status.add("sync: stalled by the " + side + " hand", stalled_hand_[s].load());
      }
      status.add("sync: stalled by the remote station", stalled_remote_.load());
      status.add("sync: link delay [ticks]", link_delay_ticks_);
      const double n = static_cast<double>(std::max<std::int64_t>(1, pending_tick_));
      status.add("sync: wall time per tick, step and publish [ms]", 1000.0 * step_wall_s_ / n);
      status.add("sync: wall time per tick, controllers answering [ms]",
                 1000.0 * answer_wall_s_ / n);
      status.add("sync: wall time per tick, waiting for inputs [ms]", 1000.0 * wait_wall_s_ / n);
      status.add("sync: remote frames received", frames_received_.load());
      status.add("sync: remote frames late", late_frames_.load());
      status.add("sync: remote messages dropped", messages_dropped_.load());
    }
    const bool new_stalls = stalled_ticks_.load() > last_diag_stalled_;
    last_diag_stalled_ = stalled_ticks_.load();
    if (reflex) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "an arm is stopped by a reflex");
    } else if (sync_ && new_stalls) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "synchronized: ticks proceeded without every input");
    } else if (sync_) {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "synchronized");
    } else if (rate_hz < 900.0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "loop below 1 kHz");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
    }
  }

  std::string station_;
  double joint_state_rate_hz_ = 100.0;         // [Hz]
  double overrun_resync_s_ = 0.01;             // [s]
  double min_answer_time_s_ = 0.0002;          // [s] real time
  double objects_rate_hz_ = 100.0;             // [Hz]
  double scenario_start_s_ = 0.0;              // [s] simulator time of the scenario's t = 0
  std::unique_ptr<plant::Scenario> scenario_;  // outlives the simulator's use of it
  std::unique_ptr<plant::StationSimulator> simulator_;
  std::array<Arm, plant::kNumSides> arms_;
  std::vector<std::string> joint_names_;
  std::vector<JointSource> joint_sources_;
  ros::Publisher joint_pub_;
  MessagePool<sensor_msgs::JointState> joint_pool_;
  ros::Publisher objects_pub_;
  MessagePool<geometry_msgs::PoseArray> objects_pool_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  ros::Timer diagnostics_timer_;
  ros::WallTimer diagnostics_wall_timer_;
  station::RateMeter loop_rate_;  // [Hz] ticks between diagnostics reports
  std::uint64_t last_diag_stalled_ = 0;
  std::atomic<std::uint64_t> ticks_done_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> late_ticks_{0};  // real time: ticks too soon after the last states
  // Real time, written by the loop thread, read by the diagnostics timer: |wake-up interval -
  // 1 ms| and how late sleep_until() returned [ns].
  station::TickCostHistogram period_error_;
  station::TickCostHistogram wake_lateness_;
  // Synchronized mode (touched only by the callback queue's one thread, except the counters).
  // An input is waited for once it has answered (a controller taring its F/T sensor does not
  // answer yet) and until it stalled (then it is waited for again when it answers again).
  struct Expected {
    bool answered = false;
    bool lost = false;
    void arrived() {
      answered = true;
      lost = false;
    }
    bool waitedFor() const { return answered && !lost; }
  };
  struct SyncInputs {
    TorqueCommand command;
    std::int64_t command_tick = -1;  // the ArmState.tick it answers
    Expected command_expected;
    FingerCommand fingers;
    std::int64_t fingers_tick = -1;
    Expected fingers_expected;
    std::array<bool, plant::kNumFingers> brakes{};
    std::int64_t brakes_tick = -1;
    Expected brakes_expected;
  };
  struct SyncSide {
    ros::Subscriber out_a, out_b;  // what the controllers send the remote station
    ros::Publisher in_a, in_b;     // what the remote station sent, delayed
    MessagePool<HandPoseCommand> pose_pool;
    MessagePool<GloveState> glove_pool;
    MessagePool<AvatarFeedback> feedback_pool;
    MessagePool<FingerBrakes> brakes_pool;
  };
  bool sync_ = false;
  double sync_timeout_s_ = 1.0;         // [s] wall clock
  double sync_start_timeout_s_ = 60.0;  // [s] wall clock
  bool publish_clock_ = true;
  std::int64_t link_delay_ticks_ = 1;  // [ticks] incoming
  std::unique_ptr<station::LinkModel> link_;  // which remote messages arrive
  std::string link_ns_, remote_ns_;
  int joint_state_every_ = 10;  // [ticks]
  int objects_every_ = 10;      // [ticks]
  std::array<SyncInputs, plant::kNumSides> sync_inputs_;
  std::array<SyncSide, plant::kNumSides> sync_sides_;
  MessagePool<LinkFrame> frame_pool_;
  boost::shared_ptr<LinkFrame> out_frame_;
  ros::Publisher frame_pub_, clock_pub_;
  ros::Subscriber frame_sub_;
  rosgraph_msgs::Clock clock_msg_;
  std::vector<LinkFrame::ConstPtr> remote_frames_;  // ring by tick
  std::array<LinkFrame::ConstPtr, 8> late_;
  int late_count_ = 0;
  std::int64_t remote_received_tick_ = -1;
  std::int64_t delivered_up_to_ = -1;
  std::int64_t pending_tick_ = -1;  // the tick whose states are out; -1 before the start
  bool local_closed_ = false;       // its answers are in (the markers ran)
  bool remote_lost_ = false;        // the remote stalled: not waited for until a frame comes
  ros::WallTime last_stall_warning_;
  ros::CallbackQueueInterface* queue_ = nullptr;
  boost::shared_ptr<QueuedCall> marker_, marker2_;
  ros::WallTimer watchdog_;
  ros::WallTime sync_started_wall_, run_started_wall_, waiting_since_, closed_at_;
  double step_wall_s_ = 0.0, answer_wall_s_ = 0.0, wait_wall_s_ = 0.0;  // [s] totals
  std::atomic<std::uint64_t> stalled_ticks_{0}, stalled_remote_{0}, frames_received_{0},
      late_frames_{0}, messages_dropped_{0};
  std::array<std::atomic<std::uint64_t>, plant::kNumSides> stalled_arm_{}, stalled_hand_{};
  std::atomic<bool> running_{false};
  std::thread loop_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::StationPlantNodelet, nodelet::Nodelet)
