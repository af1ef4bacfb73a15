#include "avatar_telemanip/system/teleop_system.h"

#include <cmath>
#include <exception>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/nodelets/ft_tare.h"
#include "avatar_telemanip/nodelets/station_description.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/sync_link.h"

namespace avatar_telemanip {
namespace system {

namespace {

constexpr std::int64_t kNsPerTick = 1000000;

/// Gravity [m/s^2] in an arm's F/T sensor frame at the station's current state.
Eigen::Vector3d gravityInSensor(const plant::StationSimulator& station, Side side) {
  const Eigen::Matrix3d r_world_sensor =
      (station.poseWorldBase(side) * station.poseBaseSensor(side)).linear();
  return r_world_sensor.transpose() * Eigen::Vector3d(0.0, 0.0, -station.config().gravity_m_per_s2);
}

control::RobotMode operatorMode(plant::ArmMode mode) {
  switch (mode) {
    case plant::ArmMode::kMoving:
      return control::RobotMode::kMoving;
    case plant::ArmMode::kReflex:
      return control::RobotMode::kReflex;
    case plant::ArmMode::kIdle:
    default:
      return control::RobotMode::kReady;
  }
}

/// The hand sections of a nodelet parameter file: <side>_hand, or an empty node.
YAML::Node handSection(const std::string& path, const std::string& side) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("TeleopSystem: cannot read " + path + ": " + e.what());
  }
  return root[side + "_hand"];
}

void readScalar(const YAML::Node& section,
                const std::string& where,
                const char* key,
                double& value) {
  if (!section[key])
    return;
  try {
    value = section[key].as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error("TeleopSystem: " + where + "/" + key + " is not a number");
  }
}

void readFingers(const YAML::Node& section,
                 const std::string& where,
                 const char* key,
                 std::array<double, control::kGloveFingers>& value) {
  const YAML::Node node = section[key];
  if (!node)
    return;
  if (!node.IsSequence() || node.size() != static_cast<std::size_t>(control::kGloveFingers))
    throw std::runtime_error("TeleopSystem: " + where + "/" + key + " must list " +
                             std::to_string(control::kGloveFingers) + " numbers [A]");
  try {
    for (int f = 0; f < control::kGloveFingers; ++f)
      value[f] = node[f].as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error("TeleopSystem: " + where + "/" + key + " is not a list of numbers");
  }
}

/// The parameters the AvatarHand and OperatorHand nodelets read (same keys, same defaults).
void loadNodeletHandParameters(TeleopSystemConfig& c) {
  const std::string avatar_file = c.source_dir + "/config/nodelets/avatar.yaml";
  const std::string operator_file = c.source_dir + "/config/nodelets/operator.yaml";
  for (int s = 0; s < kNumSides; ++s) {
    const std::string side = plant::toString(static_cast<Side>(s));
    const std::string av = avatar_file + ": " + side + "_hand";
    const YAML::Node a = handSection(avatar_file, side);
    control::AvatarHandParameters& ap = c.avatar_hand[s];
    readScalar(a, av, "comm_timeout_s", ap.comm_timeout_s);
    readScalar(a, av, "max_sample_age_s", ap.max_sample_age_s);
    readScalar(a, av, "future_stamp_tolerance_s", ap.future_stamp_tolerance_s);
    readFingers(a, av, "brake_on_current_a", ap.brake_on_current_a);
    readFingers(a, av, "brake_off_current_a", ap.brake_off_current_a);
    const std::string op = operator_file + ": " + side + "_hand";
    const YAML::Node o = handSection(operator_file, side);
    control::OperatorHandParameters& opp = c.operator_hand[s];
    readScalar(o, op, "brake_timeout_s", opp.timeout_s);
    readScalar(o, op, "brake_max_age_s", opp.max_age_s);
  }
}

/// The avatar arm entries of the station's nodelet configuration (config/nodelets/avatar.yaml,
/// `<side>_arm`) that shape the control law, as the AvatarArm nodelet reads them.
void applyStationArmConfig(const std::string& path,
                           const std::string& side,
                           control::AvatarArmParameters& p) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("TeleopSystem: cannot read '" + path + "': " + e.what());
  }
  const YAML::Node arm = root[side + "_arm"];
  if (!arm)
    return;
  auto read = [&](const char* key, double& value) {
    if (const YAML::Node v = arm[key]) {
      try {
        value = v.as<double>();
      } catch (const YAML::Exception&) {
        throw std::invalid_argument(path + ": " + side + "_arm." + key + " must be a number");
      }
    }
  };
  read("velocity_feedforward", p.velocity_feedforward);
  read("acceleration_feedforward", p.acceleration_feedforward);
  read("max_torque_step_nm", p.max_torque_step_nm);
  read("reflex_wait_s", p.reflex_wait_s);
  read("future_stamp_tolerance_s", p.command.future_stamp_tolerance_s);
  read("max_command_age_s", p.command.max_command_age_s);
}

}  // namespace

