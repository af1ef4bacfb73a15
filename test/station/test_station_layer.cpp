// The station layer (station/): parameters read through one loader per component from a YAML
// source, refused by name; the avatar and operator arm stations' start-up tare, feedback
// numbering and reconnection rule.
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/station/avatar_arm_station.h"
#include "avatar_telemanip/station/hand_parameters.h"
#include "avatar_telemanip/station/operator_arm_station.h"
#include "avatar_telemanip/station/yaml_parameter_source.h"

namespace avatar_telemanip {
namespace station {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string refusal(const std::string& yaml) {
  const YamlParameterSource source = YamlParameterSource::fromString(yaml, "test.yaml");
  AvatarArmStationParameters p;
  try {
    loadAvatarArmStationParameters(*source.section("left_arm"), p);
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

TEST(StationParameters, TheShippedAvatarFileIsReadKeyByKey) {
  const YamlParameterSource source =
      YamlParameterSource::fromFile(kSource + "/config/nodelets/avatar.yaml");
  AvatarArmStationParameters p;
  p.controller.command.max_command_age_s = 5.0;  // the file's 0.25 replaces it
  loadAvatarArmStationParameters(*source.section("right_arm"), p);
  EXPECT_DOUBLE_EQ(p.controller.command.max_command_age_s, 0.25);
  EXPECT_EQ(p.ft_tare_samples, 100);
  AvatarHandStationParameters hand;
  hand.controller.comm_timeout_s = 5.0;
  loadAvatarHandParameters(*source.section("left_hand"), hand);
  EXPECT_DOUBLE_EQ(hand.controller.comm_timeout_s, 0.1);
  EXPECT_DOUBLE_EQ(hand.controller.brake_on_current_a[2], 0.3);
  EXPECT_FALSE(hand.calibration.has_value());
}

TEST(StationParameters, AnOutOfRangeValueIsRefusedNamingTheFileSectionAndKey) {
  const std::string e = refusal("left_arm:\n  reflex_wait_s: -1.0\n");
  EXPECT_NE(e.find("test.yaml: left_arm/reflex_wait_s"), std::string::npos) << e;
  EXPECT_NE(e.find("-1"), std::string::npos) << e;
  // The range is the controller's (stated once, in AvatarArmParameters::validate).
  EXPECT_NE(e.find("reflex_wait_s"), std::string::npos) << e;
}

TEST(StationParameters, AWrongTypeANonFiniteNumberAndABadCountAreRefusedByName) {
  EXPECT_NE(refusal("left_arm:\n  velocity_feedforward: fast\n")
                .find("left_arm/velocity_feedforward' must be a number"),
            std::string::npos);
  EXPECT_NE(refusal("left_arm:\n  max_torque_step_nm: .nan\n")
                .find("left_arm/max_torque_step_nm"),
            std::string::npos);
  EXPECT_NE(refusal("left_arm:\n  ft_tare_samples: 0\n").find("left_arm/ft_tare_samples' = 0"),
            std::string::npos);
  const YamlParameterSource hands =
      YamlParameterSource::fromString("left_hand:\n  brake_on_current_a: [0.3, 0.3]\n", "h.yaml");
  AvatarHandStationParameters hp;
  try {
    loadAvatarHandParameters(*hands.section("left_hand"), hp);
    ADD_FAILURE() << "two brake currents were taken";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("h.yaml: left_hand/brake_on_current_a' must have 5"),
              std::string::npos)
        << e.what();
  }
  // A refused value leaves the default in place.
  EXPECT_DOUBLE_EQ(hp.controller.brake_on_current_a[0], 0.3);
}

TEST(StationParameters, AMissingSectionKeepsEveryDefault) {
  const YamlParameterSource source = YamlParameterSource::fromString("other: 1\n", "t.yaml");
  OperatorArmStationParameters p;
  const OperatorArmStationParameters defaults;
  loadOperatorArmStationParameters(*source.section("left_arm"), p);
  EXPECT_EQ(p.controller.feedback_timeout_s, defaults.controller.feedback_timeout_s);
  EXPECT_EQ(p.ft_tare_samples, defaults.ft_tare_samples);
}

class ArmStations : public ::testing::Test {
 protected:
  void SetUp() override {
    avatar_xml_ = readFile(kUrdf + "/avatar.urdf");
    operator_xml_ = readFile(kUrdf + "/operator.urdf");
    ASSERT_FALSE(avatar_xml_.empty());
    ASSERT_FALSE(operator_xml_.empty());
    avatar_config_ = plant::StationSimulatorConfig::load(plant::StationKind::kAvatar, kSource,
                                                         kUrdf + "/avatar.urdf");
    operator_config_ = plant::StationSimulatorConfig::load(plant::StationKind::kOperator, kSource,
                                                           kUrdf + "/operator.urdf");
  }
  /// The left operator arm's station, tared on one zero reading at its home at `stamp_ns`;
  /// `state` is set to that home, moving.
  std::unique_ptr<OperatorArmStation> taredOperatorStation(control::OperatorRobotState& state,
                                                           std::int64_t stamp_ns) {
    OperatorArmStationParameters p;
    p.ft_tare_samples = 1;
    const int s = static_cast<int>(plant::Side::kLeft);
    auto station = std::make_unique<OperatorArmStation>(operator_xml_, avatar_xml_,
                                                        plant::Side::kLeft,
                                                        operator_config_.home_q[s],
                                                        avatar_config_.home_q[s], p);
    state.q_rad = operator_config_.home_q[s];
    state.mode = plant::ArmMode::kMoving;
    state.stamp_ns = stamp_ns;
    station->submitForceTorque(RawWrench());
    EXPECT_FALSE(station->update(state).command_valid);  // the tare's one sample
    EXPECT_TRUE(station->started());
    return station;
  }

