// Fuzz of the control laws' message entry points (issue "Bad input"): a deterministic generator
// (std::mt19937_64, fixed seed) drives every entry point that takes message data with valid
// streams mixed with corruptions: NaN, +-Inf, huge values (1e300, DBL_MAX), denormals, wrong
// sizes where the API takes dynamic sizes, stale, future, out-of-order and duplicate stamps and
// sequence numbers, wrong frame ids, non-unit quaternions, several publishers. Every output is
// checked: torques finite, within the arm's effort limits and within the controller's rate limit
// per tick, hand targets finite and within the channel limits, no exception from the 1 kHz entry
// points; rejections are counted by reason from the controllers' own counters.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/avatar_hand_controller.h"
#include "avatar_telemanip/control/operator_arm_controller.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "test_avatar_arm_controller_plant.h"
#include "test_operator_arm_controller_plant.h"
#include "hand_mappings.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr std::uint64_t kSeed = 0x5eed'f022'2026'0010ULL;
constexpr std::int64_t kMs = 1000000;  // [ns]
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kDenormal = std::numeric_limits<double>::denorm_min();
constexpr double kTolerance = 1e-9;  // [Nm] on the limit checks (floating point of the clamp)

// Input counts: a controller tick is 10-50 us in Release; together 10^6 inputs and more.
constexpr int kAvatarArmTicks = 400000;
constexpr int kOperatorArmTicks = 300000;
constexpr int kAvatarHandTicks = 150000;  // per hand (SVH, SIH)
constexpr int kOperatorHandTicks = 300000;
constexpr int kSegmentTicks = 2000;  // each segment draws a new mix of streams and corruptions
// The avatar arm's segments outlast its 3 s fade, and some are clean, so it also follows.
constexpr int kAvatarSegmentTicks = 6000;
constexpr double kAvatarCleanSegmentShare = 0.3;

// The generator: draws and the corruptions shared by every message.
class Generator {
 public:
  explicit Generator(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  template <typename T, std::size_t N>
  T oneOf(const std::array<T, N>& values) {
    return values[static_cast<std::size_t>(pick(static_cast<int>(N)))];
  }

  /// A value no message should carry: non-finite, huge (finite or not), or denormal.
  double badValue() {
    static const std::array<double, 12> kBad{{kNan, -kNan, kInf, -kInf, 1e300, -1e300, kMax, -kMax,
                                              kDenormal, -kDenormal, 1e-310, 1e20}};
    return oneOf(kBad);
  }
  /// A stamp no clock gives.
  std::int64_t extremeStamp() {
    static const std::array<std::int64_t, 5> kStamps{
        {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(), 0, -1,
         std::numeric_limits<std::int64_t>::max() / 2}};
    return kStamps[static_cast<std::size_t>(pick(5))];
  }
  /// Corrupts one element (or, a tenth of the time, all) of a fixed-size vector.
  template <typename Derived>
  void corrupt(Eigen::MatrixBase<Derived>& v) {
    if (chance(0.1)) {
      const double bad = badValue();
      v.setConstant(bad);
    } else {
      v[pick(static_cast<int>(v.size()))] = badValue();
    }
  }

 private:
  std::mt19937_64 rng_;
};

// The first violation of a property, with the input that caused it, and a count.
struct Violations {
  std::uint64_t count = 0;
  std::string first;

  template <typename Describe>
  void add(Describe&& describe) {
    if (count++ == 0) {
      std::ostringstream s;
      describe(s);
      first = s.str();
    }
  }
};

// Figures of the whole binary, printed when every test has run.
struct FuzzTotals : public ::testing::Environment {
  std::uint64_t inputs = 0;
  std::uint64_t rejected = 0;
  double max_tau_nm = 0.0;
  double max_step_nm = 0.0;
  double max_target_rad = 0.0;

