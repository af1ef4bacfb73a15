// The right avatar arm under its station (station::AvatarArmStation, what the AvatarArm nodelet
// runs), in closed loop with the simulated avatar station (Simbody, the robot contract's
// reflexes), tick by tick; the test plays the operator. The station's clock may be stepped
// (clock_offset_ns) while the robot's ticks go on.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/station/avatar_arm_station.h"

namespace avatar_telemanip {
namespace test_support {

inline const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
inline const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;
constexpr std::int64_t kTickNs = 1000000;

/// The right avatar arm under its station, in closed loop with the simulated avatar station.
class AvatarStationLoop {
 public:
  AvatarStationLoop() {
    config_ = plant::StationSimulatorConfig::load(plant::StationKind::kAvatar, kSource,
                                                  kUrdf + "/avatar.urdf");
    config_.objects.clear();  // the bare table
    sim_ = std::make_unique<plant::StationSimulator>(config_);
    station::AvatarArmStationParameters p;
    p.controller.workspace_min_m = config_.workspace_min_m[kSide];
    p.controller.workspace_max_m = config_.workspace_max_m[kSide];
    station_ = std::make_unique<station::AvatarArmStation>(config_.urdf_xml, plant::Side::kRight,
                                                           config_.home_q[kSide], p);
  }

  /// One tick; `command` (if given) arrives before the robot state is answered.
  void tick(const control::PoseCommand* command) {
    const std::int64_t now_ns = tick_ * kTickNs + clock_offset_ns;
    if (command != nullptr)
      station_->submitCommand(*command);
    if (sim_->ftSampleReady(plant::Side::kRight)) {
      control::ForceTorqueSample sample;
      sample.stamp_ns = now_ns;
      sample.wrench_in_sensor = sim_->ftSample(plant::Side::kRight);
      station_->submitForceTorque(sample);
    }
    const plant::RobotState state = sim_->armState(plant::Side::kRight).robotState(now_ns);
    const station::AvatarArmStationOutput& out = station_->update(state);
    if (out.command_valid) {
      if (out.request_recover)
        sim_->arm(plant::Side::kRight).recover();
      sim_->arm(plant::Side::kRight).setTorqueCommand(out.tau_nm);
    }
    sim_->step();
    ++tick_;
  }

  control::PoseCommand command(const Eigen::Vector3d& position, const Eigen::Quaterniond& q) {
    control::PoseCommand c;
    c.position_torso_hand_m = position;
    c.orientation_torso_hand = q;
    c.frame_id = control::FixedName("torso");
    c.stamp_ns = tick_ * kTickNs + clock_offset_ns;
    c.sequence = ++sequence_;
    c.publisher_id = control::FixedName("/operator/right/operator_arm");
    c.publisher_count = 1;
    return c;
  }

  const control::AvatarArmFeedback& feedback() const {
    return station_->controller().feedback();
  }
  const control::AvatarArmDiagnostics& diagnostics() const {
    return station_->controller().diagnostics();
  }
  control::AvatarArmState state() const { return station_->controller().state(); }
  Eigen::Vector3d hand() const { return feedback().hand_position_in_torso_m; }
  Eigen::Quaterniond handOrientation() const { return feedback().hand_orientation_in_torso; }
  std::uint64_t stops() const { return feedback().safety_stops.total(); }
  std::int64_t ticks() const { return tick_; }

  /// Holds the hand where it is with a command every tick until the fade-in is done.
  void engage(Eigen::Vector3d* at, Eigen::Quaterniond* q) {
    for (int k = 0; k < 400; ++k)
      tick(nullptr);  // the tare (0.2 s) and the first states
    *at = hand();
    *q = handOrientation();
    for (int k = 0; k < 4000 && state() != control::AvatarArmState::kFollowing; ++k) {
      const control::PoseCommand c = command(*at, *q);
      tick(&c);
    }
  }

  static constexpr int kSide = static_cast<int>(plant::Side::kRight);
  /// Added to every stamp (the station's clock: states, F/T samples, the commands).
  std::int64_t clock_offset_ns = 0;

 private:
  plant::StationSimulatorConfig config_;
  std::unique_ptr<plant::StationSimulator> sim_;
  std::unique_ptr<station::AvatarArmStation> station_;
  std::int64_t tick_ = 0;
  std::uint64_t sequence_ = 0;
};

}  // namespace test_support
}  // namespace avatar_telemanip
