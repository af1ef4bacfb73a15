// The whole telemanipulation system in one process, synchronized (ROS-free): the operator station
// and the avatar station as two StationSimulators, the four arm controllers, the hand mapping
// with its finger brakes, and the network between the stations as deterministic links with a
// delay per direction and cut windows.
//
// What runs is what the nodelets run: the same station objects (station/), built from the same
// parameter files through the same loaders (DESIGN.md, the contracts):
//  - operator arm (per side): robot state + raw F/T samples -> station::OperatorArmStation (the
//    start-up tare, the corrected wrench in the hand frame, OperatorArmController) -> torque to
//    the operator arm, hand pose command to the avatar; avatar feedback in.
//  - avatar arm (per side): robot state + raw F/T samples -> station::AvatarArmStation (tare,
//    AvatarArmController, feedback numbering) -> torque; feedback to the operator; recover
//    requests are served by the robot.
//  - avatar hand (per side): the glove sample (stamp, sequence, 20 readings, as the GloveState
//    message carries them) arrives with the pose command -> AvatarHandController (validation,
//    stale/future stamps, HandMapping, brakes with hysteresis on the channel currents,
//    comm-loss hold) -> finger targets; the brakes go back with the feedback (stamp, sequence,
//    as FingerBrakes carries them).
//  - operator hand (per side): the brakes that arrived -> OperatorHandController (stale or
//    missing brake states release every brake) -> the glove's brakes.
//  The arm and hand parameters are the nodelets' (config/nodelets/avatar.yaml and operator.yaml,
//  sections <side>_arm and <side>_hand) unless the configuration says otherwise.
//
// One step() is one 1 ms tick of both stations: both sides receive what arrived by this tick,
// run their controllers on the state the plants reported after the last step, send, and then
// both plants advance. Messages sent at tick k arrive at tick k + delay of their direction.
// Nothing reads a clock: the same configuration gives the same run on any machine, at any load.
//
// Threading: with a delay of at least one tick each way, step() runs the avatar station
// (controllers, hands, plant) on a worker thread while the caller's thread runs the operator
// station; the links are written after both are done. The two stations share nothing within a
// tick, so the result is the serial one; the rest of the interface is for the caller's thread
// between steps.
//
// Time: both stations stamp with the same simulated clock (tick * 1 ms), as stations synchronised
// by NTP/PTP would.
//
// Real time: after construction step() allocates nothing in the controllers, links and hand
// controllers (the simulators' contact tracker is Simbody's; see station_simulator.h).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/avatar_hand_controller.h"
#include "avatar_telemanip/control/hand_mapping.h"
#include "avatar_telemanip/control/operator_arm_controller.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "avatar_telemanip/control/vr_controller.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/side.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/station/avatar_arm_station.h"
#include "avatar_telemanip/station/link_model.h"
#include "avatar_telemanip/station/operator_arm_station.h"
#include "avatar_telemanip/system/step_worker.h"