  void TearDown() override {
    std::cout << "FIGURE: " << inputs << " inputs, " << rejected << " rejected, max |tau| "
              << max_tau_nm << " Nm (effort limits 87/12 Nm), max step " << max_step_nm
              << " Nm/tick (limits: avatar 1 Nm, operator 1000 Nm/s * 1 ms), max |hand target| "
              << max_target_rad << " rad (within the channel limits)" << std::endl;
  }
};
FuzzTotals* const kTotals =
    static_cast<FuzzTotals*>(::testing::AddGlobalTestEnvironment(new FuzzTotals));

std::string vectorText(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

// ----------------------------------------------------------------------------------------------
// Avatar arm: commands, F/T samples and robot states, closed over the avatar test plant.

enum class StateCorruption {
  kNone,
  kQ,
  kQd,
  kTauMeasured,
  kWrench,
  kDuplicateStamp,
  kOlderStamp,
  kFutureStamp,
  kModeOutOfRange,
  kReflexOutOfRange,
  kIdleMode,
  kHugeFiniteQ,
  kExtremeStamp,
  kDenormalState,
  kCount
};
const char* toString(StateCorruption c) {
  static const char* kNames[] = {"none",
                                 "q",
                                 "qd",
                                 "tau_measured",
                                 "wrench",
                                 "duplicate stamp",
                                 "older stamp",
                                 "future stamp",
                                 "mode out of range",
                                 "reflex reason out of range",
                                 "idle mode",
                                 "huge finite q",
                                 "extreme stamp",
                                 "denormal q/qd"};
  return kNames[static_cast<int>(c)];
}

enum class CommandCorruption {
  kNone,
  kPosition,
  kQuaternionValue,
  kQuaternionNotUnit,
  kZeroQuaternion,
  kWrongFrame,
  kDuplicateSequence,
  kOlderStamp,
  kFutureStamp,
  kSecondPublisher,
  kPublisherCount,
  kReorderedSequence,
  kExtremeStamp,
  kJump,
  kFarAway,
  kCount
};
const char* toString(CommandCorruption c) {
  static const char* kNames[] = {"none",
                                 "position",
                                 "quaternion value",
                                 "non-unit quaternion",
                                 "zero quaternion",
                                 "wrong frame",
                                 "duplicate sequence",
                                 "older stamp",
                                 "future stamp",
                                 "second publisher",
                                 "publisher count",
                                 "reordered sequence",
                                 "extreme stamp",
                                 "jump 0.5 m",
                                 "1e6 m away"};
  return kNames[static_cast<int>(c)];
}

TEST(FuzzControllers, AvatarArmTorqueStaysFiniteWithinEffortAndStepLimitsUnderCorruptedInput) {
  Generator gen(kSeed);
  const avatar_test::AvatarArm arm = avatar_test::loadAvatarArm("left");
  const AvatarArmParameters parameters = avatar_test::parametersFor(arm);
  AvatarArmController controller(*arm.model, parameters);
  const Vector7d effort_nm =
      parameters.effort_limit_fraction * Vector7d(controller.model().effortLimits());
  ASSERT_DOUBLE_EQ(effort_nm[0], 87.0);
  ASSERT_DOUBLE_EQ(effort_nm[6], 12.0);
  const double max_step_nm = parameters.max_torque_step_nm;
  ASSERT_DOUBLE_EQ(max_step_nm, 1.0);

  auto plant = std::make_unique<avatar_test::AvatarTestPlant>(*arm.model, arm.home_rad);
  const Eigen::Isometry3d home_in_torso = arm.pose_torso_base * plant->handPose();
  const Eigen::Quaterniond home_orientation(home_in_torso.linear());

  std::int64_t now_ns = plant->stampNs();
  std::int64_t last_accepted_stamp_ns = now_ns;  // of the robot states the controller took
  bool started = false;
  std::uint64_t sequence = 0, intruder_sequence = 0;
  std::int64_t last_command_stamp_ns = now_ns;  // of the last uncorrupted command
  Vector7d previous_tau = Vector7d::Zero();

  std::uint64_t inputs = 0, states = 0, commands = 0, sensor_samples = 0, tunings = 0;
  std::uint64_t tunings_refused = 0, exceptions = 0, following_ticks = 0, plant_resets = 0;
  std::uint64_t must_refuse = 0, refused_as_expected = 0;
  double max_tau_nm = 0.0, max_step_seen_nm = 0.0;
  Violations non_finite, over_limit, over_step, not_refused, bad_feedback, tuning_verdict;
  // Semantic properties: a following goal never moves faster than the goal limiter lets it; the
  // intruders never command (no hand-over is ever made).
  Violations goal_too_fast, intruder_commands;
  double max_goal_speed = 0.0;
  bool previous_following = false;
  Eigen::Vector3d previous_goal = Eigen::Vector3d::Zero();
  std::int64_t previous_goal_stamp_ns = 0;
  const double goal_speed_bound = parameters.goal_limits.max_speed_m_per_s;

  // Segment mix.
  double p_state = 0.0, p_command = 0.0, p_sensor = 0.0;
  int command_mode = 0;
  Eigen::Vector3d amplitude_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d frequency_hz = Eigen::Vector3d::Ones();
  double rotation_amplitude_rad = 0.0;
  int reflex_ticks_left = 0;
  bool clean = false;

  for (int k = 0; k < kAvatarArmTicks; ++k) {
    if (k % kAvatarSegmentTicks == 0) {
      p_state = gen.oneOf(std::array<double, 4>{{0.0, 0.002, 0.02, 0.2}});
      p_command = gen.oneOf(std::array<double, 4>{{0.0, 0.01, 0.1, 0.5}});
      p_sensor = gen.oneOf(std::array<double, 3>{{0.0, 0.05, 0.5}});
      // 0 steady stream, 1 silence, 2 flood (up to 10 per tick), 3 lossy (half dropped),
      // 4 a second publisher interleaved.
      command_mode = gen.pick(5);
      clean = gen.chance(kAvatarCleanSegmentShare);
      if (clean) {
        p_state = p_command = p_sensor = 0.0;
        command_mode = 0;
      }
      for (int i = 0; i < 3; ++i) {
        amplitude_m[i] = gen.uniform(0.0, 0.12);
        frequency_hz[i] = gen.uniform(0.1, 1.5);
      }
      rotation_amplitude_rad = gen.uniform(0.0, 0.4);
      // The test plant knows no joint limits: bring it home when it drifted.
      const bool drifted = !plant->q().allFinite() ||
                           (plant->q() - arm.home_rad).cwiseAbs().maxCoeff() > 1.2 ||
                           plant->qd().cwiseAbs().maxCoeff() > 2.0;
      if (drifted || gen.chance(0.05)) {
        plant = std::make_unique<avatar_test::AvatarTestPlant>(*arm.model, arm.home_rad);
        ++plant_resets;
      }
    }
    now_ns += kMs;
    const double t_s = static_cast<double>(now_ns) * 1e-9;

    // Reflex episodes of the robot.
    if (reflex_ticks_left == 0 && !clean && gen.chance(3e-4)) {
      reflex_ticks_left = 50 + gen.pick(1500);
      plant->setReflex(static_cast<plant::ReflexReason>(1 + gen.pick(6)));
    }
    if (reflex_ticks_left > 0 && --reflex_ticks_left == 0)
      plant->recover();

    // Tuning from the reconfigure thread, now and then: out of range values are refused.
    if (gen.chance(1e-3)) {
      AvatarArmTuning tuning;
      tuning.translational_stiffness_n_per_m = gen.uniform(0.0, 6000.0);
      tuning.rotational_stiffness_nm_per_rad = gen.uniform(0.0, 500.0);
      tuning.damping_ratio = gen.uniform(0.1, 2.0);
      const bool corrupt = gen.chance(0.7);
      if (corrupt) {
        double* fields[] = {&tuning.translational_stiffness_n_per_m,
                            &tuning.rotational_stiffness_nm_per_rad,
                            &tuning.damping_ratio,
                            &tuning.nullspace_stiffness_nm_per_rad,
                            &tuning.command_timeout_s,
                            &tuning.fade_time_s,
                            &tuning.jump_threshold_m,
                            &tuning.jump_threshold_rad};
        *fields[gen.pick(8)] =
            gen.oneOf(std::array<double, 7>{{kNan, kInf, -kInf, 1e300, -1.0, -1e300, 1e6}});
      }
      ++tunings;
      ++inputs;
      bool thrown = false;
      try {
        controller.setTuning(tuning);
      } catch (const std::invalid_argument&) {
        thrown = true;
        ++tunings_refused;
      }
      if (thrown != corrupt)
        tuning_verdict.add([&](std::ostream& s) {
          s << "tick " << k << ": tuning " << (corrupt ? "corrupted but taken" : "valid refused");
        });
    }

    // Commands from the operator (and an intruder).
    CommandCorruption command_kind = CommandCorruption::kNone;
    int to_send = 1;
    if (command_mode == 1)
      to_send = 0;
    else if (command_mode == 2)
      to_send = 1 + gen.pick(10);
    else if (command_mode == 3)
      to_send = gen.chance(0.5) ? 1 : 0;
    for (int c = 0; c < to_send; ++c) {
      Eigen::Vector3d position_m = home_in_torso.translation();
      Eigen::Vector3d rotation_vector;
      for (int i = 0; i < 3; ++i) {
        position_m[i] += amplitude_m[i] * std::sin(2.0 * M_PI * frequency_hz[i] * t_s);
        rotation_vector[i] =
            rotation_amplitude_rad * std::sin(2.0 * M_PI * frequency_hz[(i + 1) % 3] * t_s);
      }
      const double angle = rotation_vector.norm();
      const Eigen::Quaterniond orientation =
          (angle > 1e-12 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation_vector / angle))
                         : Eigen::Quaterniond::Identity()) *
          home_orientation;
      const std::int64_t latency_ns = gen.pick(4) * kMs;
      PoseCommand command =
          avatar_test::makeCommand(position_m, orientation, now_ns - latency_ns, ++sequence);
      if (command_mode == 4 && gen.chance(0.3)) {
        command.publisher_id = FixedName("/intruder");
        command.sequence = ++intruder_sequence;
      }
      command_kind = CommandCorruption::kNone;
      if (gen.chance(p_command)) {
        command_kind = static_cast<CommandCorruption>(
            1 + gen.pick(static_cast<int>(CommandCorruption::kCount) - 1));
        switch (command_kind) {
          case CommandCorruption::kPosition:
            gen.corrupt(command.position_torso_hand_m);
            break;
          case CommandCorruption::kQuaternionValue:
            command.orientation_torso_hand.coeffs()[gen.pick(4)] = gen.badValue();
            break;
          case CommandCorruption::kQuaternionNotUnit:
            command.orientation_torso_hand.coeffs() *=
                gen.oneOf(std::array<double, 6>{{0.5, 0.99, 1.002, 1.5, 3.0, 1e150}});
            break;
          case CommandCorruption::kZeroQuaternion:
            command.orientation_torso_hand.coeffs().setConstant(gen.chance(0.5) ? 0.0 : kDenormal);
            break;
          case CommandCorruption::kWrongFrame:
            command.frame_id = FixedName(gen.oneOf(
                std::array<const char*, 4>{{"world", "", "torso_",
                                            "a/frame/name/that/is/much/longer/than/the/sixty/three/"
                                            "characters/a/fixed/name/keeps"}}));
            break;
          case CommandCorruption::kDuplicateSequence:
            command.sequence = --sequence;
            break;
          case CommandCorruption::kOlderStamp:
            command.stamp_ns = last_command_stamp_ns - (1 + gen.pick(100)) * kMs;
            break;
          case CommandCorruption::kFutureStamp:
            command.stamp_ns = now_ns + static_cast<std::int64_t>(gen.uniform(0.021, 10.0) * 1e9);
            break;
          case CommandCorruption::kSecondPublisher:
            command.publisher_id = FixedName(gen.chance(0.5) ? "/intruder" : "/third");
            break;
          case CommandCorruption::kPublisherCount:
            command.publisher_count = 2 + gen.pick(4);
            break;
          case CommandCorruption::kReorderedSequence:
            command.sequence = sequence > 5 ? sequence - 1 - gen.pick(5) : sequence + 100;
            break;
          case CommandCorruption::kExtremeStamp:
            command.stamp_ns = gen.extremeStamp();
            break;
          case CommandCorruption::kJump:
            command.position_torso_hand_m.x() += 0.5;
            break;
          case CommandCorruption::kFarAway:
            command.position_torso_hand_m.setConstant(gen.chance(0.5) ? 1e6 : -1e6);
            break;
          default:
            break;
        }
      }
      if (command_kind == CommandCorruption::kNone)
        last_command_stamp_ns = command.stamp_ns;
      controller.submitCommand(command);
      ++commands;
      ++inputs;
    }
    // During a silence, now and then the backlog of a link outage: the first command the link
    // buffered, stamped just after the last one that came through (too old once the silence
    // has lasted max_command_age_s).
    if (command_mode == 1 && gen.chance(0.002)) {
      PoseCommand backlog = avatar_test::makeCommand(
          home_in_torso.translation(), home_orientation, last_command_stamp_ns + kMs, ++sequence);
      controller.submitCommand(backlog);
      ++commands;
      ++inputs;
    }

    // The wrist F/T sensor at 1 kHz.
    if (gen.chance(0.9)) {
      ForceTorqueSample sample;
      sample.stamp_ns = now_ns;
      for (int i = 0; i < 6; ++i)
        sample.wrench_in_sensor[i] = gen.uniform(-20.0, 20.0);
      if (gen.chance(p_sensor)) {
        gen.corrupt(sample.wrench_in_sensor);
        if (gen.chance(0.2))
          sample.stamp_ns = gen.extremeStamp();
      }
      controller.submitForceTorque(sample);
      ++sensor_samples;
      ++inputs;
    }

    // The robot state.
    plant::RobotState state = plant->state();
    state.stamp_ns = now_ns;
    state.tau_measured_nm = previous_tau;
    state.external_wrench_in_hand.setZero();
    StateCorruption state_kind = StateCorruption::kNone;
    if (gen.chance(p_state)) {
      state_kind =
          static_cast<StateCorruption>(1 + gen.pick(static_cast<int>(StateCorruption::kCount) - 1));
      switch (state_kind) {
        case StateCorruption::kQ:
          gen.corrupt(state.q_rad);
          break;
        case StateCorruption::kQd:
          gen.corrupt(state.qd_rad_per_s);
          break;
        case StateCorruption::kTauMeasured:
          gen.corrupt(state.tau_measured_nm);
          break;
        case StateCorruption::kWrench:
          gen.corrupt(state.external_wrench_in_hand);
          break;
        case StateCorruption::kDuplicateStamp:
          state.stamp_ns = last_accepted_stamp_ns;
          break;
        case StateCorruption::kOlderStamp:
          state.stamp_ns = last_accepted_stamp_ns - (1 + gen.pick(100)) * kMs;
          break;
        case StateCorruption::kFutureStamp:
          // A robot clock that jumps ahead: the states after it are refused until it is passed.
          state.stamp_ns = now_ns + (1 + gen.pick(20)) * kMs;
          break;
        case StateCorruption::kModeOutOfRange:
          state.mode = static_cast<plant::ArmMode>(gen.chance(0.5) ? -1 : 3 + gen.pick(250));
          break;
        case StateCorruption::kReflexOutOfRange:
          state.reflex = static_cast<plant::ReflexReason>(gen.chance(0.5) ? -1 : 7 + gen.pick(250));
          break;
        case StateCorruption::kIdleMode:
          state.mode = plant::ArmMode::kIdle;
          break;
        case StateCorruption::kHugeFiniteQ:
          state.q_rad[gen.pick(7)] = gen.oneOf(std::array<double, 4>{{1e3, -1e3, 1e300, -1e300}});
          break;
        case StateCorruption::kExtremeStamp:
          // Not the far future (it would stop the controller for good, safely): the past.
          state.stamp_ns = gen.chance(0.5) ? std::numeric_limits<std::int64_t>::min() : 0;
          break;
        case StateCorruption::kDenormalState:
          state.q_rad.setConstant(kDenormal);
          state.qd_rad_per_s.setConstant(-kDenormal);
          break;
        default:
          break;
      }
    }
    // Refused for certain: non-finite joints, an unknown mode or reason, a stamp not newer than
    // the last state taken (a huge finite value may pass the check, to be refused by the model
    // or as a non-finite term, or be clamped).
    const bool expect_refusal =
        ((state_kind == StateCorruption::kQ || state_kind == StateCorruption::kQd) &&
         !(state.q_rad.allFinite() && state.qd_rad_per_s.allFinite())) ||
        state_kind == StateCorruption::kModeOutOfRange ||
        state_kind == StateCorruption::kReflexOutOfRange ||
        (started && (state_kind == StateCorruption::kDuplicateStamp ||
                     state_kind == StateCorruption::kOlderStamp ||
                     state_kind == StateCorruption::kExtremeStamp));
    ++states;
    ++inputs;

    const AvatarArmOutput* out = nullptr;
    try {
      out = &controller.update(state);
    } catch (...) {
      ++exceptions;
      out = &controller.output();
    }
    const Vector7d& tau = out->tau_nm;
    auto describe = [&](std::ostream& s) {
      s << "tick " << k << ", state corruption '" << toString(state_kind) << "', command '"
        << toString(command_kind) << "', status " << toString(out->status) << ", state "
        << toString(out->state) << ", q = " << vectorText(state.q_rad)
        << ", qd = " << vectorText(state.qd_rad_per_s) << ", tau = " << vectorText(tau)
        << ", previous tau = " << vectorText(previous_tau);
    };
    if (!tau.allFinite()) {
      non_finite.add(describe);
    } else {
      if ((tau.cwiseAbs() - effort_nm).maxCoeff() > kTolerance)
        over_limit.add(describe);
      const double step = (tau - previous_tau).cwiseAbs().maxCoeff();
      if (step > max_step_nm + kTolerance)
        over_step.add(describe);
      max_tau_nm = std::max(max_tau_nm, tau.cwiseAbs().maxCoeff());
      max_step_seen_nm = std::max(max_step_seen_nm, step);
    }
    if (expect_refusal) {
      ++must_refuse;
      if (out->status == AvatarArmStatus::kOk)
        not_refused.add(describe);
      else
        ++refused_as_expected;
    }
    const AvatarArmFeedback& fb = controller.feedback();
    if (!fb.sensor_wrench_in_hand.allFinite() || !fb.external_wrench_in_hand.allFinite() ||
        !fb.hand_position_in_torso_m.allFinite() ||
        !fb.hand_orientation_in_torso.coeffs().allFinite())
      bad_feedback.add(describe);
    if (out->status != AvatarArmStatus::kInvalidRobotState) {
      started = true;
      last_accepted_stamp_ns = state.stamp_ns;
    }
    if (out->state == AvatarArmState::kFollowing)
      ++following_ticks;
    const bool following_now =
        out->state == AvatarArmState::kFollowing && out->status == AvatarArmStatus::kOk;
    if (following_now && previous_following) {
      // Over the time the controller stepped (a robot state may stand for several ticks).
      const double dt_s = std::min(
          0.1, std::max(1e-3, static_cast<double>(state.stamp_ns - previous_goal_stamp_ns) * 1e-9));
      const double speed = (out->goal_position_in_base_m - previous_goal).norm() / dt_s;
      max_goal_speed = std::max(max_goal_speed, speed);
      if (speed > goal_speed_bound * (1.0 + 1e-9) + 1e-9)
        goal_too_fast.add(describe);
    }
    previous_following = following_now;
    previous_goal = out->goal_position_in_base_m;
    previous_goal_stamp_ns = state.stamp_ns;
    const FixedName& commander = controller.diagnostics().active_publisher;
    if (commander == FixedName("/intruder") || commander == FixedName("/third"))
      intruder_commands.add(describe);
    previous_tau = tau.allFinite() ? tau : previous_tau;

    plant->step(tau.allFinite() ? tau : Vector7d::Zero());
  }

