// avatar_telemanip/StationPlant: one simulated station (plant::StationSimulator) behind the robot
// contract, in real time (paced by the wall clock, for people watching in rviz) or synchronized
// over /clock (deterministic and faster than real time, for tests and evaluation). This file:
// the parameters, the topics, onInit, the input callbacks and diagnostics; station_plant.h says
// where the rest lives and how the threads share the work.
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
// <side>/recover (std_srvs/Trigger); as a Franka's FCI takes one controlling client, the first
// publisher of an arm's arm_command (and of its hand_command) is that arm's client: another
// one's commands and recover calls are refused, counted and named in diagnostics, however long
// the client has been silent, until ~hand_over (std_srvs/Trigger) hands every command stream
// (synchronized: and every link stream) to its next publisher; joint_states (arm and finger joints, mimic joints included).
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
// hand_pose_command, glove_state), each stream from its one source (the first publisher seen;
// another is refused, counted and named in diagnostics) until ~hand_over.
#include "station_plant.h"

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <ros/package.h>
#include <pluginlib/class_list_macros.hpp>

#include "avatar_telemanip/nodelets/params.h"

namespace avatar_telemanip {
namespace nodelets {

namespace {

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

StationPlantNodelet::~StationPlantNodelet() {
  running_.store(false);
  if (loop_.joinable())
    loop_.join();
  Arm& l = arms_[0];
  Arm& r = arms_[1];
  inputs_.shutdown({&l.command_sub, &l.hand_command_sub, &l.glove_brakes_sub, &r.command_sub,
                    &r.hand_command_sub, &r.glove_brakes_sub});
  publishing_.stop();
}

void StationPlantNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  configureOrFail(getName(), "StationPlant", [&] { configure(nh, pnh); });
  preallocate(pnh);
  advertise(nh, pnh);
  joint_state_every_ = std::max(1, static_cast<int>(1000.0 / joint_state_rate_hz_ + 0.5));
  objects_every_ = std::max(1, static_cast<int>(1000.0 / objects_rate_hz_ + 0.5));
  if (sync_) {
    setUpSync(nh);
  } else {
    publishing_.start(threads_, ThreadRole::kPublisher, "StationPlant");
    inputs_.start(threads_, ThreadRole::kInputs, "StationPlant");
    threads_.raiseTransportThread("StationPlant");
    running_.store(true);
    loop_ = std::thread(&StationPlantNodelet::loop, this);
  }
  NODELET_INFO("StationPlant: %s station %s, %zu joint states, %d objects%s%s", station_.c_str(),
               sync_ ? "synchronized over /clock" : "in real time", joint_map_->names().size(),
               simulator_->objectCount(), scenario_ ? ", scenario " : "",
               scenario_ ? scenario_->name().c_str() : "");
}

void StationPlantNodelet::configure(const ros::NodeHandle& nh, const ros::NodeHandle& pnh) {
  station_ = readRequired<std::string>(pnh, "station");
  if (station_ != "avatar" && station_ != "operator") {
    throw ParameterError("parameter '" + qualified(pnh, "station") + "' = '" + station_ +
                         "' must be avatar or operator");
  }
  readOptional(pnh, "sync", sync_);
  threads_.read(nh, {ThreadRole::kLoop, ThreadRole::kInputs, ThreadRole::kPublisher,
                     ThreadRole::kTransport});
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
  joint_map_ = std::make_unique<station::JointStateMap>(
      urdf_xml, station_, station::JointStateMap::handsOf(*simulator_));
  for (std::size_t i = 0; i < joint_map_->sources().size(); ++i) {
    if (joint_map_->sources()[i].kind == station::JointSource::Kind::kFixedZero) {
      NODELET_WARN("StationPlant: joint %s has no simulated source; published at 0",
                   joint_map_->names()[i].c_str());
    }
  }
}

/// config/scenarios/<name>.yaml; a name that is not a file or a file with a bad field stops
/// the nodelet with a message naming the parameter (and the field).
plant::Scenario StationPlantNodelet::loadScenario(const ros::NodeHandle& pnh,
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

void StationPlantNodelet::preallocate(ros::NodeHandle& pnh) {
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
    arm.glove_brakes = std::make_unique<control::RealtimeBuffer<Brakes>>();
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
  const std::vector<std::string>& joint_names = joint_map_->names();
  sensor_msgs::JointState joints_prototype;
  joints_prototype.name = joint_names;
  joints_prototype.position.assign(joint_names.size(), 0.0);
  joints_prototype.velocity.assign(joint_names.size(), 0.0);
  joints_prototype_ = joints_prototype;
  std::vector<std::string> object_names;
  for (int i = 0; i < simulator_->objectCount(); ++i)
    object_names.push_back(simulator_->objectName(i));
  if (!object_names.empty()) {
    geometry_msgs::PoseArray objects_prototype;
    objects_prototype.header.frame_id = station_ + "/world";
    objects_prototype.poses.resize(object_names.size());
    objects_prototype_ = objects_prototype;
  }
  pnh.setParam("object_names", object_names);
}

void StationPlantNodelet::advertise(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  // Real time: the command subscriptions on the input thread's queue.
  ros::NodeHandle input_nh = inputs_.handle(nh, sync_);
  for (int s = 0; s < plant::kNumSides; ++s) {
    const std::string side = plant::toString(static_cast<plant::Side>(s));
    Arm& arm = arms_[s];
    // Synchronized: a recorder over TCP may lag a few hundred ticks behind a fast run.
    arm.state_pub = nh.advertise<ArmState>(side + "/arm_state", sync_ ? 2000 : 10);
    arm.ft_pub = nh.advertise<geometry_msgs::WrenchStamped>(side + "/ft_raw", 10);
    const boost::function<void(const ros::MessageEvent<const ArmCommand>&)> on_command =
        boost::bind(&StationPlantNodelet::onCommand, this, s, boost::placeholders::_1);
    arm.command_sub = input_nh.subscribe<ArmCommand>(side + "/arm_command", 10, on_command,
                                                     ros::VoidConstPtr(),
                                                     ros::TransportHints().tcpNoDelay());
    const plant::Side ps = static_cast<plant::Side>(s);
    if (!simulator_->fingerChannelNames(ps).empty()) {
      arm.hand_state_pub = nh.advertise<HandState>(side + "/hand_state", 10);
      const boost::function<void(const ros::MessageEvent<const HandCommand>&)> on_hand_command =
          boost::bind(&StationPlantNodelet::onHandCommand, this, s, boost::placeholders::_1);
      arm.hand_command_sub = input_nh.subscribe<HandCommand>(
          side + "/hand_command", 10, on_hand_command, ros::VoidConstPtr(),
          ros::TransportHints().tcpNoDelay());
    }
    if (station_ == "operator") {
      arm.glove_state_pub = nh.advertise<GloveState>(side + "/glove_state", 10);
      arm.glove_brakes_sub = input_nh.subscribe<FingerBrakes>(
          side + "/glove_brakes", 10,
          boost::bind(&StationPlantNodelet::onGloveBrakes, this, s, boost::placeholders::_1),
          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    }
    arm.recover_srv = nh.advertiseService<
        ros::ServiceEvent<std_srvs::Trigger::Request, std_srvs::Trigger::Response>>(
        side + "/recover",
        boost::bind(&StationPlantNodelet::onRecover, this, s, boost::placeholders::_1));
  }
  joint_pub_.init(nh.advertise<sensor_msgs::JointState>("joint_states", 10), 8, joints_prototype_,
                  publishing_, sync_);
  has_objects_ = simulator_->objectCount() > 0;
  if (has_objects_) {
    objects_pub_.init(nh.advertise<geometry_msgs::PoseArray>("objects", 10), 8, objects_prototype_,
                      publishing_, sync_);
  }

  hand_over_srv_ = pnh.advertiseService("hand_over", &StationPlantNodelet::onHandOver, this);

  bool fault_injection = false;
  readOptional(pnh, "fault_injection", fault_injection);
  if (fault_injection) {
    // For the tests of what follows a simulator failure; off unless asked for.
    inject_failure_srv_ =
        pnh.advertiseService("inject_step_failure", &StationPlantNodelet::onInjectStepFailure, this);
    inject_stall_srv_ =
        pnh.advertiseService("inject_stall", &StationPlantNodelet::onInjectStall, this);
  }

  // Wall clock in the synchronized mode: a stalled run still reports.
  diagnostics_.start(nh, getName(), station_ + "_plant", "plant",
                     [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(s); },
                     {sync_ ? nullptr : &publishing_, sync_});
}

bool StationPlantNodelet::onHandOver(std_srvs::Trigger::Request&,
                                     std_srvs::Trigger::Response& res) {
  for (Arm& arm : arms_) {
    arm.command_source.handOver();
    arm.hand_command_source.handOver();
  }
  for (SyncSide& ss : sync_sides_) {
    ss.source_a.handOver();
    ss.source_b.handOver();
  }
  res.success = true;
  res.message = "the next publisher of each command stream" +
                std::string(sync_ ? " and each link stream" : "") + " is its source";
  NODELET_WARN("StationPlant: %s handed over by a hand_over call",
               sync_ ? "command and link streams" : "command streams");
  return true;
}

// --- the inputs ------------------------------------------------------------------------------
void StationPlantNodelet::onCommand(int side, const ros::MessageEvent<const ArmCommand>& event) {
  if (!arms_[side].command_source.admit(event.getPublisherName()))
    return;  // not the robot's controlling client
  const ArmCommand::ConstPtr& msg = event.getConstMessage();
  TorqueCommand command;
  command.size = static_cast<int>(msg->tau.size() > static_cast<std::size_t>(kMaxCommandSize)
                                      ? kMaxCommandSize
                                      : msg->tau.size());
  for (int i = 0; i < command.size; ++i)
    command.tau_nm[i] = msg->tau[i];
  arms_[side].commands_received.fetch_add(1, std::memory_order_relaxed);
  if (sync_) {
    sync_answers_[side].command = command;
    syncAnswered(side, station::SyncInput::kArmCommand, static_cast<std::int64_t>(msg->tick));
    return;
  }
  arms_[side].commands->write(command);
}

void StationPlantNodelet::onHandCommand(int side,
                                        const ros::MessageEvent<const HandCommand>& event) {
  if (!arms_[side].hand_command_source.admit(event.getPublisherName()))
    return;  // not the hand's controlling client
  const HandCommand::ConstPtr& msg = event.getConstMessage();
  FingerCommand command;
  // A longer command is refused as wrong-size by the simulator: keep one value too many.
  command.size = static_cast<int>(std::min<std::size_t>(msg->target_rad.size(), kMaxCommandSize));
  for (int i = 0; i < command.size; ++i)
    command.target_rad[i] = msg->target_rad[i];
  if (sync_) {
    sync_answers_[side].fingers = command;
    syncAnswered(side, station::SyncInput::kFingerCommand, tickOfStamp(msg->header.stamp));
    return;
  }
  arms_[side].finger_commands->write(command);
}

void StationPlantNodelet::onGloveBrakes(int side, const FingerBrakes::ConstPtr& msg) {
  Brakes brakes{};
  for (int f = 0; f < plant::kNumFingers; ++f)
    brakes[f] = msg->brake[f];
  if (sync_) {
    sync_answers_[side].brakes = brakes;
    syncAnswered(side, station::SyncInput::kGloveBrakes, tickOfStamp(msg->header.stamp));
    return;
  }
  arms_[side].glove_brakes->write(brakes);
}

bool StationPlantNodelet::onRecover(
    int side, ros::ServiceEvent<std_srvs::Trigger::Request, std_srvs::Trigger::Response>& event) {
  std_srvs::Trigger::Response& res = event.getResponse();
  Arm& arm = arms_[side];
  const std::string client = arm.command_source.source();
  if (!client.empty() && event.getCallerName() != client) {
    // Only the controlling client recovers the robot it commands.
    arm.recover_refused.fetch_add(1, std::memory_order_relaxed);
    res.success = false;
    res.message = "refused: " + event.getCallerName() + " is not the arm's controlling client (" +
                  client + ")";
    return true;
  }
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

void StationPlantNodelet::applyTorqueCommand(int side, const TorqueCommand& command) {
  simulator_->arm(static_cast<plant::Side>(side))
      .setTorqueCommand(Eigen::Map<const Eigen::VectorXd>(command.tau_nm.data(), command.size));
}

void StationPlantNodelet::applyFingerCommand(int side, const FingerCommand& command) {
  Arm& arm = arms_[side];
  const bool ok = command.size == arm.finger_targets.size() &&
                  simulator_->setFingerTargets(
                      static_cast<plant::Side>(side),
                      Eigen::Map<const Eigen::VectorXd>(command.target_rad.data(), command.size));
  if (!ok)
    arm.hand_commands_refused.fetch_add(1, std::memory_order_relaxed);
}

// --- diagnostics (timer thread) --------------------------------------------------------------
bool StationPlantNodelet::onInjectStepFailure(std_srvs::Trigger::Request&,
                                              std_srvs::Trigger::Response& res) {
  inject_step_failure_.store(true);
  res.success = true;
  res.message = "the next simulator step throws";
  return true;
}

bool StationPlantNodelet::onInjectStall(std_srvs::Trigger::Request&,
                                        std_srvs::Trigger::Response& res) {
  inject_stall_.store(true);
  res.success = true;
  res.message = "the loop sleeps " + std::to_string(kInjectedStallMs) + " ms before its next tick";
  return true;
}

void StationPlantNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const bool failed = step_failed_.load(std::memory_order_acquire);
  if (failed && !step_failure_logged_) {
    NODELET_ERROR("StationPlant: the simulator failed, the plant has stopped (no more states; "
                  "the arms' controllers hold): %s",
                  step_failure_what_.data());
    step_failure_logged_ = true;
  }
  status.add("simulator failed", failed);
  if (failed)
    status.add("simulator failure", step_failure_what_.data());
  const std::uint64_t ticks = ticks_done_.load();
  const double rate_hz = loop_rate_.update(ticks, ros::WallTime::now().toSec());
  bool reflex = false;
  std::uint64_t intruders = 0;
  std::string last_intruder;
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
      const auto reason = static_cast<plant::ReflexReason>(arm.last_reflex.load());
      const int index = arm.last_reflex_joint.load();
      if (index >= 0)
        NODELET_WARN("StationPlant: %s arm stopped by a reflex: %s (%s %d: %.4g, limit %.4g; "
                     "%llu reflex stops so far)",
                     side.c_str(), plant::toString(reason),
                     reason == plant::ReflexReason::kCartesianForce ||
                             reason == plant::ReflexReason::kCartesianTorque
                         ? "axis"
                         : "joint index",
                     index, arm.last_reflex_value.load(), arm.last_reflex_limit.load(),
                     static_cast<unsigned long long>(reflexes));
      else
        NODELET_WARN("StationPlant: %s arm stopped by a reflex: %s (%llu reflex stops so far)",
                     side.c_str(), plant::toString(reason),
                     static_cast<unsigned long long>(reflexes));
      arm.reflexes_reported = reflexes;
    }
    status.add(side + " commands received", arm.commands_received.load());
    const std::uint64_t refused_client =
        arm.command_source.refused() + arm.hand_command_source.refused();
    status.add(side + " controlling client", arm.command_source.source());
    status.add(side + " commands refused (not the controlling client)", refused_client);
    status.add(side + " recover calls refused (not the controlling client)",
               arm.recover_refused.load());
    intruders += refused_client;
    if (refused_client > 0) {
      last_intruder = arm.command_source.refused() > 0 ? arm.command_source.lastRefused()
                                                       : arm.hand_command_source.lastRefused();
      status.add(side + " last refused client", last_intruder);
    }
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
    threads_.report(status);
    status.add("joint states dropped (publishing thread behind)",
               joint_pub_.dropped() + objects_pub_.dropped());
    status.add("ticks too soon to answer (misses excused)", late_ticks_.load());
    station::addWindow(status, "loop period error", period_error_.takeWindow());
    station::addWindow(status, "loop wake-up lateness", wake_lateness_.takeWindow());
    station::addWindow(status, "loop tick cost", tick_cost_.takeWindow());
  }
  const station::SyncGate::Counters& stalls = gate_.counters();
  if (sync_) {
    status.add("sync: tick", gate_.pendingTick());
    status.add("sync: real-time factor", rate_hz / 1000.0);
    status.add("sync: missed ticks (stalled inputs)", stalls.missed_ticks);
    for (int s = 0; s < plant::kNumSides; ++s) {
      const std::string side = plant::toString(static_cast<plant::Side>(s));
      status.add("sync: stalled by the " + side + " arm controller", stalls.stalled_arm[s]);
      status.add("sync: stalled by the " + side + " hand", stalls.stalled_hand[s]);
    }
    status.add("sync: stalled by the remote station", stalls.stalled_remote);
    status.add("sync: link delay [ticks]", sync_parameters_.link_delay_ticks);
    const double n = static_cast<double>(std::max<std::int64_t>(1, gate_.pendingTick()));
    const station::SyncGate::WallTimes& wall = gate_.wallTimes();
    status.add("sync: wall time per tick, step and publish [ms]", 1000.0 * wall.step_s / n);
    status.add("sync: wall time per tick, controllers answering [ms]", 1000.0 * wall.answer_s / n);
    status.add("sync: wall time per tick, waiting for inputs [ms]", 1000.0 * wall.wait_s / n);
    status.add("sync: remote frames received", frames_received_.load());
    status.add("sync: remote frames late", late_frames_.load());
    status.add("sync: remote messages dropped", messages_dropped_.load());
    diagnoseSyncSources(status);
  }
  const bool new_stalls = stalls.missed_ticks > last_diag_stalled_;
  last_diag_stalled_ = stalls.missed_ticks;
  const bool intruded = intruders > commands_refused_reported_;
  if (intruded) {
    NODELET_WARN("StationPlant: refused %llu commands from %s, which is not the arm's controlling "
                 "client (call ~hand_over to hand the command streams over)",
                 static_cast<unsigned long long>(intruders - commands_refused_reported_),
                 last_intruder.c_str());
  }
  commands_refused_reported_ = intruders;
  if (failed) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   std::string("simulator failed, plant stopped: ") + step_failure_what_.data());
  } else if (reflex) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "an arm is stopped by a reflex");
  } else if (intruded) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "commands from a client that does not control the robot refused");
  } else if (sync_ && new_stalls) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "synchronized: ticks proceeded without every input");
  } else if (sync_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "synchronized");
  } else if (rate_hz < 900.0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "loop below 1 kHz");
  } else if (threads_.refused()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "real-time scheduling not in effect (see the scheduling problem)");
  } else {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "running");
  }
}

}  // namespace nodelets
}  // namespace avatar_telemanip

PLUGINLIB_EXPORT_CLASS(avatar_telemanip::nodelets::StationPlantNodelet, nodelet::Nodelet)