void TeleopSystemConfig::validate() const {
  auto check_delay = [](const char* name, int ticks) {
    if (ticks < 0 || ticks > 10000)
      throw std::invalid_argument(std::string("TeleopSystemConfig.") + name + " = " +
                                  std::to_string(ticks) + " outside [0, 10000] ticks");
  };
  check_delay("delay_operator_to_avatar_ticks", delay_operator_to_avatar_ticks);
  check_delay("delay_avatar_to_operator_ticks", delay_avatar_to_operator_ticks);
  for (const auto& cut : link_cuts) {
    if (cut.first < 0 || cut.second <= cut.first)
      throw std::invalid_argument("TeleopSystemConfig.link_cuts: window [" +
                                  std::to_string(cut.first) + ", " + std::to_string(cut.second) +
                                  ") must have 0 <= first < end");
  }
  if (tare_ticks < 1 || tare_ticks > 100000)
    throw std::invalid_argument("TeleopSystemConfig.tare_ticks = " + std::to_string(tare_ticks) +
                                " outside [1, 100000]");
  for (int s = 0; s < kNumSides; ++s) {
    const std::string side = plant::toString(static_cast<Side>(s));
    try {
      avatar_hand[s].validate();
      operator_hand[s].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("TeleopSystemConfig, " + side + " hand: " + e.what());
    }
  }
  if (source_dir.empty() || urdf_dir.empty())
    throw std::invalid_argument("TeleopSystemConfig.source_dir and urdf_dir must be set");
}

// The per-side pieces that are not controllers: links, tares, hand-loop buffers.
struct TeleopSystem::Impl {
  struct Side {
    plant::SyncLink<OperatorToAvatarMessage> to_avatar;
    plant::SyncLink<AvatarToOperatorMessage> to_operator;
    // Operator side.
    std::unique_ptr<nodelets::FtTare> operator_tare;
    control::FtCalibration operator_calibration;
    Eigen::Isometry3d operator_pose_hand_sensor = Eigen::Isometry3d::Identity();
    Vector6d operator_ft_raw = Vector6d::Zero();
    std::uint64_t glove_sequence = 0;
    // Avatar side.
    control::FixedName publisher_id;  // of this side's pose commands
    std::unique_ptr<nodelets::FtTare> avatar_tare;
    bool avatar_calibrated = false;
    std::unique_ptr<plant::ArmModel> avatar_sensor_model;
    int avatar_sensor_index = -1;
    std::uint64_t feedback_sequence = 0;
    std::uint64_t brakes_sequence = 0;
    std::vector<int> sim_channel_of;  // mapping channel -> simulator channel
    Eigen::VectorXd positions_rad;    // hand state, mapping order [rad]
    Eigen::VectorXd currents_a;       // hand state, mapping order [A]
    Eigen::VectorXd sim_targets_rad;  // simulator order [rad]