  const AvatarArmDiagnostics& d = controller.diagnostics();
  const std::uint64_t rejected = d.commands.rejected() + d.invalid_robot_states + d.model_refusals +
                                 d.non_finite_terms + d.sensor_samples_rejected + tunings_refused;
  std::cout << "FIGURE: avatar arm: " << inputs << " inputs (" << states << " robot states, "
            << commands << " commands, " << sensor_samples << " F/T samples, " << tunings
            << " tunings), " << rejected << " rejected, max |tau| " << max_tau_nm
            << " Nm (limits 87/12 Nm), max step " << max_step_seen_nm << " Nm/tick (limit 1 Nm), "
            << following_ticks << " ticks following, " << plant_resets << " plant resets"
            << "; the following goal's top speed " << max_goal_speed << " m/s (bound "
            << goal_speed_bound << "), " << controller.diagnostics().goal_limit_episodes
            << " goal-limiter episodes, " << controller.diagnostics().commands_clamped
            << " commands clamped to the workspace" << std::endl;
  std::cout << "FIGURE: avatar arm rejections: commands";
  for (int s = 1; s < kCommandStatusCount; ++s)
    std::cout << " " << toString(static_cast<CommandStatus>(s)) << "="
              << d.commands.count(static_cast<CommandStatus>(s));
  std::cout << " (accepted " << d.commands.accepted() << ", overwritten unseen "
            << commands - d.commands.accepted() - d.commands.rejected()
            << "); robot states invalid=" << d.invalid_robot_states
            << " model refused=" << d.model_refusals << " non-finite term=" << d.non_finite_terms
            << "; F/T samples rejected=" << d.sensor_samples_rejected
            << "; tunings refused=" << tunings_refused
            << "; safety stops=" << d.safety_stops.total()
            << " recover requests=" << d.recover_requests << std::endl;
  kTotals->inputs += inputs;
  kTotals->rejected += rejected;
  kTotals->max_tau_nm = std::max(kTotals->max_tau_nm, max_tau_nm);
  kTotals->max_step_nm = std::max(kTotals->max_step_nm, max_step_seen_nm);

