#include "avatar_telemanip/system/teleop_system.h"

#include <cmath>
#include <exception>
#include <stdexcept>

#include "avatar_telemanip/station/controller_preset.h"
#include "avatar_telemanip/station/hand_parameters.h"
#include "avatar_telemanip/station/sync_link.h"
#include "avatar_telemanip/station/yaml_parameter_source.h"

namespace avatar_telemanip {
namespace system {

namespace {

constexpr std::int64_t kNsPerTick = 1000000;

/// Sends `m` now, or (the stations stepping on two threads) keeps it in the outbox until both
/// are done.
template <typename Message>
void post(bool defer, station::SyncLink<Message>& link, Message& outbox, bool& pending,
          std::int64_t tick, const Message& m) {
  if (defer) {
    outbox = m;
    pending = true;
  } else {
    link.send(tick, m);
  }
}

}  // namespace

station::LinkModelParameters TeleopSystemConfig::linkModel() const {
  station::LinkModelParameters p;
  p.delay_s = delay_operator_to_avatar_ticks * kControlPeriodS;
  p.drop = link_drop;
  p.drop_seed = link_drop_seed;
  p.cuts = link_cuts;
  return p;
}

void TeleopSystemConfig::validate() const {
  auto check_delay = [](const char* name, int ticks) {
    if (ticks < 0 || ticks > 10000)
      throw std::invalid_argument(std::string("TeleopSystemConfig.") + name + " = " +
                                  std::to_string(ticks) + " outside [0, 10000] ticks");
  };
  check_delay("delay_operator_to_avatar_ticks", delay_operator_to_avatar_ticks);
  check_delay("delay_avatar_to_operator_ticks", delay_avatar_to_operator_ticks);
  try {
    linkModel().validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("TeleopSystemConfig (link_cuts, link_drop): ") +
                                e.what());
  }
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
    station::SyncLink<OperatorToAvatarMessage> to_avatar;
    station::SyncLink<AvatarToOperatorMessage> to_operator;
    std::uint64_t glove_sequence = 0;
    control::FixedName publisher_id;  // of this side's pose commands
    std::uint64_t brakes_sequence = 0;
    std::vector<int> sim_channel_of;  // mapping channel -> simulator channel
    Eigen::VectorXd positions_rad;    // hand state, mapping order [rad]
    Eigen::VectorXd currents_a;       // hand state, mapping order [A]
    Eigen::VectorXd sim_targets_rad;  // simulator order [rad]