namespace avatar_telemanip {
namespace system {

using plant::kNumSides;
using plant::Side;

struct TeleopSystemConfig {
  std::string source_dir;  // package source root (config/)
  std::string urdf_dir;    // the generated URDFs (avatar.urdf, operator*.urdf)
  std::string operator_urdf = "operator.urdf";
  std::string avatar_urdf = "avatar.urdf";
  /// One-way delays of the network [ticks of 1 ms], operator -> avatar and back.
  int delay_operator_to_avatar_ticks = 0;
  int delay_avatar_to_operator_ticks = 0;
  /// Windows [first tick, end tick) in which the link is cut both ways (nothing arrives).
  std::vector<std::pair<std::int64_t, std::int64_t>> link_cuts;
  /// Fraction of messages lost [0, 1] and its seed (station::LinkModel: the same messages as the
  /// nodelets' links lose with the same seed: sim.launch link_drop, link_drop_seed).
  double link_drop = 0.0;
  std::uint64_t link_drop_seed = 1;
  bool force_feedback = true;  // false: the user study's mode 2
  /// The F/T tare's samples (500 Hz) of all four arms at start-up instead of the nodelets'
  /// ft_tare_samples (config/nodelets/*.yaml; 100, 0.2 s); unset: theirs.
  std::optional<int> ft_tare_samples;
  /// Controller parameters the files are applied over; the mount, sensor and posture fields are
  /// filled from the stations' URDFs and station files.
  control::AvatarArmParameters avatar_arm;
  control::OperatorArmControllerParams operator_arm;
  /// Apply, over avatar_arm and operator_arm, the controller preset and then the arm entries of
  /// config/nodelets/avatar.yaml and operator.yaml (what the arm nodelets are configured with,
  /// read by the same loaders: station/).
  bool use_station_config = true;
  /// The controller preset of both stations (station/controller_preset.h: a name of
  /// config/controllers/*.yaml or a .yaml path); empty: each station file's `controller`.
  std::string controller;
  /// Applied to each arm's station parameters after the files (evaluations, tests).
  std::function<void(Side, station::OperatorArmStationParameters&)> adjust_operator_arm;
  std::function<void(Side, station::AvatarArmStationParameters&)> adjust_avatar_arm;
  /// Hand controllers per side (index = Side): glove validation and timeouts, brake thresholds
  /// [A] (avatar); brake timeouts (operator). With hands_from_nodelet_config the constructor
  /// replaces them by the nodelets' values, read from <source_dir>/config/nodelets/avatar.yaml
  /// and operator.yaml (<side>_hand; a key missing there keeps the controller's default, as the
  /// nodelets' optional parameters do). The stations share one clock: a glove sample arrives
  /// delay_operator_to_avatar_ticks old, so one-way delays above max_sample_age_s (0.05 s) need
  /// a larger max_sample_age_s, or every sample is rejected as stale and the hand holds.
  bool hands_from_nodelet_config = true;
  std::array<control::AvatarHandParameters, kNumSides> avatar_hand{};
  std::array<control::OperatorHandParameters, kNumSides> operator_hand{};
  /// Step the two stations on two threads (the avatar's on a worker) when both delays are at
  /// least one tick: neither station then needs anything the other sends in the same tick, and
  /// the run is the same as on one thread, bit for bit. With a zero delay step() stays serial.
  bool parallel_stations = true;
  /// Simulator changes applied after StationSimulatorConfig::load() (tests).
  bool avatar_friction = true;
  bool operator_friction = true;
  /// What each simulated hand carries beyond its URDF (StationSimulatorConfig::unmodelled_load),
  /// per side (evaluations of the F/T calibration).
  std::array<plant::StationSimulatorConfig::UnmodelledLoad, kNumSides> avatar_unmodelled_load{};
  std::array<plant::StationSimulatorConfig::UnmodelledLoad, kNumSides> operator_unmodelled_load{};
  /// The avatar simulator's integrator instead of the station file's (evaluations).
  std::optional<plant::StationSimulatorConfig::Integrator> avatar_integrator;
  /// Objects added to the avatar world after those of objects_from (by name, at these poses;
  /// StationSimulatorConfig::addObjects): e.g. the optional ones of the scenarios a long run
  /// cycles, such as the bar's stand.
  std::vector<plant::ScenarioObject> extra_avatar_objects;
  /// The simulated human's impedance (evaluations: a relaxed or a firm grip); unset: the
  /// simulator's defaults.
  std::optional<plant::SimulatedHumanParameters> operator_human;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
  /// The link's loss model (drop, seed, cuts) as these fields give it.
  station::LinkModelParameters linkModel() const;
};

/// One tick's message operator -> avatar, per side: the pose command and the glove sample
/// (GloveState: stamp = the operator's sample time, sequence, 20 readings).
struct OperatorToAvatarMessage {
  bool pose_valid = false;  // false before the operator arm runs (glove only), or lost
  bool glove_valid = true;  // false: the glove sample was lost
  control::PoseCommand pose;
  control::GloveSample glove;
};

/// One tick's message avatar -> operator, per side: the feedback and the finger brakes
/// (FingerBrakes: stamp = the avatar time of the hand state they answer, sequence, 5 brakes).
struct AvatarToOperatorMessage {
  bool feedback_valid = false;  // false before the avatar arm runs (brakes only), or lost
  bool brakes_valid = true;     // false: the brakes were lost
  control::AvatarFeedback feedback;
  control::BrakeSample brakes;
  std::uint64_t brakes_sequence = 0;
};

/// What happened in the last step, per side (for recording and tests).
struct SideRecord {
  // Operator.
  bool pose_sent = false;
  control::PoseCommand pose_sent_command;               // the operator's hand in its torso frame
  Vector6d operator_wrench_in_hand = Vector6d::Zero();  // corrected F/T wrench [N, Nm]
  // Avatar.
  bool avatar_running = false;                                       // past the tare
  Eigen::Vector3d avatar_hand_in_torso_m = Eigen::Vector3d::Zero();  // measured
  Eigen::Quaterniond avatar_hand_orientation_in_torso = Eigen::Quaterniond::Identity();
  std::array<bool, plant::kNumFingers> brakes_avatar{};    // decided on the avatar side
  std::array<bool, plant::kNumFingers> brakes_operator{};  // applied to the glove
  // The avatar hand does not follow the glove (no valid sample yet, or none fresh within
  // comm_timeout_s): its fingers hold where they were, its brakes are released.
  bool hand_holding = false;
};

class TeleopSystem {
 public:
  /// Loads both stations (URDFs, station files), builds the simulators and controllers; the
  /// avatar world holds exactly the objects that `objects_from` places (none when it places none;
  /// every default object when it is null).
  /// Throws std::invalid_argument / std::runtime_error naming what is wrong.
  explicit TeleopSystem(const TeleopSystemConfig& config,
                        const plant::Scenario* objects_from = nullptr);
  ~TeleopSystem();
  TeleopSystem(const TeleopSystem&) = delete;
  TeleopSystem& operator=(const TeleopSystem&) = delete;