  EXPECT_EQ(exceptions, 0u);
  EXPECT_EQ(non_finite.count, 0u) << non_finite.first;
  EXPECT_EQ(over_limit.count, 0u) << over_limit.first;
  EXPECT_EQ(over_step.count, 0u) << over_step.first;
  EXPECT_EQ(not_refused.count, 0u) << not_refused.first;
  EXPECT_EQ(bad_feedback.count, 0u) << bad_feedback.first;
  EXPECT_EQ(tuning_verdict.count, 0u) << tuning_verdict.first;
  EXPECT_EQ(refused_as_expected, must_refuse);
  EXPECT_EQ(goal_too_fast.count, 0u) << goal_too_fast.first;
  EXPECT_EQ(intruder_commands.count, 0u) << intruder_commands.first;
  EXPECT_GT(controller.diagnostics().goal_limit_episodes, 0u);  // the limiter was exercised
  EXPECT_GT(controller.diagnostics().commands_clamped, 0u);    // and the box
  // The fuzz reached what it means to test: every rejection reason, and a controller that still
  // follows the valid stream between the corruptions.
  for (int s = 1; s < kCommandStatusCount; ++s)
    EXPECT_GT(d.commands.count(static_cast<CommandStatus>(s)), 0u)
        << toString(static_cast<CommandStatus>(s));
  EXPECT_GT(d.invalid_robot_states, 1000u);
  EXPECT_GT(d.sensor_samples_rejected, 1000u);
  EXPECT_GT(d.commands.accepted(), 50000u);
  EXPECT_GT(following_ticks, static_cast<std::uint64_t>(kAvatarArmTicks / 20));
  EXPECT_GT(d.safety_stops.total(), 0u);
  EXPECT_GE(max_tau_nm, 0.5 * effort_nm[6]);  // the torques were not trivially small
}

// ----------------------------------------------------------------------------------------------
// Operator arm: avatar feedback, robot states and tunings, over a synthetic motion of the arm.

const Vector7d kOperatorHome = (Vector7d() << 0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0).finished();

enum class FeedbackCorruption {
  kNone,
  kFrame,
  kJointCount,
  kWrench,
  kJoints,
  kJointsOutOfRange,
  kWrenchTooLarge,
  kDuplicateSequence,
  kOlderSequence,
  kExtremeStamp,
  kStateOutOfRange,
  kCount
};
const char* toString(FeedbackCorruption c) {
  static const char* kNames[] = {"none",
                                 "frame",
                                 "joint count",
                                 "wrench value",
                                 "joint value",
                                 "joints out of range",
                                 "wrench too large",
                                 "duplicate sequence",
                                 "older sequence",
                                 "extreme stamp",
                                 "state out of range"};
  return kNames[static_cast<int>(c)];
}

enum class OperatorStateCorruption {
  kNone,
  kQ,
  kQd,
  kWrench,
  kDuplicateStamp,
  kOlderStamp,
  kFutureStamp,
  kModeOutOfRange,
  kHugeFiniteQ,
  kExtremeStamp,
  kCount
};
const char* toString(OperatorStateCorruption c) {
  static const char* kNames[] = {"none",
                                 "q",
                                 "qd",
                                 "wrench",
                                 "duplicate stamp",
                                 "older stamp",
                                 "future stamp",
                                 "mode out of range",
                                 "huge finite q",
                                 "extreme stamp"};
  return kNames[static_cast<int>(c)];
}

// A valid tuning drawn within the documented ranges; `corrupt_field` >= 0 replaces one field by
// a value outside them.
OperatorArmTuning drawOperatorTuning(Generator& gen, int corrupt_field, int dft_size) {
  OperatorArmTuning t;
  t.command_gain = gen.uniform(0.0, 10.0);
  t.feedback_gain = gen.uniform(0.0, 10.0);
  t.operator_position_threshold_rad = gen.uniform(0.01, 0.5);
  t.operator_velocity_threshold_rad_per_s = gen.uniform(0.01, 2.0);
  t.operator_limit_gain_scale = gen.uniform(0.0, 10.0);
  t.avatar_position_threshold_rad = gen.uniform(0.01, 0.5);
  t.avatar_velocity_threshold_rad_per_s = gen.uniform(0.01, 2.0);
  t.avatar_limit_gain_scale = gen.uniform(0.0, 10.0);
  t.observer_amplitude_min = gen.uniform(0.0, 400.0);
  t.observer_amplitude_max = gen.uniform(t.observer_amplitude_min + 1.0, 1e6);
  t.observer_fall_time_s = gen.uniform(0.01, 60.0);
  t.observer_rise_time_s = gen.uniform(0.01, 60.0);
  t.observer_bin = 1 + gen.pick(dft_size / 2 - 1);
  t.null_space_stiffness_nm_per_rad = gen.uniform(0.0, 50.0);
  t.feedback_cutoff_hz = gen.chance(0.2) ? 0.0 : gen.uniform(0.1, 100.0);
  if (corrupt_field < 0)
    return t;
  const double bad =
      gen.oneOf(std::array<double, 7>{{kNan, kInf, -kInf, 1e300, -1e300, -1.0, 1e7}});
  switch (corrupt_field) {
    case 0:
      t.command_gain = bad;
      break;
    case 1:
      t.feedback_gain = bad;
      break;
    case 2:
      t.operator_position_threshold_rad = bad;
      break;
    case 3:
      t.operator_velocity_threshold_rad_per_s = bad;
      break;
    case 4:
      t.operator_limit_gain_scale = bad;
      break;
    case 5:
      t.avatar_position_threshold_rad = bad;
      break;
    case 6:
      t.avatar_velocity_threshold_rad_per_s = bad;
      break;
    case 7:
      t.avatar_limit_gain_scale = bad;
      break;
    case 8:
      t.observer_amplitude_min = t.observer_amplitude_max + 1.0;
      break;
    case 9:
      t.observer_amplitude_max = bad;
      break;
    case 10:
      t.observer_fall_time_s = bad;
      break;
    case 11:
      t.observer_rise_time_s = bad;
      break;
    case 12:
      t.observer_bin = gen.chance(0.5) ? 0 : dft_size;
      break;
    case 13:
      t.feedback_cutoff_hz = bad;
      break;
    default:
      t.null_space_stiffness_nm_per_rad = bad;
      break;
  }
  return t;
}

