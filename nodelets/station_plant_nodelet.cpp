// avatar_telemanip/StationPlant: one simulated station (plant::StationSimulator) behind the robot
// contract, in real time (paced by the wall clock, for people watching in rviz).
//
// Parameters (private): station (avatar | operator), sync (false; the synchronized,
// deterministic mode is driven by the ROS-free harness of system/, which steps both stations and
// the link between them without ROS), joint_state_rate (100 Hz), overrun_resync (0.01 s).
// The URDF is the robot_description parameter of the nodelet's namespace (the station's);
// config/ is found through ros::package::getPath.
//
// Topics (in the station namespace), per side: <side>/arm_command (in, ArmCommand),
// <side>/arm_state (ArmState, 1 kHz), <side>/ft_raw (WrenchStamped, 500 Hz, sensor frame),
// <side>/recover (std_srvs/Trigger); joint_states (arm and finger joints, mimic joints included).
// Hands: avatar, per side with a hand: <side>/hand_command (in, HandCommand: channel targets),
// <side>/hand_state (HandState, 1 kHz: channel positions and motor currents, in the order of
// config/hands/<hand>.yaml); operator: <side>/glove_state (GloveState, 1 kHz: the 20 glove
// readings, header.seq = tick), <side>/glove_brakes (in, FingerBrakes).
//
// Threading model:
//  - the loop thread (std::thread, steady clock, sleep_until) owns the simulator: it takes the
//    newest command per arm from a wait-free RealtimeBuffer, steps 1 ms, and publishes from
//    message pools (no allocation, no lock, no string building on that path);
//  - the nodelet's callback threads receive ArmCommand, HandCommand and FingerBrakes (converted
//    to fixed-size values and written into wait-free buffers) and serve recover (a request flag
//    the loop takes at the top of the next tick; the service thread waits for the loop's answer);
//  - a ros::Timer publishes diagnostics from counters the loop updates atomically.
#include <unistd.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/Trigger.h>
#include <urdf_parser/urdf_parser.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/ArmCommand.h"
#include "avatar_telemanip/ArmState.h"
#include "avatar_telemanip/FingerBrakes.h"
#include "avatar_telemanip/GloveState.h"
#include "avatar_telemanip/HandCommand.h"
#include "avatar_telemanip/HandState.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/nodelets/message_pool.h"
#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/nodelets/robot_contract.h"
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
    std::atomic<std::uint64_t> reflexes{0};
    std::atomic<int> mode{0};
    std::atomic<int> reflex{0};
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
      bool sync = false;
      readOptional(pnh, "sync", sync);
      if (sync) {
        throw ParameterError("parameter '" + qualified(pnh, "sync") +
                             "' = true: the synchronized mode is run by the ROS-free harness "
                             "(system/), not by this nodelet");
      }
      readOptional(pnh, "joint_state_rate", joint_state_rate_hz_);
      checkRange(pnh, "joint_state_rate", joint_state_rate_hz_, 1.0, 1000.0);
      readOptional(pnh, "overrun_resync", overrun_resync_s_);
      checkRange(pnh, "overrun_resync", overrun_resync_s_, 0.001, 1.0);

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
      config.validate();
      simulator_ = std::make_unique<plant::StationSimulator>(config);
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

    // --- wiring ------------------------------------------------------------------------
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      Arm& arm = arms_[s];
      arm.state_pub = nh.advertise<ArmState>(side + "/arm_state", 10);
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

    diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    diagnostics_->setHardwareID(station_ + "_plant");
    diagnostics_->add("plant", this, &StationPlantNodelet::diagnose);
    diagnostics_timer_ = nh.createTimer(
        ros::Duration(1.0), [this](const ros::TimerEvent&) { diagnostics_->force_update(); });

    running_.store(true);
    loop_ = std::thread(&StationPlantNodelet::loop, this);
    NODELET_INFO("StationPlant: %s station in real time, %zu joint states", station_.c_str(),
                 joint_names_.size());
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
    arms_[side].commands->write(command);
    arms_[side].commands_received.fetch_add(1, std::memory_order_relaxed);
  }

  void onHandCommand(int side, const HandCommand::ConstPtr& msg) {
    FingerCommand command;
    // A longer command is refused as wrong-size by the simulator: keep one value too many.
    command.size = static_cast<int>(std::min<std::size_t>(msg->target_rad.size(), kMaxCommandSize));
    for (int i = 0; i < command.size; ++i)
      command.target_rad[i] = msg->target_rad[i];
    arms_[side].finger_commands->write(command);
  }

  void onGloveBrakes(int side, const FingerBrakes::ConstPtr& msg) {
    std::array<bool, plant::kNumFingers> brakes{};
    for (int f = 0; f < plant::kNumFingers; ++f)
      brakes[f] = msg->brake[f];
    arms_[side].glove_brakes->write(brakes);
  }

  bool onRecover(int side, std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    Arm& arm = arms_[side];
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

  // --- the loop thread -------------------------------------------------------------------
  void loop() {
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::microseconds(1000);
    const auto resync = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(overrun_resync_s_));
    const int joint_state_every =
        std::max(1, static_cast<int>(1000.0 / joint_state_rate_hz_ + 0.5));
    auto next = Clock::now();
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
      tick(ticks % joint_state_every == 0);
      ++ticks;
    }
  }

  void tick(bool publish_joints) {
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
    simulator_->step();
    const ros::Time stamp = ros::Time::now();

    for (int s = 0; s < plant::kNumSides; ++s) {
      const plant::Side side = static_cast<plant::Side>(s);
      Arm& arm = arms_[s];
      const plant::ArmState& state = simulator_->armState(side);
      {
        boost::shared_ptr<ArmState> msg = arm.state_pool.acquire();
        msg->header.stamp = stamp;
        msg->tick = static_cast<std::uint64_t>(state.tick);
        for (int j = 0; j < kArmDof; ++j) {
          msg->q[j] = state.q[j];
          msg->dq[j] = state.qd[j];
          // Link-side torque without the robot's own gravity compensation (tau_motor minus the
          // command after its limits is what the robot added).
          msg->tau_measured[j] =
              state.tau_measured[j] - (state.tau_motor[j] - state.tau_commanded[j]);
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
      arm.reflexes.store(state.reflex_count, std::memory_order_relaxed);
      arm.mode.store(static_cast<int>(state.mode), std::memory_order_relaxed);
      arm.reflex.store(static_cast<int>(state.reflex_reason), std::memory_order_relaxed);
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
    ticks_done_.fetch_add(1, std::memory_order_relaxed);
  }

  // --- diagnostics (timer thread) --------------------------------------------------------
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
    const std::uint64_t ticks = ticks_done_.load();
    const ros::WallTime now = ros::WallTime::now();
    const double rate_hz =
        last_diag_time_.isZero()
            ? 0.0
            : static_cast<double>(ticks - last_diag_ticks_) / (now - last_diag_time_).toSec();
    last_diag_ticks_ = ticks;
    last_diag_time_ = now;
    bool reflex = false;
    for (int s = 0; s < plant::kNumSides; ++s) {
      const Arm& arm = arms_[s];
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      const auto mode = static_cast<plant::ArmMode>(arm.mode.load());
      reflex = reflex || mode == plant::ArmMode::kReflex;
      status.add(side + " mode", plant::toString(mode));
      status.add(side + " reflex",
                 plant::toString(static_cast<plant::ReflexReason>(arm.reflex.load())));
      status.add(side + " reflex stops", arm.reflexes.load());
      status.add(side + " commands received", arm.commands_received.load());
      status.add(side + " commands refused", arm.refused.load());
      status.add(side + " missed ticks", arm.missed.load());
      status.add(side + " message pool misses", arm.state_pool.misses() + arm.ft_pool.misses() +
                                                    arm.hand_state_pool.misses() +
                                                    arm.glove_state_pool.misses());
      if (arm.hand_state_pub)
        status.add(side + " hand commands refused", arm.hand_commands_refused.load());
    }
    status.add("loop rate [Hz]", rate_hz);
    status.add("ticks", ticks);
    status.add("overruns (resynchronised)", overruns_.load());
    if (reflex) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "an arm is stopped by a reflex");
    } else if (rate_hz < 900.0) {
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "loop below 1 kHz");
    } else {
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
    }
  }

  std::string station_;
  double joint_state_rate_hz_ = 100.0;  // [Hz]
  double overrun_resync_s_ = 0.01;      // [s]
  std::unique_ptr<plant::StationSimulator> simulator_;
  std::array<Arm, plant::kNumSides> arms_;
  std::vector<std::string> joint_names_;
  std::vector<JointSource> joint_sources_;
  ros::Publisher joint_pub_;
  MessagePool<sensor_msgs::JointState> joint_pool_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  ros::Timer diagnostics_timer_;
  std::uint64_t last_diag_ticks_ = 0;
  ros::WallTime last_diag_time_;
  std::atomic<std::uint64_t> ticks_done_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<bool> running_{false};
  std::thread loop_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::StationPlantNodelet, nodelet::Nodelet)