    Side(int to_avatar_delay, int to_operator_delay)
        : to_avatar(plant::SyncLinkParameters{to_avatar_delay, to_avatar_delay + 64}),
          to_operator(plant::SyncLinkParameters{to_operator_delay, to_operator_delay + 64}) {}
  };
  std::vector<Side> sides;
  bool operator_tared = false;
  bool avatar_tared = false;
  // Stepping on two threads: each station only receives during the tick, and what it sends waits
  // here until both are done (a message sent at tick k arrives at k + delay >= k + 1, so this is
  // the serial order's result).
  bool defer_sends = false;
  std::array<OperatorToAvatarMessage, kNumSides> to_avatar_outbox;
  std::array<AvatarToOperatorMessage, kNumSides> to_operator_outbox;
  std::array<bool, kNumSides> to_avatar_pending{};
  std::array<bool, kNumSides> to_operator_pending{};
  std::int64_t worker_tick = 0;
};

TeleopSystem::TeleopSystem(const TeleopSystemConfig& config, const plant::Scenario* objects_from)
    : config_(config) {
  if (config_.hands_from_nodelet_config && !config_.source_dir.empty())
    loadNodeletHandParameters(config_);
  config_.validate();
  const std::string avatar_path = config_.urdf_dir + "/" + config_.avatar_urdf;
  const std::string operator_path = config_.urdf_dir + "/" + config_.operator_urdf;
  plant::StationSimulatorConfig avatar_config = plant::StationSimulatorConfig::load(
      plant::StationKind::kAvatar, config_.source_dir, avatar_path);
  if (objects_from != nullptr) {
    if (objects_from->objects().empty())
      avatar_config.objects.clear();  // a task without objects: the bare table
    else
      avatar_config.applyScenario(*objects_from);
  }
  avatar_config.addObjects(config_.extra_avatar_objects);
  plant::StationSimulatorConfig operator_config = plant::StationSimulatorConfig::load(
      plant::StationKind::kOperator, config_.source_dir, operator_path);
  for (int s = 0; s < kNumSides; ++s) {
    avatar_config.arm[s].friction_enabled = config_.avatar_friction;
    operator_config.arm[s].friction_enabled = config_.operator_friction;
  }
  if (config_.avatar_integrator)
    avatar_config.integrator = *config_.avatar_integrator;
  if (config_.operator_human)
    operator_config.human = *config_.operator_human;
  avatar_ = std::make_unique<plant::StationSimulator>(avatar_config);
  operator_ = std::make_unique<plant::StationSimulator>(operator_config);

  const std::string& avatar_xml = avatar_config.urdf_xml;
  const std::string& operator_xml = operator_config.urdf_xml;
  impl_ = std::make_unique<Impl>();
  for (int s = 0; s < kNumSides; ++s) {
    impl_->sides.emplace_back(config_.delay_operator_to_avatar_ticks,
                              config_.delay_avatar_to_operator_ticks);
  }
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    const std::string name = plant::toString(side);
    const std::string av = "avatar/" + name + "/";
    const std::string op = "operator/" + name + "/";
    Impl::Side& p = impl_->sides[s];
    p.publisher_id = control::FixedName("/operator/" + name + "/operator_arm");

    // Avatar arm, as the AvatarArm nodelet builds it.
    plant::ArmModel avatar_model(avatar_xml, av + "link0", av + "hand");
    control::AvatarArmParameters ap = config_.avatar_arm;
    if (config_.use_station_config)
      applyStationArmConfig(config_.source_dir + "/config/nodelets/avatar.yaml", name, ap);
    if (config_.avatar_velocity_feedforward)
      ap.velocity_feedforward = *config_.avatar_velocity_feedforward;
    if (config_.avatar_acceleration_feedforward)
      ap.acceleration_feedforward = *config_.avatar_acceleration_feedforward;
    // The configured maximum age is the margin over the network; the simulated link's own
    // delay comes on top (a link slower than the age limit would deliver only stale commands).
    ap.command.max_command_age_s += config_.delay_operator_to_avatar_ticks * kControlPeriodS;
    ap.pose_torso_base =
        nodelets::poseTorsoBase(avatar_xml, avatar_model, "avatar/torso", av + "hand");
    ap.pose_hand_sensor = nodelets::poseTipLink(avatar_model, av + "ft_sensor");
    ap.nullspace_posture_rad = avatar_config.home_q[s];
    const nodelets::MountedLoad avatar_load = nodelets::mountedLoad(avatar_xml, av + "ft_sensor");
    p.avatar_tare = std::make_unique<nodelets::FtTare>(config_.tare_ticks / 2, avatar_load.mass_kg,
                                                       avatar_load.com_in_sensor_m);
    p.avatar_sensor_index = avatar_model.linkIndex(av + "ft_sensor");
    p.avatar_sensor_model = avatar_model.clone();
    avatar_arm_[s] = std::make_unique<control::AvatarArmController>(avatar_model, ap);

    // Operator arm, as the OperatorArm nodelet builds it.
    plant::ArmModel operator_model(operator_xml, op + "link0", op + "hand");
    const Eigen::Isometry3d pose_torso_operator_base =
        nodelets::poseTorsoBase(operator_xml, operator_model, "operator/torso", op + "hand");
    const Eigen::Isometry3d pose_torso_avatar_base =
        nodelets::poseTorsoBase(avatar_xml, avatar_model, "avatar/torso", av + "hand");
    p.operator_pose_hand_sensor = nodelets::poseTipLink(operator_model, op + "ft_sensor");
    control::OperatorArmControllerParams opp = config_.operator_arm;
    opp.null_space_q_rad = operator_config.home_q[s];
    const nodelets::MountedLoad operator_load =
        nodelets::mountedLoad(operator_xml, op + "ft_sensor");
    p.operator_tare = std::make_unique<nodelets::FtTare>(
        config_.tare_ticks / 2, operator_load.mass_kg, operator_load.com_in_sensor_m);
    operator_arm_[s] = std::make_unique<control::OperatorArmController>(
        operator_model, pose_torso_operator_base, avatar_model, pose_torso_avatar_base,
        avatar_config.home_q[s], opp);
    operator_arm_[s]->setForceFeedbackEnabled(config_.force_feedback);

    // Hands, as the AvatarHand and OperatorHand nodelets build them; the mapping of the hand on
    // that side is matched to the simulator's channels by name.
    const std::string& hand = avatar_config.end_effector[s];
    if (hand != "svh" && hand != "sih")
      throw std::invalid_argument("TeleopSystem: avatar " + name + " end-effector '" + hand +
                                  "' has no glove mapping (svh or sih)");
    avatar_hand_[s] = std::make_unique<control::AvatarHandController>(
        hand == "svh" ? control::HandMapping::defaultSvh() : control::HandMapping::defaultSih(),
        config_.avatar_hand[s]);
    operator_hand_[s] = std::make_unique<control::OperatorHandController>(config_.operator_hand[s]);
    const control::HandMapping& mapping = avatar_hand_[s]->mapping();
    const std::vector<std::string>& sim_channels = avatar_->fingerChannelNames(side);
    if (static_cast<int>(sim_channels.size()) != mapping.channels())
      throw std::runtime_error("TeleopSystem: the simulated " + hand + " has " +
                               std::to_string(sim_channels.size()) + " channels, the mapping " +
                               std::to_string(mapping.channels()));
    p.sim_channel_of.assign(mapping.channels(), -1);
    for (int c = 0; c < mapping.channels(); ++c) {
      for (std::size_t k = 0; k < sim_channels.size(); ++k)
        if (sim_channels[k] == mapping.channel(c).name)
          p.sim_channel_of[c] = static_cast<int>(k);
      if (p.sim_channel_of[c] < 0)
        throw std::runtime_error("TeleopSystem: the simulated " + hand + " has no channel '" +
                                 mapping.channel(c).name + "'");
    }
    p.positions_rad = Eigen::VectorXd::Zero(mapping.channels());
    p.currents_a = Eigen::VectorXd::Zero(mapping.channels());
    p.sim_targets_rad = Eigen::VectorXd::Zero(mapping.channels());
  }
  if (config_.parallel_stations && config_.delay_operator_to_avatar_ticks >= 1 &&
      config_.delay_avatar_to_operator_ticks >= 1) {
    worker_ = std::make_unique<StepWorker>([this] {
      stepAvatar(impl_->worker_tick);
      avatar_->step();
    });
  }
}