TEST(FuzzControllers, OperatorArmTorqueStaysFiniteWithinEffortAndRateLimitsUnderCorruptedInput) {
  Generator gen(kSeed + 1);
  const plant::ArmModel operator_model = plant::ArmModel::fromFile(
      test::urdfPath("operator.urdf"), "operator/left/link0", "operator/left/hand");
  const plant::ArmModel operator_torso = plant::ArmModel::fromFile(
      test::urdfPath("operator.urdf"), "operator/torso", "operator/left/hand");
  const Eigen::Isometry3d pose_torso_operator_base =
      test::fixedPose(operator_torso, "operator/left/link0");
  const plant::ArmModel avatar_model = plant::ArmModel::fromFile(
      test::urdfPath("avatar.urdf"), "avatar/left/link0", "avatar/left/hand");
  const plant::ArmModel avatar_torso =
      plant::ArmModel::fromFile(test::urdfPath("avatar.urdf"), "avatar/torso", "avatar/left/hand");
  const Eigen::Isometry3d pose_torso_avatar_base =
      test::fixedPose(avatar_torso, "avatar/left/link0");
  OperatorArmControllerParams params;
  params.null_space_q_rad = kOperatorHome;
  OperatorArmController controller(operator_model, pose_torso_operator_base, avatar_model,
                                   pose_torso_avatar_base, kOperatorHome, params);
  const Vector7d effort_nm = controller.operatorModel().effortLimits();
  ASSERT_DOUBLE_EQ(effort_nm[0], 87.0);
  ASSERT_DOUBLE_EQ(effort_nm[6], 12.0);
  const double max_step_nm = params.torque_rate_limit_nm_per_s * params.period_s;
  const Vector7d lower = operator_model.lowerLimits();
  const Vector7d upper = operator_model.upperLimits();
  const Vector7d avatar_lower = avatar_model.lowerLimits();
  const Vector7d avatar_upper = avatar_model.upperLimits();

  std::int64_t now_ns = 0;
  std::int64_t last_accepted_stamp_ns = 0;  // of the robot states that passed the check
  bool started = false;
  std::uint64_t feedback_sequence = 0, other_sequence = 0;
  Vector7d previous_tau = Vector7d::Zero();

  std::uint64_t inputs = 0, states = 0, feedbacks = 0, tunings = 0, tunings_refused = 0;
  std::uint64_t exceptions = 0, ok_ticks = 0, must_refuse = 0, refused_as_expected = 0;
  double max_tau_nm = 0.0, max_step_seen_nm = 0.0;
  Violations non_finite, over_limit, over_step, not_zero, not_refused, bad_pose, tuning_verdict;

  // Segment mix.
  double p_state = 0.0, p_feedback = 0.0;
  int feedback_mode = 0;
  Vector7d centre = kOperatorHome, amplitude = Vector7d::Zero(), frequency = Vector7d::Ones();
  Eigen::Vector3d force_amplitude = Eigen::Vector3d::Zero();
  double force_frequency_hz = 1.0, operator_force_n = 0.0;
  int mode_ticks_left = 0;
  plant::ArmMode episode_mode = plant::ArmMode::kMoving;

  for (int k = 0; k < kOperatorArmTicks; ++k) {
    if (k % kSegmentTicks == 0) {
      p_state = gen.oneOf(std::array<double, 4>{{0.0, 0.002, 0.02, 0.2}});
      p_feedback = gen.oneOf(std::array<double, 4>{{0.0, 0.01, 0.1, 0.5}});
      // 0 steady, 1 silent (timeout fade), 2 lossy, 3 two avatars interleaved.
      feedback_mode = gen.pick(4);
      for (int j = 0; j < 7; ++j) {
        amplitude[j] = gen.uniform(0.0, 0.3);
        frequency[j] = gen.uniform(0.05, 2.0);
      }
      centre = kOperatorHome;
      if (gen.chance(0.3)) {
        // Near or past a joint limit, so the limit avoidance acts.
        const int j = gen.pick(7);
        centre[j] = gen.chance(0.5) ? upper[j] - gen.uniform(-0.05, 0.2)
                                    : lower[j] + gen.uniform(-0.05, 0.2);
      }
      for (int i = 0; i < 3; ++i)
        force_amplitude[i] = gen.uniform(0.0, 40.0);
      // An oscillating contact now and then (the observer's band, 5.9 Hz at bin 3).
      force_frequency_hz = gen.chance(0.3) ? gen.uniform(4.0, 8.0) : gen.uniform(0.1, 2.0);
      operator_force_n = gen.uniform(0.0, 30.0);
      controller.setForceFeedbackEnabled(gen.chance(0.9));
    }
    now_ns += kMs;
    const double t_s = static_cast<double>(now_ns) * 1e-9;

    if (mode_ticks_left == 0 && gen.chance(3e-4)) {
      mode_ticks_left = 20 + gen.pick(1500);
      episode_mode = gen.chance(0.7) ? plant::ArmMode::kReflex : plant::ArmMode::kIdle;
    }
    if (mode_ticks_left > 0)
      --mode_ticks_left;

    if (gen.chance(2e-3)) {
      const bool corrupt = gen.chance(0.6);
      const OperatorArmTuning tuning =
          drawOperatorTuning(gen, corrupt ? gen.pick(15) : -1, params.observer.dft_size);
      ++tunings;
      ++inputs;
      bool thrown = false;
      try {
        controller.submitTuning(tuning);
      } catch (const std::invalid_argument&) {
        thrown = true;
        ++tunings_refused;
      }
      if (thrown != corrupt)
        tuning_verdict.add([&](std::ostream& s) {
          s << "tick " << k << ": tuning " << (corrupt ? "corrupted but taken" : "valid refused");
        });
    }

    // Feedback from the avatar.
    FeedbackCorruption feedback_kind = FeedbackCorruption::kNone;
    const bool send_feedback = feedback_mode != 1 && (feedback_mode != 2 || gen.chance(0.5));
    if (send_feedback) {
      AvatarFeedback f;
      f.frame_id = FixedName("hand");
      const bool other = feedback_mode == 3 && gen.chance(0.3);
      f.sequence = other ? ++other_sequence : ++feedback_sequence;
      f.stamp_ns = now_ns - gen.pick(5) * kMs;
      f.last_command_stamp_ns = f.stamp_ns - 3 * kMs;
      for (int i = 0; i < 3; ++i) {
        f.sensor_wrench_in_hand[i] =
            force_amplitude[i] * std::sin(2.0 * M_PI * force_frequency_hz * t_s + i);
        f.panda_wrench_in_hand[i] = 0.9 * f.sensor_wrench_in_hand[i];
        f.sensor_wrench_in_hand[3 + i] = 0.05 * f.sensor_wrench_in_hand[i];
      }
      f.q_rad = kOperatorHome + 0.2 * Vector7d::Constant(std::sin(t_s));
      f.state = AvatarArmState::kFollowing;
      if (gen.chance(p_feedback)) {
        feedback_kind = static_cast<FeedbackCorruption>(
            1 + gen.pick(static_cast<int>(FeedbackCorruption::kCount) - 1));
        switch (feedback_kind) {
          case FeedbackCorruption::kFrame:
            f.frame_id = FixedName(gen.chance(0.5) ? "torso" : "");
            break;
          case FeedbackCorruption::kJointCount:
            f.joint_count = gen.oneOf(std::array<int, 6>{{0, 6, 8, -1, 1000, 2147483647}});
            break;
          case FeedbackCorruption::kWrench:
            gen.corrupt(f.sensor_wrench_in_hand);
            if (gen.chance(0.5))
              gen.corrupt(f.panda_wrench_in_hand);
            break;
          case FeedbackCorruption::kJoints:
            gen.corrupt(f.q_rad);
            break;
          case FeedbackCorruption::kJointsOutOfRange: {
            const int j = gen.pick(7);
            f.q_rad[j] = gen.chance(0.5) ? avatar_upper[j] + 0.2 : avatar_lower[j] - 0.2;
            break;
          }
          case FeedbackCorruption::kWrenchTooLarge:
            f.sensor_wrench_in_hand[gen.pick(3)] = gen.chance(0.5) ? 600.0 : -1e6;
            break;
          case FeedbackCorruption::kDuplicateSequence:
            f.sequence = feedback_sequence;
            break;
          case FeedbackCorruption::kOlderSequence:
            f.sequence = feedback_sequence > 10 ? feedback_sequence - 1 - gen.pick(10) : 0;
            break;
          case FeedbackCorruption::kExtremeStamp:
            f.stamp_ns = gen.extremeStamp();
            f.last_command_stamp_ns = gen.extremeStamp();
            break;
          case FeedbackCorruption::kStateOutOfRange:
            f.state = static_cast<AvatarArmState>(4 + gen.pick(250));
            break;
          default:
            break;
        }
      }
      controller.submitFeedback(f);
      ++feedbacks;
      ++inputs;
    }

    // The robot state: a synthetic motion, the operator pushing the hand.
    OperatorRobotState state;
    state.stamp_ns = now_ns;
    for (int j = 0; j < 7; ++j) {
      const double w = 2.0 * M_PI * frequency[j];
      state.q_rad[j] = centre[j] + amplitude[j] * std::sin(w * t_s + j);
      state.qd_rad_per_s[j] = amplitude[j] * w * std::cos(w * t_s + j);
    }
    for (int i = 0; i < 6; ++i)
      state.ft_wrench_in_hand[i] =
          (i < 3 ? operator_force_n : 0.1 * operator_force_n) * std::sin(0.7 * t_s + i);
    state.mode = mode_ticks_left > 0 ? episode_mode : plant::ArmMode::kMoving;
    OperatorStateCorruption state_kind = OperatorStateCorruption::kNone;
    if (gen.chance(p_state)) {
      state_kind = static_cast<OperatorStateCorruption>(
          1 + gen.pick(static_cast<int>(OperatorStateCorruption::kCount) - 1));
      switch (state_kind) {
        case OperatorStateCorruption::kQ:
          gen.corrupt(state.q_rad);
          break;
        case OperatorStateCorruption::kQd:
          gen.corrupt(state.qd_rad_per_s);
          break;
        case OperatorStateCorruption::kWrench:
          gen.corrupt(state.ft_wrench_in_hand);
          break;
        case OperatorStateCorruption::kDuplicateStamp:
          state.stamp_ns = last_accepted_stamp_ns;
          break;
        case OperatorStateCorruption::kOlderStamp:
          state.stamp_ns = last_accepted_stamp_ns - (1 + gen.pick(100)) * kMs;
          break;
        case OperatorStateCorruption::kFutureStamp:
          state.stamp_ns = now_ns + (1 + gen.pick(20)) * kMs;
          break;
        case OperatorStateCorruption::kModeOutOfRange:
          state.mode = static_cast<plant::ArmMode>(3 + gen.pick(250));
          break;
        case OperatorStateCorruption::kHugeFiniteQ:
          state.q_rad[gen.pick(7)] = gen.oneOf(std::array<double, 4>{{1e3, -1e3, 1e300, -1e300}});
          break;
        case OperatorStateCorruption::kExtremeStamp:
          state.stamp_ns = gen.chance(0.5) ? std::numeric_limits<std::int64_t>::min() : 0;
          break;
        default:
          break;
      }
    }
    // Refused for certain: non-finite values, stamps not newer than the last (a huge finite
    // value may pass the check and be refused by the model or as a non-finite term).
    const bool finite = state.q_rad.allFinite() && state.qd_rad_per_s.allFinite() &&
                        state.ft_wrench_in_hand.allFinite();
    const bool newer = !started || state.stamp_ns > last_accepted_stamp_ns;
    const bool expect_refusal = !finite || !newer;
    if (finite && newer) {
      started = true;
      last_accepted_stamp_ns = state.stamp_ns;
    }
    ++states;
    ++inputs;

    const OperatorArmOutput* out = nullptr;
    try {
      out = &controller.update(state);
    } catch (...) {
      ++exceptions;
      out = &controller.output();
    }
    const Vector7d& tau = out->tau_nm;
    auto describe = [&](std::ostream& s) {
      s << "tick " << k << ", state corruption '" << toString(state_kind) << "', feedback '"
        << toString(feedback_kind) << "', status " << toString(out->status) << ", mode "
        << static_cast<int>(state.mode) << ", q = " << vectorText(state.q_rad)
        << ", qd = " << vectorText(state.qd_rad_per_s)
        << ", wrench = " << vectorText(state.ft_wrench_in_hand) << ", tau = " << vectorText(tau)
        << ", previous tau = " << vectorText(previous_tau);
    };
    if (!tau.allFinite()) {
      non_finite.add(describe);
    } else {
      if ((tau.cwiseAbs() - effort_nm).maxCoeff() > kTolerance)
        over_limit.add(describe);
      // A robot that does not take torques (ready, reflex) gets zero; from there the rate
      // limit holds again.
      if (out->status == OperatorControllerStatus::kRobotNotMoving) {
        if (tau.cwiseAbs().maxCoeff() != 0.0)
          not_zero.add(describe);
      } else {
        const double step = (tau - previous_tau).cwiseAbs().maxCoeff();
        if (step > max_step_nm + kTolerance)
          over_step.add(describe);
        max_step_seen_nm = std::max(max_step_seen_nm, step);
      }
      max_tau_nm = std::max(max_tau_nm, tau.cwiseAbs().maxCoeff());
    }
    if (expect_refusal) {
      ++must_refuse;
      if (out->status == OperatorControllerStatus::kBadState)
        ++refused_as_expected;
      else
        not_refused.add(describe);
    }
    if (out->pose_command_valid &&
        (!out->pose_command.position_torso_hand_m.allFinite() ||
         !(std::abs(out->pose_command.orientation_torso_hand.norm() - 1.0) < 1e-9)))
      bad_pose.add(describe);
    if (out->status == OperatorControllerStatus::kOk)
      ++ok_ticks;
    previous_tau = tau.allFinite() ? tau : previous_tau;
  }

  const OperatorArmTelemetry& tm = controller.output().telemetry;
  const std::uint64_t rejected =
      tm.bad_states + tm.non_finite_terms + tm.feedback_rejected + tunings_refused;
  std::cout << "FIGURE: operator arm: " << inputs << " inputs (" << states << " robot states, "
            << feedbacks << " feedback samples, " << tunings << " tunings), " << rejected
            << " rejected, max |tau| " << max_tau_nm << " Nm (limits 87/12 Nm), max step "
            << max_step_seen_nm << " Nm/tick (limit " << max_step_nm << " Nm), " << ok_ticks
            << " ticks ok" << std::endl;
  std::cout << "FIGURE: operator arm rejections: robot states bad=" << tm.bad_states
            << " non-finite term=" << tm.non_finite_terms
            << "; feedback rejected=" << tm.feedback_rejected << " (accepted "
            << tm.feedback_accepted << ", overwritten unseen "
            << feedbacks - tm.feedback_accepted - tm.feedback_rejected
            << "), timeouts=" << tm.feedback_timeouts << "; tunings refused=" << tunings_refused
            << "; reflex stops=" << tm.reflex_stops << " recover requests=" << tm.recover_requests
            << "; IK not converged=" << tm.ik_not_converged << std::endl;
  kTotals->inputs += inputs;
  kTotals->rejected += rejected;
  kTotals->max_tau_nm = std::max(kTotals->max_tau_nm, max_tau_nm);
  kTotals->max_step_nm = std::max(kTotals->max_step_nm, max_step_seen_nm);

  EXPECT_EQ(exceptions, 0u);
  EXPECT_EQ(non_finite.count, 0u) << non_finite.first;
  EXPECT_EQ(over_limit.count, 0u) << over_limit.first;
  EXPECT_EQ(over_step.count, 0u) << over_step.first;
  EXPECT_EQ(not_zero.count, 0u) << not_zero.first;
  EXPECT_EQ(not_refused.count, 0u) << not_refused.first;
  EXPECT_EQ(bad_pose.count, 0u) << bad_pose.first;
  EXPECT_EQ(tuning_verdict.count, 0u) << tuning_verdict.first;
  EXPECT_EQ(refused_as_expected, must_refuse);
  EXPECT_GT(tm.bad_states, 1000u);
  EXPECT_GT(tm.feedback_rejected, 1000u);
  EXPECT_GT(tm.feedback_accepted, 100000u);
  EXPECT_GT(tm.feedback_timeouts, 0u);
  EXPECT_GT(ok_ticks, static_cast<std::uint64_t>(kOperatorArmTicks / 2));
  EXPECT_GT(tunings_refused, 0u);
  EXPECT_GT(tunings, tunings_refused);
  EXPECT_GE(max_tau_nm, 0.5 * effort_nm[6]);
}