  /// The right avatar arm's station, taring over `tare_samples`; `state` is set to its home.
  std::unique_ptr<AvatarArmStation> avatarStation(int tare_samples, plant::RobotState& state,
                                                  plant::ArmMode mode) {
    AvatarArmStationParameters p;
    p.ft_tare_samples = tare_samples;
    const int s = static_cast<int>(plant::Side::kRight);
    state.q_rad = avatar_config_.home_q[s];
    state.mode = mode;
    return std::make_unique<AvatarArmStation>(avatar_xml_, plant::Side::kRight,
                                              avatar_config_.home_q[s], p);
  }

  std::string avatar_xml_, operator_xml_;
  plant::StationSimulatorConfig avatar_config_, operator_config_;
};

TEST_F(ArmStations, TheAvatarArmAnswersNothingUntilItsTareIsDoneThenNumbersItsFeedbackFrom1) {
  plant::RobotState state;
  const std::unique_ptr<AvatarArmStation> made = avatarStation(20, state, plant::ArmMode::kIdle);
  AvatarArmStation& station = *made;
  const Vector6d bias = (Vector6d() << 3.0, -2.0, 1.5, 0.2, -0.1, 0.05).finished();
  int answered_at = -1;
  for (int k = 0; k < 60 && answered_at < 0; ++k) {
    state.stamp_ns = (k + 1) * 1000000;
    if (k % 2 == 0) {
      // The raw reading: the bias plus the mounted load's weight at this pose. The station's
      // tare must give back exactly the bias.
      control::ForceTorqueSample raw;
      raw.stamp_ns = state.stamp_ns;
      control::FtCalibrationResult load = station.tare().result();
      load.force_bias_n.setZero();
      load.torque_bias_nm.setZero();
      plant::ArmModel model(avatar_xml_, "avatar/right/link0", "avatar/right/hand");
      const Eigen::VectorXd q = state.q_rad;
      model.setState(q, Eigen::VectorXd::Zero(kArmDof), false);
      const Eigen::Vector3d g = model.linkPose(model.linkIndex("avatar/right/ft_sensor"))
                                    .linear()
                                    .transpose() *
                                model.gravityInBase();
      raw.wrench_in_sensor = bias + load.expectedWrench(g);
      station.submitForceTorque(raw);
    }
    const AvatarArmStationOutput& out = station.update(state);
    if (out.command_valid) {
      answered_at = k;
      EXPECT_EQ(out.feedback.sequence, 1u);
    }
  }
  // 20 samples at every second tick: the 20th arrives at tick 38 and is taken there.
  EXPECT_EQ(answered_at, 39);
  EXPECT_TRUE(station.started());
  EXPECT_NEAR((station.tare().result().force_bias_n - bias.head<3>()).norm(), 0.0, 1e-9);
  EXPECT_NEAR((station.tare().result().torque_bias_nm - bias.tail<3>()).norm(), 0.0, 1e-9);
  EXPECT_GT(station.tare().result().mass_kg, 0.5);  // the SVH hand, from the URDF
  state.stamp_ns += 1000000;
  EXPECT_EQ(station.update(state).feedback.sequence, 2u);
}

// A push while the arm stands braked for its tare (the reading ramps by 5 N): that window is
// refused as not still and the tare starts over, so the push never becomes bias; a bias beyond
// the plausibility bound is refused every time and the arm does not start.
TEST(FtTare, APushDuringTheTareIsRefusedAndAnImplausibleBiasNeverAccepted) {
  const Eigen::Vector3d g(0.0, 0.0, -9.81);
  FtTare tare(50, 0.5, Eigen::Vector3d(0.0, 0.0, 0.05));
  control::FtCalibrationResult load = tare.result();
  const Vector6d weight = load.expectedWrench(g);
  const Vector6d bias = (Vector6d() << 1.2, -0.8, 2.5, 0.04, -0.06, 0.02).finished();
  int sample = 0;
  bool done = false;
  while (!done && sample < 1000) {
    Vector6d push = Vector6d::Zero();
    if (sample >= 20 && sample < 40)
      push[0] = 0.25 * (sample - 20);  // [N] up to 5 N over 20 samples, then released
    const double noise = 0.05 * ((sample * 7919) % 13 - 6) / 6.0;  // [N] within sensor noise
    Vector6d raw = bias + weight + push;
    raw[2] += noise;
    done = tare.add(raw, g);
    ++sample;
  }
  ASSERT_TRUE(done);
  EXPECT_GE(tare.refusals(), 2);  // windows with the ramp, and the one with its release
  EXPECT_EQ(tare.lastRefusal(), FtTare::Refusal::kNotStill);
  EXPECT_GE(sample, 90);          // the clean window after the release
  EXPECT_NEAR((tare.result().force_bias_n - bias.head<3>()).norm(), 0.0, 0.06);

  FtTare leaned_on(50, 0.5, Eigen::Vector3d(0.0, 0.0, 0.05));
  Vector6d leaning = bias + weight;
  leaning[1] += 40.0;  // [N] steady, so still, but beyond any sensor's bias
  for (int k = 0; k < 500; ++k)
    EXPECT_FALSE(leaned_on.add(leaning, g));
  EXPECT_EQ(leaned_on.refusals(), 10);
  EXPECT_EQ(leaned_on.lastRefusal(), FtTare::Refusal::kImplausibleBias);
}

// The avatar's wrist sensor freezes while it reads 30 N: within max_ft_age_s (10 ms) the
// feedback says the sensor is stale and carries no wrench, so the operator never feels a
// phantom push; fresh samples bring it back at once.
TEST_F(ArmStations, AFrozenAvatarSensorIsReportedStaleAndCarriesNoWrenchWithin10ms) {
  plant::RobotState state;
  const std::unique_ptr<AvatarArmStation> made = avatarStation(1, state, plant::ArmMode::kMoving);
  AvatarArmStation& station = *made;
  control::ForceTorqueSample raw;
  raw.wrench_in_sensor.setZero();
  station.submitForceTorque(raw);  // the tare's one sample: bias = this reading minus the load
  station.update(state);
  ASSERT_TRUE(station.started());
  raw.wrench_in_sensor[2] += 30.0;  // [N] pushed
  int last_fresh_ms = -1, first_stale_ms = -1;
  for (int ms = 1; ms <= 100; ++ms) {
    state.stamp_ns = ms * 1000000LL;
    if (ms <= 20 && ms % 2 == 1) {  // 500 Hz until 19 ms, then frozen
      raw.stamp_ns = state.stamp_ns;
      station.submitForceTorque(raw);
    }
    const control::AvatarFeedback& fb = station.update(state).feedback;
    if (!fb.sensor_stale) {
      last_fresh_ms = ms;
      EXPECT_NEAR(fb.sensor_wrench_in_hand.head<3>().norm(), 30.0, 1.0) << ms;
    } else {
      if (first_stale_ms < 0)
        first_stale_ms = ms;
      EXPECT_EQ(fb.sensor_wrench_in_hand, Vector6d::Zero()) << ms;
      EXPECT_EQ(fb.panda_wrench_in_hand, Vector6d::Zero()) << ms;
    }
  }
  EXPECT_EQ(last_fresh_ms, 29);   // the sample of 19 ms is 10 ms old at 29 ms
  EXPECT_EQ(first_stale_ms, 30);
  raw.stamp_ns = 101000000LL;
  state.stamp_ns = raw.stamp_ns;
  station.submitForceTorque(raw);
  EXPECT_FALSE(station.update(state).feedback.sensor_stale);
}

// The operator's wrist sensor freezes: the wrench that drives the command term fades from its
// last value to zero within ft_fade_time_s (50 ms) after the age bound, and back in once fresh
// samples come.
TEST_F(ArmStations, AFrozenOperatorSensorFadesTheWrenchToZeroWithin50ms) {
  control::OperatorRobotState state;
  const std::unique_ptr<OperatorArmStation> tared = taredOperatorStation(state, 0);
  OperatorArmStation& station = *tared;
  RawWrench raw;
  raw.wrench_in_sensor[0] = 8.0;  // [N] the operator pushes
  double pushed_n = 0.0;
  int zero_at_ms = -1;
  for (int ms = 1; ms <= 200; ++ms) {
    state.stamp_ns = ms * 1000000LL;
    if (ms <= 50 && ms % 2 == 0) {  // frozen after 50 ms
      raw.stamp_ns = state.stamp_ns;
      station.submitForceTorque(raw);
    }
    const OperatorArmStationOutput& out = station.update(state);
    if (ms == 50)
      pushed_n = out.wrench_in_hand.head<3>().norm();
    if (ms > 50 && zero_at_ms < 0 && out.wrench_in_hand.isZero())
      zero_at_ms = ms;
    if (ms > 60 && zero_at_ms < 0) {
      EXPECT_TRUE(out.ft_stale) << ms;
    }
  }
  EXPECT_NEAR(pushed_n, 8.0, 0.5);
  // Fresh until 60 ms (the 50 ms sample is 10 ms old), then 50 ticks of fade.
  EXPECT_EQ(zero_at_ms, 110);
  // Faded out, the arm is held where the fade began: pushed 0.1 rad at the elbow, it pushes back
  // with the hold's stiffness (not zero torque).
  const double k_hold = station.controller().params().sensor_hold_stiffness_nm_per_rad;
  const Vector7d q_held = state.q_rad;
  state.q_rad[3] += 0.1;
  state.stamp_ns += 1000000LL;
  station.update(state);
  EXPECT_NEAR(station.controllerOutput().telemetry.tau_hold_nm[3], -0.1 * k_hold, 1e-9);
  EXPECT_NEAR(station.controllerOutput().telemetry.tau_hold_nm.norm(), 0.1 * k_hold, 1e-9);
  state.q_rad = q_held;
  for (int ms = 202; ms <= 260; ++ms) {
    state.stamp_ns = ms * 1000000LL;
    raw.stamp_ns = state.stamp_ns;
    station.submitForceTorque(raw);
    station.update(state);
  }
  EXPECT_NEAR(station.output().wrench_in_hand.head<3>().norm(), pushed_n, 1e-9);
  EXPECT_EQ(station.output().ft_share, 1.0);
  EXPECT_EQ(station.controllerOutput().telemetry.tau_hold_nm, Vector7d::Zero());  // released
}

TEST_F(ArmStations, TheStationStopFadesTheOperatorsWrenchOutAndHoldsTheArmUntilReleased) {
  control::OperatorRobotState state;
  const std::unique_ptr<OperatorArmStation> tared = taredOperatorStation(state, 0);
  OperatorArmStation& station = *tared;
  RawWrench raw;
  raw.wrench_in_sensor[0] = 8.0;  // [N] the operator pushes throughout
  auto tick = [&](int ms) {
    state.stamp_ns = ms * 1000000LL;
    raw.stamp_ns = state.stamp_ns;
    station.submitForceTorque(raw);
    return station.update(state);
  };
  for (int ms = 1; ms <= 20; ++ms)
    tick(ms);
  const double pushed_n = station.output().wrench_in_hand.head<3>().norm();
  ASSERT_GT(pushed_n, 7.0);
  station.setStationStop(true);
  int zero_at = -1;
  for (int ms = 21; ms <= 100; ++ms) {
    const OperatorArmStationOutput& out = tick(ms);
    EXPECT_TRUE(out.station_stopped);
    if (zero_at < 0 && out.wrench_in_hand.isZero())
      zero_at = ms;
  }
  EXPECT_EQ(zero_at, 70);  // the 50 ms fade from the tick the stop was seen
  const double k_hold = station.controller().params().sensor_hold_stiffness_nm_per_rad;
  state.q_rad[1] += 0.05;  // pushed off the held pose
  tick(101);
  EXPECT_NEAR(station.controllerOutput().telemetry.tau_hold_nm[1], -0.05 * k_hold, 1e-9);
  state.q_rad[1] -= 0.05;
  station.setStationStop(false);
  for (int ms = 102; ms <= 160; ++ms)
    tick(ms);
  EXPECT_FALSE(station.output().station_stopped);
  EXPECT_NEAR(station.output().wrench_in_hand.head<3>().norm(), pushed_n, 1e-9);
  EXPECT_EQ(station.controllerOutput().telemetry.tau_hold_nm, Vector7d::Zero());
}

TEST_F(ArmStations, ARestartedAvatarsFeedbackIsKnownByItsSessionWhateverTheTransport) {
  control::OperatorRobotState state;
  const std::unique_ptr<OperatorArmStation> tared = taredOperatorStation(state, 1000000);
  OperatorArmStation& station = *tared;
  const int s = static_cast<int>(plant::Side::kLeft);
  control::AvatarFeedback f;
  f.frame_id = control::FixedName("hand");
  f.q_rad = avatar_config_.home_q[s];
  f.state = control::AvatarArmState::kFollowing;
  auto feed = [&](std::uint64_t sequence, std::uint64_t session) {
    f.sequence = sequence;
    f.session = session;
    f.stamp_ns = state.stamp_ns;
    station.submitFeedback(f);
    state.stamp_ns += 1000000;
    state.tick += 1;
    station.update(state);
    return station.controllerOutput().telemetry;
  };
  state.tick = 1;
  for (std::uint64_t k = 1; k <= 500; ++k)
    feed(k, 0x1234);
  const std::uint64_t accepted = station.controllerOutput().telemetry.feedback_accepted;
  EXPECT_EQ(accepted, 500u);
  // The same session going back is out of order (a replay, or a reconnection of the same
  // avatar, whatever the connection it comes on) ...
  EXPECT_EQ(feed(3, 0x1234).feedback_accepted, accepted);
  // ... a new session (the avatar restarted behind a relay, numbering from 1 on the relay's
  // unchanged connection) is taken at once, and ordered from there.
  EXPECT_EQ(feed(1, 0x9876).feedback_accepted, accepted + 1);
  EXPECT_EQ(feed(2, 0x9876).feedback_accepted, accepted + 2);
  EXPECT_EQ(feed(2, 0x9876).feedback_accepted, accepted + 2);
  EXPECT_TRUE(station.controllerOutput().telemetry.feedback_fresh);
  EXPECT_EQ(station.feedbackSessions(), 2u);
}

TEST_F(ArmStations, AClockStepNeitherStopsTheOperatorArmNorKeepsStaleFeedbackFresh) {
  // The station's clock steps back 10 s (NTP) while the robot's ticks go on: every state is
  // still answered; feedback that stops right then times out after feedback_timeout_s of ticks.
  auto wrenchAt = [](std::int64_t stamp_ns) {
    RawWrench r;
    r.stamp_ns = stamp_ns;
    return r;
  };
  control::OperatorRobotState state;
  const std::unique_ptr<OperatorArmStation> tared = taredOperatorStation(state, 20000000000LL);
  OperatorArmStation& station = *tared;
  const int s = static_cast<int>(plant::Side::kLeft);
  control::AvatarFeedback f;
  f.frame_id = control::FixedName("hand");
  f.q_rad = avatar_config_.home_q[s];
  f.state = control::AvatarArmState::kFollowing;
  f.session = 7;
  state.tick = 1;
  std::uint64_t bad = 0;
  for (int k = 1; k <= 200; ++k) {
    f.sequence = static_cast<std::uint64_t>(k);
    f.stamp_ns = state.stamp_ns;
    station.submitForceTorque(wrenchAt(state.stamp_ns));
    station.submitFeedback(f);
    state.stamp_ns += 1000000;
    state.tick += 1;
    bad = station.update(state).command_valid ? bad : bad + 1;
  }
  ASSERT_TRUE(station.controllerOutput().telemetry.feedback_fresh);
  state.stamp_ns -= 10000000000LL;  // back 10 s; no more feedback
  int answered = 0, fresh_ticks = 0;
  for (int k = 0; k < 500; ++k) {
    station.submitForceTorque(wrenchAt(state.stamp_ns));
    state.stamp_ns += 1000000;
    state.tick += 1;
    answered += station.update(state).command_valid ? 1 : 0;
    fresh_ticks += station.controllerOutput().telemetry.feedback_fresh ? 1 : 0;
  }
  const double timeout_ms =
      1e3 * station.controller().params().feedback_timeout_s;
  std::printf("FIGURE: clock stepped back 10 s: %d of 500 states answered, feedback fresh for %d "
              "ticks after the step (timeout %.0f ms)\n",
              answered, fresh_ticks, timeout_ms);
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(answered, 500);
  EXPECT_LE(fresh_ticks, static_cast<int>(timeout_ms) + 1);
  EXPECT_GE(fresh_ticks, static_cast<int>(timeout_ms) - 1);
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