    Side(int to_avatar_delay, int to_operator_delay)
        : to_avatar(station::SyncLinkParameters{to_avatar_delay, to_avatar_delay + 64}),
          to_operator(station::SyncLinkParameters{to_operator_delay, to_operator_delay + 64}) {}
  };
  std::vector<Side> sides;
  station::LinkModel link;  // what arrives, both ways
  explicit Impl(const station::LinkModelParameters& p) : link(p) {}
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
  if (config_.source_dir.empty())
    throw std::invalid_argument("TeleopSystemConfig.source_dir and urdf_dir must be set");
  // The nodelets' parameter files, read by the same loaders as the nodelets read rosparam.
  const station::YamlParameterSource avatar_params =
      station::YamlParameterSource::fromFile(config_.source_dir + "/config/nodelets/avatar.yaml");
  const station::YamlParameterSource operator_params =
      station::YamlParameterSource::fromFile(config_.source_dir +
                                             "/config/nodelets/operator.yaml");
  // Each station's controller preset, applied before the nodelets' own keys, as they do.
  auto preset = [&](const std::string& station_name, std::string& name) {
    const station::YamlParameterSource station_file = station::YamlParameterSource::fromFile(
        config_.source_dir + "/config/stations/" + station_name + ".yaml");
    name = station::controllerPresetName(config_.controller, station_file);
    try {
      return station::YamlParameterSource::fromFile(
          station::controllerPresetPath(config_.source_dir, name));
    } catch (const station::ParameterError& e) {
      throw station::ParameterError("the " + station_name + " station's controller preset '" +
                                    name + "': " + e.what());
    }
  };
  const station::YamlParameterSource avatar_preset = preset("avatar", avatar_controller_);
  const station::YamlParameterSource operator_preset = preset("operator", operator_controller_);
  std::array<station::AvatarHandStationParameters, kNumSides> avatar_hand;
  for (int s = 0; s < kNumSides; ++s) {
    const std::string name = plant::toString(static_cast<Side>(s));
    avatar_hand[s].controller = config_.avatar_hand[s];
    if (config_.hands_from_nodelet_config) {
      station::loadAvatarHandParameters(*avatar_params.section(name + "_hand"), avatar_hand[s]);
      station::loadOperatorHandParameters(*operator_params.section(name + "_hand"),
                                          config_.operator_hand[s]);
      config_.avatar_hand[s] = avatar_hand[s].controller;
    }
  }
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
    avatar_config.unmodelled_load[s] = config_.avatar_unmodelled_load[s];
    operator_config.unmodelled_load[s] = config_.operator_unmodelled_load[s];
  }
  if (config_.avatar_integrator)
    avatar_config.integrator = *config_.avatar_integrator;
  if (config_.operator_human)
    operator_config.human = *config_.operator_human;
  avatar_ = std::make_unique<plant::StationSimulator>(avatar_config);
  operator_ = std::make_unique<plant::StationSimulator>(operator_config);

  const std::string& avatar_xml = avatar_config.urdf_xml;
  const std::string& operator_xml = operator_config.urdf_xml;
  impl_ = std::make_unique<Impl>(config_.linkModel());
  for (int s = 0; s < kNumSides; ++s) {
    impl_->sides.emplace_back(config_.delay_operator_to_avatar_ticks,
                              config_.delay_avatar_to_operator_ticks);
  }
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    const std::string name = plant::toString(side);
    Impl::Side& p = impl_->sides[s];
    p.publisher_id = control::FixedName("/operator/" + name + "/operator_arm");

    // Avatar arm: the station the AvatarArm nodelet runs, with the same parameters.
    station::AvatarArmStationParameters ap;
    ap.controller = config_.avatar_arm;
    ap.controller.workspace_min_m = avatar_config.workspace_min_m[s];
    ap.controller.workspace_max_m = avatar_config.workspace_max_m[s];
    if (config_.use_station_config) {
      station::loadAvatarArmLawParameters(
          *avatar_preset.section(station::kAvatarArmPresetSection), ap.controller);
      station::loadAvatarArmStationParameters(*avatar_params.section(name + "_arm"), ap);
    }
    if (config_.ft_tare_samples)
      ap.ft_tare_samples = *config_.ft_tare_samples;
    if (config_.adjust_avatar_arm)
      config_.adjust_avatar_arm(side, ap);
    // The configured maximum age is the margin over the network; the simulated link's own
    // delay comes on top (a link slower than the age limit would deliver only stale commands).
    ap.controller.command.max_command_age_s +=
        config_.delay_operator_to_avatar_ticks * kControlPeriodS;
    avatar_arm_[s] = std::make_unique<station::AvatarArmStation>(avatar_xml, side,
                                                                 avatar_config.home_q[s], ap);

    // Operator arm: the station the OperatorArm nodelet runs.
    station::OperatorArmStationParameters opp;
    opp.controller = config_.operator_arm;
    if (config_.use_station_config) {
      station::loadOperatorArmLawParameters(
          *operator_preset.section(station::kOperatorArmPresetSection), opp.controller);
      station::loadOperatorArmStationParameters(*operator_params.section(name + "_arm"), opp);
    }
    if (config_.ft_tare_samples)
      opp.ft_tare_samples = *config_.ft_tare_samples;
    if (config_.adjust_operator_arm)
      config_.adjust_operator_arm(side, opp);
    operator_arm_[s] = std::make_unique<station::OperatorArmStation>(
        operator_xml, avatar_xml, side, operator_config.home_q[s], avatar_config.home_q[s], opp);
    operator_arm_[s]->setForceFeedbackEnabled(config_.force_feedback);

    // Hands, as the AvatarHand and OperatorHand nodelets build them; the mapping of the hand on
    // that side is matched to the simulator's channels by name.
    const std::string& hand = avatar_config.end_effector[s];
    try {
      avatar_hand_[s] = std::make_unique<control::AvatarHandController>(
          station::avatarHandMapping(config_.source_dir, hand, avatar_hand[s]), config_.avatar_hand[s]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("TeleopSystem: avatar " + name + " hand: " + e.what());
    }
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
  running_ = allStarted();
}

bool TeleopSystem::parallel() const {
  return worker_ != nullptr;
}