  /// The operator's intended motion, starting at simulator time start_time_s [s]; before it the
  /// human holds the first keyframe. (Objects are placed at construction.)
  void setScenario(const plant::Scenario* scenario, double start_time_s);

  /// Operator mode 3 (VR controller): while set, the side's pose command and glove sample come
  /// from `vr` (updated once per tick on the operator's side) instead of the operator arm and
  /// glove, as the VrController nodelet replaces them; nullptr: the operator station's own. `vr`
  /// must outlive the system or the next call.
  void setVrController(Side side, control::VrController* vr) { vr_[index(side)] = vr; }

  /// One 1 ms tick of the whole system: stepControllers(), then stepPlants(); with
  /// parallel() each station's half on its own thread, with the same result.
  void step();
  /// True when step() runs the two stations on two threads (see parallel_stations).
  bool parallel() const;
  /// The first half of step(): the links deliver, the four arm controllers and the hands answer
  /// the state the plants reported after the last step and send. Allocates nothing after
  /// construction (the real-time part).
  void stepControllers();
  /// The second half of step(): both stations' plants advance by one tick.
  void stepPlants();

  std::int64_t tick() const;
  double timeS() const;
  /// True once all four arms' F/T tares are done and their controllers command them (each arm
  /// starts on its own, as its nodelet does).
  bool running() const { return running_; }
  /// The controller presets the stations run (a name or a file, station/controller_preset.h).
  const std::string& operatorController() const { return operator_controller_; }
  const std::string& avatarController() const { return avatar_controller_; }

  plant::StationSimulator& avatarStation() { return *avatar_; }
  plant::StationSimulator& operatorStation() { return *operator_; }
  const plant::StationSimulator& avatarStation() const { return *avatar_; }
  const plant::StationSimulator& operatorStation() const { return *operator_; }
  control::AvatarArmController& avatarArm(Side side) {
    return avatar_arm_[index(side)]->controller();
  }
  control::OperatorArmController& operatorArm(Side side) {
    return operator_arm_[index(side)]->controller();
  }
  station::AvatarArmStation& avatarArmStation(Side side) { return *avatar_arm_[index(side)]; }
  station::OperatorArmStation& operatorArmStation(Side side) {
    return *operator_arm_[index(side)];
  }
  const SideRecord& record(Side side) const { return record_[index(side)]; }
  const TeleopSystemConfig& config() const { return config_; }
  const control::AvatarHandController& avatarHand(Side side) const {
    return *avatar_hand_[index(side)];
  }
  const control::OperatorHandController& operatorHand(Side side) const {
    return *operator_hand_[index(side)];
  }
  /// The hand mapping of the avatar hand on that side (channel order of the mapping).
  const control::HandMapping& handMapping(Side side) const {
    return avatar_hand_[index(side)]->mapping();
  }

 private:
  static int index(Side side) { return static_cast<int>(side); }
  void stepOperator(std::int64_t tick);
  void stepAvatar(std::int64_t tick);
  bool allStarted() const;
  /// Sends what the link model lets through (clears the lost parts' valid flags).
  void sendToAvatar(int side, std::int64_t tick, OperatorToAvatarMessage& message);
  void sendToOperator(int side, std::int64_t tick, AvatarToOperatorMessage& message);

  struct Impl;
  TeleopSystemConfig config_;
  std::unique_ptr<plant::StationSimulator> avatar_;
  std::unique_ptr<plant::StationSimulator> operator_;
  std::array<std::unique_ptr<station::AvatarArmStation>, kNumSides> avatar_arm_;
  std::array<std::unique_ptr<station::OperatorArmStation>, kNumSides> operator_arm_;
  std::array<std::unique_ptr<control::AvatarHandController>, kNumSides> avatar_hand_;
  std::array<std::unique_ptr<control::OperatorHandController>, kNumSides> operator_hand_;
  std::unique_ptr<Impl> impl_;
  std::array<SideRecord, kNumSides> record_{};
  std::array<control::VrController*, kNumSides> vr_{};  // mode 3 per side (not owned)
  bool running_ = false;
  std::string operator_controller_;
  std::string avatar_controller_;
  std::unique_ptr<StepWorker> worker_;  // the avatar station's thread (parallel())
};

}  // namespace system
}  // namespace avatar_telemanip
