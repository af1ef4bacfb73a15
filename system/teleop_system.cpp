#include "avatar_telemanip/system/teleop_system.h"

#include <cmath>
#include <stdexcept>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/nodelets/ft_tare.h"
#include "avatar_telemanip/nodelets/station_description.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/sync_link.h"

namespace avatar_telemanip {
namespace system {

namespace {

constexpr std::int64_t kNsPerTick = 1000000;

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

/// Carries a wrench at the sensor origin (sensor axes) to the hand frame origin (hand axes).
Vector6d sensorToHand(const Eigen::Isometry3d& pose_hand_sensor, const Vector6d& w_sensor) {
  const Eigen::Matrix3d& r = pose_hand_sensor.linear();
  Vector6d w;
  w.head<3>() = r * w_sensor.head<3>();
  w.tail<3>() = r * w_sensor.tail<3>() + pose_hand_sensor.translation().cross(w.head<3>());
  return w;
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
  if (!(brake_off_current_a >= 0.0) || !(brake_on_current_a > brake_off_current_a) ||
      !std::isfinite(brake_on_current_a))
    throw std::invalid_argument(
        "TeleopSystemConfig.brake_on_current_a / brake_off_current_a: need 0 <= off < on, finite");
  if (!(hand_timeout_s > 0.0) || hand_timeout_s > 10.0)
    throw std::invalid_argument("TeleopSystemConfig.hand_timeout_s outside (0, 10] s");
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
    std::array<bool, plant::kNumFingers> glove_brakes{};
    std::int64_t brakes_arrival_tick = -1;
    // Avatar side.
    control::FixedName publisher_id;  // of this side's pose commands
    std::unique_ptr<nodelets::FtTare> avatar_tare;
    bool avatar_calibrated = false;
    std::unique_ptr<plant::ArmModel> avatar_sensor_model;
    int avatar_sensor_index = -1;
    std::uint64_t feedback_sequence = 0;
    std::unique_ptr<control::HandBrakes> brakes;
    std::vector<int> sim_channel_of;  // mapping channel -> simulator channel
    Eigen::VectorXd targets_rad;      // mapping order
    Eigen::VectorXd sim_targets_rad;  // simulator order
    Eigen::VectorXd currents_a;       // mapping order
    Eigen::VectorXd glove_rad;
    std::int64_t glove_arrival_tick = -1;
    std::int64_t last_glove_stamp_ns = -1;
    bool hand_holding = true;

    Side(int to_avatar_delay, int to_operator_delay)
        : to_avatar(plant::SyncLinkParameters{to_avatar_delay, to_avatar_delay + 64}),
          to_operator(plant::SyncLinkParameters{to_operator_delay, to_operator_delay + 64}) {}
  };
  std::vector<Side> sides;
  bool operator_tared = false;
  bool avatar_tared = false;
};

TeleopSystem::TeleopSystem(const TeleopSystemConfig& config, const plant::Scenario* objects_from)
    : config_(config) {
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
  plant::StationSimulatorConfig operator_config = plant::StationSimulatorConfig::load(
      plant::StationKind::kOperator, config_.source_dir, operator_path);
  for (int s = 0; s < kNumSides; ++s) {
    avatar_config.arm[s].friction_enabled = config_.avatar_friction;
    operator_config.arm[s].friction_enabled = config_.operator_friction;
  }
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

    // Hand: the mapping of the hand on that side, matched to the simulator's channels by name.
    const std::string& hand = avatar_config.end_effector[s];
    if (hand == "svh")
      hand_mapping_[s] = std::make_unique<control::HandMapping>(control::HandMapping::defaultSvh());
    else if (hand == "sih")
      hand_mapping_[s] = std::make_unique<control::HandMapping>(control::HandMapping::defaultSih());
    else
      throw std::invalid_argument("TeleopSystem: avatar " + name + " end-effector '" + hand +
                                  "' has no glove mapping (svh or sih)");
    const control::HandMapping& mapping = *hand_mapping_[s];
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
    p.brakes = std::make_unique<control::HandBrakes>(mapping, config_.brake_on_current_a,
                                                     config_.brake_off_current_a);
    p.targets_rad = Eigen::VectorXd::Zero(mapping.channels());
    p.sim_targets_rad = Eigen::VectorXd::Zero(mapping.channels());
    p.currents_a = Eigen::VectorXd::Zero(mapping.channels());
    p.glove_rad = Eigen::VectorXd::Zero(control::kGloveJoints);
  }
}

TeleopSystem::~TeleopSystem() = default;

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
  const std::int64_t now = avatar_->tick();
  stepOperator(now);
  stepAvatar(now);
  running_ = impl_->operator_tared && impl_->avatar_tared;
  avatar_->step();
  operator_->step();
}