TeleopSystem::~TeleopSystem() {
  worker_.reset();  // before the stations it steps
}

void TeleopSystem::setScenario(const plant::Scenario* scenario, double start_time_s) {
  operator_->setScenario(scenario, start_time_s);
}

std::int64_t TeleopSystem::tick() const {
  return avatar_->tick();
}

double TeleopSystem::timeS() const {
  return avatar_->timeS();
}

bool TeleopSystem::linkCut(std::int64_t tick) const {
  for (const auto& cut : config_.link_cuts)
    if (tick >= cut.first && tick < cut.second)
      return true;
  return false;
}

void TeleopSystem::step() {
  if (!worker_) {
    stepControllers();
    stepPlants();
    return;
  }
  Impl& im = *impl_;
  const std::int64_t now = avatar_->tick();
  im.defer_sends = true;
  im.worker_tick = now;
  worker_->run();  // the avatar station: controllers, then its plant
  std::exception_ptr error;
  try {
    stepOperator(now);
    operator_->step();
  } catch (...) {
    error = std::current_exception();
  }
  try {
    worker_->wait();
  } catch (...) {
    if (!error)
      error = std::current_exception();
  }
  im.defer_sends = false;
  if (error)
    std::rethrow_exception(error);
  for (int s = 0; s < kNumSides; ++s) {
    Impl::Side& p = im.sides[s];
    if (im.to_avatar_pending[s])
      p.to_avatar.send(now, im.to_avatar_outbox[s]);
    if (im.to_operator_pending[s])
      p.to_operator.send(now, im.to_operator_outbox[s]);
    im.to_avatar_pending[s] = false;
    im.to_operator_pending[s] = false;
  }
  running_ = im.operator_tared && im.avatar_tared;
}