void TeleopSystem::sendToAvatar(int side, std::int64_t tick, OperatorToAvatarMessage& m) {
  // The link model decides, per stream, what arrives (the same rule as the nodelets' links).
  m.pose_valid = m.pose_valid && impl_->link.delivers(tick, station::LinkStream::kArm, side);
  m.glove_valid = impl_->link.delivers(tick, station::LinkStream::kHand, side);
  if (m.pose_valid || m.glove_valid)
    post(impl_->defer_sends, impl_->sides[side].to_avatar, impl_->to_avatar_outbox[side],
         impl_->to_avatar_pending[side], tick, m);
}

void TeleopSystem::sendToOperator(int side, std::int64_t tick, AvatarToOperatorMessage& m) {
  m.feedback_valid =
      m.feedback_valid && impl_->link.delivers(tick, station::LinkStream::kArm, side);
  m.brakes_valid = impl_->link.delivers(tick, station::LinkStream::kHand, side);
  if (m.feedback_valid || m.brakes_valid)
    post(impl_->defer_sends, impl_->sides[side].to_operator, impl_->to_operator_outbox[side],
         impl_->to_operator_pending[side], tick, m);
}

void TeleopSystem::stepControllers() {
  const std::int64_t now = avatar_->tick();
  stepOperator(now);
  stepAvatar(now);
  running_ = allStarted();
}

void TeleopSystem::stepPlants() {
  avatar_->step();
  operator_->step();
}

bool TeleopSystem::allStarted() const {
  for (int s = 0; s < kNumSides; ++s)
    if (!avatar_arm_[s]->started() || !operator_arm_[s]->started())
      return false;
  return true;
}

void TeleopSystem::stepOperator(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
  for (int s = 0; s < kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    Impl::Side& p = impl_->sides[s];
    SideRecord& rec = record_[s];
    station::OperatorArmStation& arm_station = *operator_arm_[s];
    rec.pose_sent = false;

    // What the avatar sent, as far as it has arrived; the glove applies the newest brakes (stale
    // or missing ones release every brake). The link is one connection.
    AvatarToOperatorMessage in;
    while (p.to_operator.receive(tick, &in)) {
      if (in.feedback_valid)
        arm_station.submitFeedback(in.feedback);
      if (in.brakes_valid)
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
      station::RawWrench raw;
      raw.stamp_ns = now_ns;
      raw.wrench_in_sensor = operator_->ftSample(side);
      arm_station.submitForceTorque(raw);
    }
    const plant::ArmState& arm = operator_->armState(side);
    control::OperatorRobotState state;
    state.stamp_ns = now_ns;
    state.tick = tick;
    state.q_rad = arm.q;
    state.qd_rad_per_s = arm.qd;
    state.mode = arm.mode;
    const station::OperatorArmStationOutput& out = arm_station.update(state);
    if (!out.command_valid) {
      // The start-up tare: the arm stands braked (no command yet).
      sendToAvatar(s, tick, msg);
      continue;
    }
    rec.operator_wrench_in_hand = out.wrench_in_hand;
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
    sendToAvatar(s, tick, msg);
  }
}

void TeleopSystem::stepAvatar(std::int64_t tick) {
  const std::int64_t now_ns = tick * kNsPerTick;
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
      if (in.glove_valid)
        hand.submitGlove(in.glove);
    }
    if (avatar_->ftSampleReady(side)) {
      control::ForceTorqueSample sample;
      sample.stamp_ns = now_ns;
      sample.wrench_in_sensor = avatar_->ftSample(side);
      avatar_arm_[s]->submitForceTorque(sample);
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

    const plant::RobotState state = avatar_->armState(side).robotState(now_ns);
    const station::AvatarArmStationOutput& out = avatar_arm_[s]->update(state);
    if (out.command_valid) {
      if (out.request_recover)
        avatar_->arm(side).recover();
      avatar_->arm(side).setTorqueCommand(out.tau_nm);
      const control::AvatarArmFeedback& f = avatar_arm_[s]->controller().feedback();
      rec.avatar_running = true;
      rec.avatar_hand_in_torso_m = f.hand_position_in_torso_m;
      rec.avatar_hand_orientation_in_torso = f.hand_orientation_in_torso;
      reply.feedback_valid = true;
      reply.feedback = out.feedback;
    }
    sendToOperator(s, tick, reply);
  }
}

}  // namespace system
}  // namespace avatar_telemanip