void TeleopSystem::stepOperator(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
  const std::int64_t hand_timeout_ticks =
      static_cast<std::int64_t>(std::ceil(config_.hand_timeout_s / kControlPeriodS));
  bool all_tared = true;
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    Impl::Side& p = impl_->sides[s];
    SideRecord& rec = record_[s];
    rec.pose_sent = false;

    // What the avatar sent, as far as it has arrived.
    AvatarToOperatorMessage in;
    while (p.to_operator.receive(tick, &in)) {
      operator_arm_[s]->submitFeedback(in.feedback);
      p.glove_brakes = in.brakes;
      p.brakes_arrival_tick = tick;
    }
    if (p.brakes_arrival_tick < 0 || tick - p.brakes_arrival_tick > hand_timeout_ticks)
      p.glove_brakes.fill(false);  // brakes from a lost avatar: released
    operator_->setGloveBrakes(side, p.glove_brakes);
    rec.brakes_operator = p.glove_brakes;

    if (operator_->ftSampleReady(side)) {
      p.operator_ft_raw = operator_->ftSample(side);
    }
    const Eigen::Isometry3d pose_world_sensor =
        operator_->poseWorldBase(side) * operator_->poseBaseSensor(side);
    const Eigen::Vector3d gravity_in_sensor =
        pose_world_sensor.linear().transpose() *
        Eigen::Vector3d(0.0, 0.0, -operator_->config().gravity_m_per_s2);

    if (!impl_->operator_tared) {
      // Start-up tare while the arm stands braked (no command yet).
      if (!p.operator_tare->done() && operator_->ftSampleReady(side) &&
          p.operator_tare->add(p.operator_ft_raw, gravity_in_sensor)) {
        p.operator_calibration = control::FtCalibration(p.operator_tare->result());
      }
      if (!p.operator_tare->done())
        all_tared = false;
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
      state.ft_wrench_in_hand = sensorToHand(p.operator_pose_hand_sensor, wrench_in_sensor);
    rec.operator_wrench_in_hand = state.ft_wrench_in_hand;

    const control::OperatorArmOutput& out = operator_arm_[s]->update(state);
    operator_->arm(side).setTorqueCommand(out.tau_nm);

    OperatorToAvatarMessage msg;
    msg.pose_valid = out.pose_command_valid;
    if (out.pose_command_valid) {
      msg.pose = out.pose_command;
      msg.pose.publisher_id = p.publisher_id;
      msg.pose.publisher_count = 1;
      rec.pose_sent = true;
      rec.pose_sent_command = msg.pose;
    }
    msg.glove.stamp_ns = now_ns;
    msg.glove.joints_rad = operator_->gloveReadings(side);
    if (!linkCut(tick))
      p.to_avatar.send(tick, msg);
  }
  if (!impl_->operator_tared && all_tared)
    impl_->operator_tared = true;
}

void TeleopSystem::stepAvatar(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
  const std::int64_t hand_timeout_ticks =
      static_cast<std::int64_t>(std::ceil(config_.hand_timeout_s / kControlPeriodS));
  bool all_tared = true;
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    Impl::Side& p = impl_->sides[s];
    SideRecord& rec = record_[s];
    const control::HandMapping& mapping = *hand_mapping_[s];

    // What the operator sent, as far as it has arrived.
    OperatorToAvatarMessage in;
    while (p.to_avatar.receive(tick, &in)) {
      if (in.pose_valid)
        avatar_arm_[s]->submitCommand(in.pose);
      if (in.glove.stamp_ns > p.last_glove_stamp_ns) {
        p.last_glove_stamp_ns = in.glove.stamp_ns;
        p.glove_rad = in.glove.joints_rad;
        p.glove_arrival_tick = tick;
      }
    }
    if (avatar_->ftSampleReady(side)) {
      control::ForceTorqueSample sample;
      sample.stamp_ns = now_ns;
      sample.wrench_in_sensor = avatar_->ftSample(side);
      if (impl_->avatar_tared) {
        avatar_arm_[s]->submitForceTorque(sample);
      } else {
        const Eigen::Isometry3d pose_world_sensor =
            avatar_->poseWorldBase(side) * avatar_->poseBaseSensor(side);
        const Eigen::Vector3d gravity_in_sensor =
            pose_world_sensor.linear().transpose() *
            Eigen::Vector3d(0.0, 0.0, -avatar_->config().gravity_m_per_s2);
        if (!p.avatar_calibrated &&
            p.avatar_tare->add(sample.wrench_in_sensor, gravity_in_sensor)) {
          avatar_arm_[s]->setForceTorqueCalibration(p.avatar_tare->result());
          p.avatar_calibrated = true;
        }
      }
    }

    // Hand: glove -> finger targets; currents -> brakes. A lost glove stream holds the fingers
    // where they are and releases the brakes.
    const std::vector<plant::FingerChannelState>& channels = avatar_->fingerChannels(side);
    const bool glove_fresh =
        p.glove_arrival_tick >= 0 && tick - p.glove_arrival_tick <= hand_timeout_ticks;
    if (glove_fresh) {
      if (mapping.map(p.glove_rad, p.targets_rad) == control::MapStatus::kOk) {
        for (int c = 0; c < mapping.channels(); ++c)
          p.sim_targets_rad[p.sim_channel_of[c]] = p.targets_rad[c];
      }
      p.hand_holding = false;
    } else if (!p.hand_holding) {
      for (int c = 0; c < mapping.channels(); ++c)
        p.sim_targets_rad[p.sim_channel_of[c]] = channels[p.sim_channel_of[c]].position_rad;
      p.hand_holding = true;
    }
    if (p.glove_arrival_tick >= 0)
      avatar_->setFingerTargets(side, p.sim_targets_rad);
    for (int c = 0; c < mapping.channels(); ++c)
      p.currents_a[c] = channels[p.sim_channel_of[c]].current_a;
    if (p.hand_holding)
      p.brakes->releaseAll();
    else
      p.brakes->update(p.currents_a);
    rec.hand_holding = p.hand_holding;

    if (!impl_->avatar_tared) {
      if (!p.avatar_tare->done())
        all_tared = false;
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
    AvatarToOperatorMessage reply;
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
    reply.brakes_stamp_ns = now_ns;
    for (int finger = 0; finger < plant::kNumFingers; ++finger)
      reply.brakes[finger] = p.brakes->engaged(finger);
    rec.brakes_avatar = reply.brakes;
    if (!linkCut(tick))
      p.to_operator.send(tick, reply);
  }
  if (!impl_->avatar_tared && all_tared)
    impl_->avatar_tared = true;
}

}  // namespace system
}  // namespace avatar_telemanip