bool TeleopSystem::parallel() const {
  return worker_ != nullptr;
}

void TeleopSystem::sendToAvatar(int side, std::int64_t tick, const OperatorToAvatarMessage& m) {
  Impl& im = *impl_;
  if (im.defer_sends) {
    im.to_avatar_outbox[side] = m;
    im.to_avatar_pending[side] = true;
  } else {
    im.sides[side].to_avatar.send(tick, m);
  }
}

void TeleopSystem::sendToOperator(int side, std::int64_t tick, const AvatarToOperatorMessage& m) {
  Impl& im = *impl_;
  if (im.defer_sends) {
    im.to_operator_outbox[side] = m;
    im.to_operator_pending[side] = true;
  } else {
    im.sides[side].to_operator.send(tick, m);
  }
}

void TeleopSystem::stepControllers() {
  const std::int64_t now = avatar_->tick();
  stepOperator(now);
  stepAvatar(now);
  running_ = impl_->operator_tared && impl_->avatar_tared;
}

void TeleopSystem::stepPlants() {
  avatar_->step();
  operator_->step();
}

void TeleopSystem::stepOperator(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
  bool all_tared = true;
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    Impl::Side& p = impl_->sides[s];
    SideRecord& rec = record_[s];
    rec.pose_sent = false;

    // What the avatar sent, as far as it has arrived; the glove applies the newest brakes (stale
    // or missing ones release every brake).
    AvatarToOperatorMessage in;
    while (p.to_operator.receive(tick, &in)) {
      if (in.feedback_valid)
        operator_arm_[s]->submitFeedback(in.feedback);
      operator_hand_[s]->submitBrakes(in.brakes);
    }
    const std::array<bool, control::kGloveFingers>& glove_brakes =
        operator_hand_[s]->update(now_ns);
    operator_->setGloveBrakes(side, glove_brakes);
    rec.brakes_operator = glove_brakes;

    // The glove streams to the avatar from the first tick (the OperatorHand nodelet forwards it
    // whatever the arm does); the pose command joins once the arm runs.
    OperatorToAvatarMessage msg;
    control::VrController* vr = vr_[s];
    if (vr) {
      vr->update(kControlPeriodS);
      msg.glove.assign(vr->gloveRad().data(), static_cast<std::size_t>(vr->gloveRad().size()));
    } else {
      const plant::GloveReadings& glove = operator_->gloveReadings(side);
      msg.glove.assign(glove.data(), static_cast<std::size_t>(glove.size()));
    }
    msg.glove.stamp_ns = now_ns;
    msg.glove.sequence = ++p.glove_sequence;

    if (operator_->ftSampleReady(side)) {
      p.operator_ft_raw = operator_->ftSample(side);
    }
    const Eigen::Vector3d gravity_in_sensor = gravityInSensor(*operator_, side);

    if (!impl_->operator_tared) {
      // Start-up tare while the arm stands braked (no command yet).
      if (!p.operator_tare->done() && operator_->ftSampleReady(side) &&
          p.operator_tare->add(p.operator_ft_raw, gravity_in_sensor)) {
        p.operator_calibration = control::FtCalibration(p.operator_tare->result());
      }
      if (!p.operator_tare->done())
        all_tared = false;
      if (!linkCut(tick))
        sendToAvatar(s, tick, msg);
      continue;
    }

    const plant::ArmState& arm = operator_->armState(side);
    control::OperatorRobotState state;
    state.stamp_ns = now_ns;
    state.q_rad = arm.q;
    state.qd_rad_per_s = arm.qd;
    state.mode = operatorMode(arm.mode);
    Vector6d wrench_in_sensor;
    if (p.operator_calibration.correct(p.operator_ft_raw, gravity_in_sensor, wrench_in_sensor))
      state.ft_wrench_in_hand =
          control::wrenchAtFrame(p.operator_pose_hand_sensor, wrench_in_sensor);
    rec.operator_wrench_in_hand = state.ft_wrench_in_hand;

    const control::OperatorArmOutput& out = operator_arm_[s]->update(state);
    if (out.request_recover)
      operator_->arm(side).recover();
    operator_->arm(side).setTorqueCommand(out.tau_nm);

    msg.pose_valid = out.pose_command_valid;
    if (out.pose_command_valid) {
      msg.pose = out.pose_command;
      msg.pose.publisher_id = p.publisher_id;
      msg.pose.publisher_count = 1;
      rec.pose_sent = true;
      rec.pose_sent_command = msg.pose;
    }
    if (vr) {
      // Mode 3: the controller's pose replaces the arm's (same frame, stamp and stream).
      msg.pose_valid = true;
      msg.pose.position_torso_hand_m = vr->positionTorsoHandM();
      msg.pose.orientation_torso_hand = vr->orientationTorsoHand();
      msg.pose.frame_id = control::FixedName(config_.operator_arm.pose_frame_id);
      msg.pose.stamp_ns = now_ns;
      msg.pose.sequence = msg.glove.sequence;
      msg.pose.publisher_id = p.publisher_id;
      msg.pose.publisher_count = 1;
      rec.pose_sent = true;
      rec.pose_sent_command = msg.pose;
    }
    if (!linkCut(tick))
      sendToAvatar(s, tick, msg);
  }
  if (!impl_->operator_tared && all_tared)
    impl_->operator_tared = true;
}