// ----------------------------------------------------------------------------------------------
// Hands: glove samples and hand states on the avatar (SVH and SIH), brake samples on the
// operator.

GloveVector gloveAt(Generator& gen, double closure) {
  GloveVector g;
  for (int f = 0; f < kGloveFingers; ++f) {
    g[gloveIndex(f, 0)] = f == 0 ? closure : 0.35 * (1.0 - closure);
    for (int j = 1; j < kGloveJointsPerFinger; ++j)
      g[gloveIndex(f, j)] = 1.4 * closure + gen.uniform(-0.05, 0.05);
  }
  return g;
}

enum class GloveCorruption {
  kNone,
  kJointCount,
  kValue,
  kStale,
  kFuture,
  kOutOfOrder,
  kDuplicateStamp,
  kExtremeStamp,
  kExtremeSequence,
  kCount
};
const char* toString(GloveCorruption c) {
  static const char* kNames[] = {
      "none",         "joint count",     "value",         "stale",           "future",
      "out of order", "duplicate stamp", "extreme stamp", "extreme sequence"};
  return kNames[static_cast<int>(c)];
}

struct HandFuzzFigures {
  std::uint64_t inputs = 0;
  std::uint64_t rejected = 0;
  double max_abs_target_rad = 0.0;
};

HandFuzzFigures fuzzAvatarHand(Generator& gen, const HandMapping& mapping, const char* name) {
  AvatarHandController controller(mapping);
  const int n = controller.channels();
  Eigen::VectorXd lower(n), upper(n);
  for (int c = 0; c < n; ++c) {
    lower[c] = mapping.channel(c).lower_rad;
    upper[c] = mapping.channel(c).upper_rad;
  }
  Eigen::VectorXd position = Eigen::VectorXd::Zero(n), current = Eigen::VectorXd::Zero(n);
  // Hand states of a wrong size (dynamic sizes: the hand driver's message).
  const std::array<Eigen::VectorXd, 4> wrong{
      {Eigen::VectorXd::Zero(0), Eigen::VectorXd::Zero(n - 1), Eigen::VectorXd::Zero(n + 1),
       Eigen::VectorXd::Zero(kMaxGloveSampleJoints + 3)}};
  std::array<double, kMaxGloveSampleJoints + 8> raw{};

  std::int64_t now_ns = 1000 * kMs;
  std::int64_t last_stamp_ns = now_ns;
  std::uint64_t sequence = 0;
  std::uint64_t inputs = 0, exceptions = 0, following_ticks = 0, braked_ticks = 0;
  double max_abs_target = 0.0;
  Violations non_finite, out_of_limits, wrong_size, brakes_while_not_following;
  double p_glove = 0.0, p_hand = 0.0, closure_frequency_hz = 1.0;
  int glove_mode = 0;

  for (int k = 0; k < kAvatarHandTicks; ++k) {
    if (k % kSegmentTicks == 0) {
      p_glove = gen.oneOf(std::array<double, 4>{{0.0, 0.01, 0.1, 0.5}});
      p_hand = gen.oneOf(std::array<double, 4>{{0.0, 0.002, 0.02, 0.2}});
      glove_mode = gen.pick(4);  // 0 steady, 1 silent, 2 lossy, 3 bursts of old samples
      closure_frequency_hz = gen.uniform(0.1, 2.0);
    }
    now_ns += kMs;
    const double t_s = static_cast<double>(now_ns) * 1e-9;

    GloveCorruption glove_kind = GloveCorruption::kNone;
    const bool send = glove_mode != 1 && (glove_mode != 2 || gen.chance(0.5));
    if (send) {
      const double closure = 0.5 + 0.5 * std::sin(2.0 * M_PI * closure_frequency_hz * t_s);
      const GloveVector g = gloveAt(gen, closure);
      std::copy(g.data(), g.data() + kGloveJoints, raw.begin());
      std::size_t count = kGloveJoints;
      std::int64_t stamp_ns = now_ns - gen.pick(3) * kMs;
      std::uint64_t seq = ++sequence;
      if (glove_mode == 3 && gen.chance(0.5))
        stamp_ns = now_ns - static_cast<std::int64_t>(gen.uniform(0.06, 2.0) * 1e9);
      if (gen.chance(p_glove)) {
        glove_kind = static_cast<GloveCorruption>(
            1 + gen.pick(static_cast<int>(GloveCorruption::kCount) - 1));
        switch (glove_kind) {
          case GloveCorruption::kJointCount:
            count = gen.oneOf(std::array<std::size_t, 6>{{0, 1, 19, 21, 32, 40}});
            for (std::size_t i = kGloveJoints; i < raw.size(); ++i)
              raw[i] = gen.uniform(-1.0, 1.0);
            break;
          case GloveCorruption::kValue: {
            const int bad = gen.chance(0.1) ? kGloveJoints : 1;
            for (int i = 0; i < bad; ++i)
              raw[static_cast<std::size_t>(bad == 1 ? gen.pick(kGloveJoints) : i)] = gen.badValue();
            break;
          }
          case GloveCorruption::kStale:
            stamp_ns = now_ns - static_cast<std::int64_t>(gen.uniform(0.051, 100.0) * 1e9);
            break;
          case GloveCorruption::kFuture:
            stamp_ns = now_ns + static_cast<std::int64_t>(gen.uniform(0.011, 100.0) * 1e9);
            break;
          case GloveCorruption::kOutOfOrder:
            stamp_ns = last_stamp_ns - (1 + gen.pick(20)) * kMs;
            break;
          case GloveCorruption::kDuplicateStamp:
            stamp_ns = last_stamp_ns;
            seq = sequence;
            break;
          case GloveCorruption::kExtremeStamp:
            stamp_ns = gen.extremeStamp();
            break;
          case GloveCorruption::kExtremeSequence:
            seq = gen.chance(0.5) ? std::numeric_limits<std::uint64_t>::max() : 0;
            break;
          default:
            break;
        }
      }
      GloveSample sample;
      sample.assign(raw.data(), count);
      if (glove_kind == GloveCorruption::kJointCount && gen.chance(0.2))
        sample.joints = gen.chance(0.5) ? -5 : std::numeric_limits<int>::max();
      sample.stamp_ns = stamp_ns;
      sample.sequence = seq;
      last_stamp_ns = std::max(last_stamp_ns, stamp_ns);
      controller.submitGlove(sample);
      ++inputs;
    }

    // The hand's state: a servo that reaches its targets, currents rising as fingers close.
    for (int c = 0; c < n; ++c) {
      position[c] = controller.targets()[c] + gen.uniform(-0.01, 0.01);
      current[c] = gen.uniform(0.0, 0.5);
    }
    const char* hand_kind = "none";
    const Eigen::VectorXd* position_ptr = &position;
    const Eigen::VectorXd* current_ptr = &current;
    if (gen.chance(p_hand)) {
      switch (gen.pick(4)) {
        case 0:
          hand_kind = "position value";
          gen.corrupt(position);
          break;
        case 1:
          hand_kind = "current value";
          gen.corrupt(current);
          break;
        case 2:
          hand_kind = "position size";
          position_ptr = &wrong[static_cast<std::size_t>(gen.pick(4))];
          break;
        default:
          hand_kind = "current size";
          current_ptr = &wrong[static_cast<std::size_t>(gen.pick(4))];
          break;
      }
    }
    ++inputs;

    const Eigen::VectorXd* targets = &controller.targets();
    try {
      targets = &controller.update(now_ns, *position_ptr, *current_ptr);
    } catch (...) {
      ++exceptions;
    }
    auto describe = [&](std::ostream& s) {
      s << name << " tick " << k << ", glove '" << toString(glove_kind) << "', hand '" << hand_kind
        << "', state " << toString(controller.state()) << ", glove sample "
        << vectorText(Eigen::Map<const Eigen::VectorXd>(raw.data(), kGloveJoints)) << ", position "
        << vectorText(*position_ptr) << ", targets " << vectorText(*targets);
    };
    if (targets->size() != n) {
      wrong_size.add(describe);
      continue;
    }
    if (!targets->allFinite()) {
      non_finite.add(describe);
    } else {
      if (((*targets - upper).array() > 0.0).any() || ((lower - *targets).array() > 0.0).any())
        out_of_limits.add(describe);
      max_abs_target = std::max(max_abs_target, targets->cwiseAbs().maxCoeff());
    }
    if (controller.state() != AvatarHandState::kFollowing && controller.brakeMask() != 0u)
      brakes_while_not_following.add(describe);
    if (controller.state() == AvatarHandState::kFollowing)
      ++following_ticks;
    if (controller.brakeMask() != 0u)
      ++braked_ticks;
  }

  const AvatarHandDiagnostics& d = controller.diagnostics();
  std::uint64_t rejected = d.invalid_hand_states;
  for (int s = 1; s < kGloveStatusCount; ++s)
    rejected += d.rejected[static_cast<std::size_t>(s)];
  std::cout << "FIGURE: " << name << " hand: " << inputs << " inputs, " << rejected
            << " rejected (glove";
  for (int s = 1; s < kGloveStatusCount; ++s)
    std::cout << " " << toString(static_cast<GloveStatus>(s)) << "="
              << d.rejected[static_cast<std::size_t>(s)];
  std::cout << "; hand states " << d.invalid_hand_states << "), accepted " << d.accepted
            << ", comm losses " << d.comm_losses << ", max |target| " << max_abs_target << " rad, "
            << following_ticks << " ticks following, " << braked_ticks << " ticks braked"
            << std::endl;

  EXPECT_EQ(exceptions, 0u) << name;
  EXPECT_EQ(wrong_size.count, 0u) << wrong_size.first;
  EXPECT_EQ(non_finite.count, 0u) << non_finite.first;
  EXPECT_EQ(out_of_limits.count, 0u) << out_of_limits.first;
  EXPECT_EQ(brakes_while_not_following.count, 0u) << brakes_while_not_following.first;
  for (int s = 1; s < kGloveStatusCount; ++s)
    EXPECT_GT(d.rejected[static_cast<std::size_t>(s)], 0u)
        << name << " " << toString(static_cast<GloveStatus>(s));
  EXPECT_GT(d.invalid_hand_states, 100u) << name;
  EXPECT_GT(d.comm_losses, 0u) << name;
  EXPECT_GT(following_ticks, static_cast<std::uint64_t>(kAvatarHandTicks / 4)) << name;
  EXPECT_GT(braked_ticks, 0u) << name;
  return {inputs, rejected, max_abs_target};
}