void TeleopSystem::stepAvatar(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
  bool all_tared = true;
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    Impl::Side& p = impl_->sides[s];
    SideRecord& rec = record_[s];
    control::AvatarHandController& hand = *avatar_hand_[s];

    // What the operator sent, as far as it has arrived (the hand takes the newest glove sample,
    // as the nodelet's hand-over does).
    OperatorToAvatarMessage in;
    while (p.to_avatar.receive(tick, &in)) {
      if (in.pose_valid)
        avatar_arm_[s]->submitCommand(in.pose);
      hand.submitGlove(in.glove);
    }
    if (avatar_->ftSampleReady(side)) {
      control::ForceTorqueSample sample;
      sample.stamp_ns = now_ns;
      sample.wrench_in_sensor = avatar_->ftSample(side);
      if (impl_->avatar_tared) {
        avatar_arm_[s]->submitForceTorque(sample);
      } else {
        const Eigen::Vector3d gravity_in_sensor = gravityInSensor(*avatar_, side);
        if (!p.avatar_calibrated &&
            p.avatar_tare->add(sample.wrench_in_sensor, gravity_in_sensor)) {
          avatar_arm_[s]->setForceTorqueCalibration(p.avatar_tare->result());
          p.avatar_calibrated = true;
        }
      }
    }

    // Hand: the controller answers the hand state (after the last step) with the targets and
    // the brakes. It holds where the hand is, brakes released, until a valid glove sample comes
    // and whenever none fresh came for comm_timeout_s.
    const std::vector<plant::FingerChannelState>& channels = avatar_->fingerChannels(side);
    const int n = hand.channels();
    for (int c = 0; c < n; ++c) {
      const plant::FingerChannelState& ch = channels[p.sim_channel_of[c]];
      p.positions_rad[c] = ch.position_rad;
      p.currents_a[c] = ch.current_a;
    }
    const Eigen::VectorXd& targets_rad = hand.update(now_ns, p.positions_rad, p.currents_a);
    for (int c = 0; c < n; ++c)
      p.sim_targets_rad[p.sim_channel_of[c]] = targets_rad[c];
    avatar_->setFingerTargets(side, p.sim_targets_rad);
    rec.hand_holding = hand.state() != control::AvatarHandState::kFollowing;
    rec.brakes_avatar = hand.brakes();
    // The brakes answer every hand state (the AvatarHand nodelet's FingerBrakes); the arm's
    // feedback joins once the arm runs.
    AvatarToOperatorMessage reply;
    reply.brakes.stamp_ns = now_ns;
    reply.brakes.brake = rec.brakes_avatar;
    reply.brakes_sequence = ++p.brakes_sequence;

    if (!impl_->avatar_tared) {
      if (!p.avatar_tare->done())
        all_tared = false;
      if (!linkCut(tick))
        sendToOperator(s, tick, reply);
      continue;
    }

    const plant::ArmState& arm = avatar_->armState(side);
    control::AvatarArmRobotState state;
    state.stamp_ns = now_ns;
    state.q_rad = arm.q;
    state.qd_rad_per_s = arm.qd;
    // The robot contract's measured torque excludes gravity (as the plant nodelet reports it).
    state.tau_measured_nm = arm.tau_measured - (arm.tau_motor - arm.tau_commanded);
    state.external_wrench_in_hand = arm.wrench_external_in_hand;
    state.mode = arm.mode;
    state.reflex = arm.reflex_reason;
    const control::AvatarArmOutput& out = avatar_arm_[s]->update(state);
    if (out.request_recover)
      avatar_->arm(side).recover();
    avatar_->arm(side).setTorqueCommand(out.tau_nm);

    const control::AvatarArmFeedback& f = avatar_arm_[s]->feedback();
    rec.avatar_running = true;
    rec.avatar_hand_in_torso_m = f.hand_position_in_torso_m;
    rec.avatar_hand_orientation_in_torso = f.hand_orientation_in_torso;
    reply.feedback_valid = true;
    control::AvatarFeedback& fb = reply.feedback;
    fb.frame_id = control::FixedName("hand");
    fb.joint_count = kArmDof;
    fb.sequence = ++p.feedback_sequence;
    fb.stamp_ns = f.stamp_ns;
    fb.last_command_stamp_ns = f.last_command_stamp_ns;
    fb.sensor_wrench_in_hand = f.sensor_wrench_in_hand;
    fb.panda_wrench_in_hand = f.external_wrench_in_hand;
    fb.q_rad = f.q_rad;
    fb.state = f.state;
    if (!linkCut(tick))
      sendToOperator(s, tick, reply);
  }
  if (!impl_->avatar_tared && all_tared)
    impl_->avatar_tared = true;
}

}  // namespace system
}  // namespace avatar_telemanip