TEST(FuzzControllers, HandTargetsStayFiniteWithinChannelLimitsAndBrakesReleaseUnderCorruptedInput) {
  Generator gen(kSeed + 2);
  const HandFuzzFigures svh = fuzzAvatarHand(gen, svhMapping(), "SVH");
  const HandFuzzFigures sih = fuzzAvatarHand(gen, sihMapping(), "SIH");

  // Operator side: brake samples, stale, future, reordered, extreme; the glove's clock.
  OperatorHandController controller;
  std::int64_t now_ns = 1000 * kMs;
  std::uint64_t inputs = 0, submitted = 0, exceptions = 0, braked_ticks = 0;
  Violations locked_without_fresh, not_last_accepted;
  std::array<bool, kGloveFingers> expected{};
  bool expected_valid = false;
  std::int64_t expected_since_ns = 0;
  double p = 0.0;
  int mode = 0;
  for (int k = 0; k < kOperatorHandTicks; ++k) {
    if (k % kSegmentTicks == 0) {
      p = gen.oneOf(std::array<double, 4>{{0.0, 0.01, 0.1, 0.5}});
      mode = gen.pick(3);  // 0 steady, 1 silent, 2 lossy
    }
    now_ns += kMs;
    const char* kind = "none";
    if (mode != 1 && (mode != 2 || gen.chance(0.3))) {
      BrakeSample sample;
      for (int f = 0; f < kGloveFingers; ++f)
        sample.brake[f] = gen.chance(0.4);
      sample.stamp_ns = now_ns - gen.pick(5) * kMs;
      if (gen.chance(p)) {
        switch (gen.pick(4)) {
          case 0:
            kind = "stale";
            sample.stamp_ns = now_ns - static_cast<std::int64_t>(gen.uniform(0.101, 100.0) * 1e9);
            break;
          case 1:
            kind = "future";
            sample.stamp_ns = now_ns + static_cast<std::int64_t>(gen.uniform(0.0, 100.0) * 1e9);
            break;
          case 2:
            kind = "extreme stamp";
            sample.stamp_ns = gen.extremeStamp();
            break;
          default:
            kind = "duplicate";
            break;
        }
      }
      controller.submitBrakes(sample);
      ++submitted;
      ++inputs;
      // What a sample fresh enough to count must do: be applied as sent.
      if (sample.stamp_ns >= now_ns - 100 * kMs) {
        expected = sample.brake;
        expected_valid = true;
        expected_since_ns = now_ns;
      }
    }
    ++inputs;  // the glove tick itself
    const std::array<bool, kGloveFingers>* brakes = &controller.brakes();
    try {
      brakes = &controller.update(now_ns);
    } catch (...) {
      ++exceptions;
    }
    bool any = false;
    for (bool b : *brakes)
      any = any || b;
    auto describe = [&](std::ostream& s) {
      s << "operator hand tick " << k << ", sample '" << kind << "', fresh " << controller.fresh();
    };
    if (any && !controller.fresh())
      locked_without_fresh.add(describe);
    const bool expect_fresh = expected_valid && now_ns - expected_since_ns <= 100 * kMs;
    if (expect_fresh != controller.fresh() || (expect_fresh && *brakes != expected))
      not_last_accepted.add(describe);
    if (any)
      ++braked_ticks;
  }
  const std::uint64_t operator_rejected = controller.staleSamples();
  std::cout << "FIGURE: operator hand: " << inputs << " inputs (" << submitted
            << " brake samples), " << operator_rejected << " rejected (stale), accepted "
            << controller.acceptedSamples() << ", timeouts " << controller.timeouts() << std::endl;
  std::cout << "FIGURE: hands: " << svh.inputs + sih.inputs + inputs << " inputs, "
            << svh.rejected + sih.rejected + operator_rejected << " rejected, max |target| "
            << std::max(svh.max_abs_target_rad, sih.max_abs_target_rad) << " rad" << std::endl;
  kTotals->inputs += svh.inputs + sih.inputs + inputs;
  kTotals->rejected += svh.rejected + sih.rejected + operator_rejected;
  kTotals->max_target_rad =
      std::max({kTotals->max_target_rad, svh.max_abs_target_rad, sih.max_abs_target_rad});
  EXPECT_EQ(exceptions, 0u);
  EXPECT_EQ(locked_without_fresh.count, 0u) << locked_without_fresh.first;
  EXPECT_EQ(not_last_accepted.count, 0u) << not_last_accepted.first;
  EXPECT_GT(controller.staleSamples(), 100u);
  EXPECT_GT(controller.timeouts(), 0u);
  EXPECT_GT(braked_ticks, static_cast<std::uint64_t>(kOperatorHandTicks / 4));
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
