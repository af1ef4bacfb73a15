// Bad commands reaching the avatar arm controller, one test per case: the arm keeps following
// (or holds, where the case says so) and the rejection is counted by its reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "test_avatar_arm_controller_harness.h"

namespace avatar_telemanip {
namespace avatar_test {
namespace {

using control::AvatarArmState;
using control::CommandStatus;
using control::PoseCommand;

constexpr std::int64_t kMs = 1000000;  // [ns]

/// Follows a resting command 2 cm in front of home with a 1 kHz stream, then lets a test
/// replace one command of the stream by a bad one.
class BadCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Eigen::Isometry3d home = loop_.homeInTorso();
    goal_.position_m = home.translation() + Eigen::Vector3d(0.02, 0.0, 0.0);
    goal_.orientation = Eigen::Quaterniond(home.linear());
    while (loop_.time() < 4.0) {
      sendGood();
      loop_.tick(false);
    }
    ASSERT_EQ(loop_.controller().state(), AvatarArmState::kFollowing);
    goal_in_base_ = loop_.controller().output().goal_position_in_base_m;
    hand_ = loop_.handInTorso().translation();
  }

  PoseCommand good() {
    last_good_stamp_ns_ = loop_.plant().stampNs();
    return makeCommand(goal_.position_m, goal_.orientation, last_good_stamp_ns_, ++sequence_);
  }
  void sendGood() { loop_.submit(good()); }

  /// One tick with `bad` in place of the stream's command, then 200 ticks of the good stream;
  /// checks the arm kept following the same goal.
  void injectAndExpectFollowing(const PoseCommand& bad) {
    loop_.submit(bad);
    const control::AvatarArmOutput& out = loop_.tick(false);
    EXPECT_EQ(out.state, AvatarArmState::kFollowing);
    following_throughout_ = out.state == AvatarArmState::kFollowing;
    goal_shift_m_ = (out.goal_position_in_base_m - goal_in_base_).norm();
    EXPECT_LT(goal_shift_m_, 1e-12);
    for (int i = 0; i < 200; ++i) {
      sendGood();
      const control::AvatarArmOutput& o = loop_.tick(false);
      ASSERT_EQ(o.state, AvatarArmState::kFollowing);
      goal_shift_m_ = std::max(goal_shift_m_, (o.goal_position_in_base_m - goal_in_base_).norm());
      ASSERT_LT((o.goal_position_in_base_m - goal_in_base_).norm(), 1e-12);
    }
    hand_moved_m_ = (loop_.handInTorso().translation() - hand_).norm();
    EXPECT_LT(hand_moved_m_, 1e-4);
    EXPECT_TRUE(loop_.controller().output().tau_nm.allFinite());
  }

  /// One line for the acceptance report: how the case was counted and what the arm did.
  void figure(const char* what, CommandStatus reason) const {
    std::printf(
        "FIGURE: bad command, %s: %llu counted as \"%s\" (%llu rejected in all, last rejection "
        "\"%s\"); arm %s, goal moved %.1e m, hand moved %.3f mm\n",
        what, static_cast<unsigned long long>(count(reason)), control::toString(reason),
        static_cast<unsigned long long>(rejected()),
        control::toString(loop_.controller().diagnostics().last_rejection),
        following_throughout_ ? "kept following" : "did not keep following", goal_shift_m_,
        1e3 * hand_moved_m_);
  }

  std::uint64_t count(CommandStatus status) const {
    return loop_.controller().diagnostics().commands.count(status);
  }
  std::uint64_t rejected() const { return loop_.controller().diagnostics().commands.rejected(); }

  Loop loop_;
  TorsoPose goal_;
  Eigen::Vector3d goal_in_base_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand_ = Eigen::Vector3d::Zero();
  std::uint64_t sequence_ = 0;
  std::int64_t last_good_stamp_ns_ = 0;
  // Of the last injectAndExpectFollowing().
  bool following_throughout_ = false;
  double goal_shift_m_ = 0.0;  // [m] largest departure of the goal from the good one
  double hand_moved_m_ = 0.0;  // [m]
};

// A 3 cm step of the command in one tick (below the 5 cm jump threshold, 30 m/s if it were
// motion): nothing is fed forward from it as motion; the goal limiter takes the goal over to it
// on a path within its speed and acceleration bounds, which is what is fed forward. With the
// commands' speed bound lifted (the step differentiated as motion), the feed-forward is still
// bounded by the limiter's bounds.
struct StepResult {
  double peak_speed_m_per_s = 0.0;
  bool followed = true;
  std::uint64_t limit_episodes = 0;
};

StepResult peakSpeedAfterAStep(double max_command_speed_m_per_s) {
  Loop loop("left", [&](control::AvatarArmParameters& p) {
    p.max_command_speed_m_per_s = max_command_speed_m_per_s;
  });
  const Eigen::Isometry3d home = loop.homeInTorso();
  TorsoPose goal;
  goal.position_m = home.translation();
  goal.orientation = Eigen::Quaterniond(home.linear());
  std::uint64_t sequence = 0;
  while (loop.time() < 4.0) {
    loop.submit(makeCommand(goal.position_m, goal.orientation, loop.plant().stampNs(), ++sequence));
    loop.tick(false);
  }
  const std::uint64_t episodes_before = loop.controller().diagnostics().goal_limit_episodes;
  goal.position_m += Eigen::Vector3d(0.0, 0.03, 0.0);
  Eigen::Vector3d previous = loop.handInTorso().translation();
  StepResult r;
  for (int i = 0; i < 1000; ++i) {
    loop.submit(makeCommand(goal.position_m, goal.orientation, loop.plant().stampNs(), ++sequence));
    r.followed = r.followed && loop.tick(false).state == AvatarArmState::kFollowing;
    const Eigen::Vector3d hand = loop.handInTorso().translation();
    r.peak_speed_m_per_s = std::max(r.peak_speed_m_per_s, (hand - previous).norm() / kControlPeriodS);
    previous = hand;
  }
  r.followed = r.followed && (loop.handInTorso().translation() - goal.position_m).norm() < 3e-3;
  r.limit_episodes = loop.controller().diagnostics().goal_limit_episodes - episodes_before;
  return r;
}

TEST(CommandStep, AStepFasterThanAHandIsFollowedWithinTheGoalBounds) {
  const StepResult bounded = peakSpeedAfterAStep(3.0);
  const StepResult unbounded = peakSpeedAfterAStep(100.0);
  std::printf(
      "FIGURE: 3 cm command step: hand peak speed %.3f m/s (the step differentiated as motion: "
      "%.3f m/s); goal limiter episodes %llu / %llu\n",
      bounded.peak_speed_m_per_s, unbounded.peak_speed_m_per_s,
      static_cast<unsigned long long>(bounded.limit_episodes),
      static_cast<unsigned long long>(unbounded.limit_episodes));
  const double bound = 1.1 * control::GoalLimiterParameters{}.catch_up_speed_m_per_s;
  EXPECT_TRUE(bounded.followed) << "the arm did not follow to the step's goal";
  EXPECT_TRUE(unbounded.followed) << "the arm did not follow to the step's goal";
  EXPECT_EQ(bounded.limit_episodes, 1u);
  EXPECT_LT(bounded.peak_speed_m_per_s, bound);
  EXPECT_LT(unbounded.peak_speed_m_per_s, bound);
}

// The operator's robot stalls 5 ms and then runs the ticks it missed back to back: the commands
// of those ticks come in one avatar tick, each one tick of hand motion on, stamped as the
// operator's ticks ran, `stamp_step_ms` apart. Returns the largest task torque [Nm] the
// controller asks for over the 100 ticks that follow (before the output's clamp and rate limit).
double peakTorqueAfterACatchUpBurst(double stamp_step_ms, std::uint64_t* too_close = nullptr) {
  Loop loop("left", [](control::AvatarArmParameters&) {});
  const Eigen::Isometry3d home = loop.homeInTorso();
  const Eigen::Quaterniond orientation(home.linear());
  const double speed_m_per_s = 0.1;
  const double t_move_s = 4.0;
  auto at = [&](double t_s) -> Eigen::Vector3d {
    return home.translation() +
           Eigen::Vector3d(0.0, speed_m_per_s * std::max(0.0, t_s - t_move_s), 0.0);
  };
  std::uint64_t sequence = 0;
  while (loop.time() < t_move_s + 0.5) {
    loop.submit(makeCommand(at(loop.time()), orientation, loop.plant().stampNs(), ++sequence));
    loop.tick(false);
  }
  // The stall: no command for 5 ticks, then the six of ticks t0 .. t0 + 5 ms in one tick, the
  // last stamped now (1 ms apart: stamped t0 .. t0 + 5 ms, as sampled).
  const double t0_s = loop.time();
  for (int i = 0; i < 5; ++i)
    loop.tick(false);
  const std::int64_t now_ns = loop.plant().stampNs();
  const auto step_ns = static_cast<std::int64_t>(stamp_step_ms * 1e6);
  for (int k = 0; k <= 5; ++k) {
    loop.submit(
        makeCommand(at(t0_s + 1e-3 * k), orientation, now_ns - (5 - k) * step_ns, ++sequence));
  }
  double peak_nm = 0.0;
  for (int i = 0; i < 100; ++i) {
    const control::AvatarArmOutput& out = loop.tick(false);
    EXPECT_EQ(out.state, AvatarArmState::kFollowing);
    peak_nm = std::max(peak_nm, out.tau_cmd_nm.cwiseAbs().maxCoeff());
    loop.submit(makeCommand(at(loop.time()), orientation, loop.plant().stampNs(), ++sequence));
  }
  if (too_close != nullptr)
    *too_close = loop.controller().diagnostics().command_stamps_too_close;
  return peak_nm;
}

TEST(CommandStamps, CommandsStampedBackToBackAfterAStallAreNotTakenForAFastHand) {
  const double as_sampled = peakTorqueAfterACatchUpBurst(1.0);
  std::uint64_t too_close = 0;
  const double back_to_back = peakTorqueAfterACatchUpBurst(0.1, &too_close);
  std::printf("FIGURE: the six commands of a 5 ms operator stall in one tick, hand at 0.1 m/s: "
              "largest task torque %.2f Nm stamped 0.1 ms apart, %.2f Nm stamped 1 ms apart "
              "(%llu commands stamped under a tick apart)\n",
              back_to_back, as_sampled, static_cast<unsigned long long>(too_close));
  EXPECT_EQ(too_close, 5u);
  // Differentiated as stamped: 1099 Nm. What is left is the burst's first command, stamped 5.5 ms
  // after the one before for 1 ms of motion, which slows the goal's fed-forward motion for a tick.
  EXPECT_LT(back_to_back, as_sampled + 5.0)
      << "commands stamped back to back were differentiated as a hand ten times as fast";
}

// A link outage of 1 s while the operator's hand moved 5 cm, then the link delivers its buffer
// (the commands of the outage, 1 ms apart) ten per tick before the fresh ones. The controller
// takes the newest command of each tick: those older than max_command_age_s (0.25 s) are refused
// and the arm holds where it stopped; the fade-in starts with the first young enough command and
// runs its 3 s once, to the fresh stream's pose.
TEST(CommandBacklog, AfterAnOutageTheBufferedCommandsAreRefusedAndTheFadeStartsWithTheFresh) {
  Loop loop("left", [](control::AvatarArmParameters&) {});
  const Eigen::Isometry3d home = loop.homeInTorso();
  const Eigen::Quaterniond orientation(home.linear());
  const Eigen::Vector3d start = home.translation();
  std::uint64_t sequence = 0;
  while (loop.time() < 4.0) {
    loop.submit(makeCommand(start, orientation, loop.plant().stampNs(), ++sequence));
    loop.tick(false);
  }
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  const std::int64_t outage_start_ns = loop.plant().stampNs();
  const Eigen::Vector3d moved = start + Eigen::Vector3d(0.0, 0.05, 0.0);
  for (int i = 0; i < 1000; ++i)
    loop.tick(false);
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kHolding);
  const Eigen::Vector3d held = loop.handInTorso().translation();
  int burst_ticks = 0, old_seen = 0, old_ticks = 0, holding_ticks = 0, fading_ticks = 0;
  auto count_state = [&](AvatarArmState st) {
    holding_ticks += st == AvatarArmState::kHolding;
    fading_ticks += st == AvatarArmState::kFadingIn;
  };
  for (int i = 0; i < 1000; i += 10) {
    // Ten per tick: the controller takes and validates each (in order).
    for (int k = 0; k < 10; ++k) {
      loop.submit(makeCommand(start + (i + k) / 999.0 * (moved - start), orientation,
                              outage_start_ns + (i + k) * kMs, ++sequence));
      old_seen += outage_start_ns + (i + k) * kMs < loop.plant().stampNs() - 250 * kMs;
    }
    old_ticks += outage_start_ns + (i + 9) * kMs < loop.plant().stampNs() - 250 * kMs;
    count_state(loop.tick(false).state);
    ++burst_ticks;
  }
  const std::uint64_t too_old =
      loop.controller().diagnostics().commands.count(CommandStatus::kStampTooOld);
  const double drift_m = (loop.handInTorso().translation() - held).norm();
  const int holding_in_burst = holding_ticks;
  int ticks = 0;
  while (loop.controller().state() != AvatarArmState::kFollowing && ticks < 5000) {
    loop.submit(makeCommand(moved, orientation, loop.plant().stampNs(), ++sequence));
    count_state(loop.tick(false).state);
    ++ticks;
  }
  for (int i = 0; i < 1000; ++i) {
    loop.submit(makeCommand(moved, orientation, loop.plant().stampNs(), ++sequence));
    loop.tick(false);
  }
  const double error_m = (loop.handInTorso().translation() - moved).norm();
  std::printf(
      "FIGURE: 1 s outage, then its buffer over %d ticks: %llu refused as older than 0.25 s (of "
      "%d that old), held %d ticks of the burst (%d had no young enough command), hand moved "
      "%.3f mm while held; faded in over %d ticks (nominal 3000, once), then %.2f mm from the "
      "fresh command\n",
      burst_ticks, static_cast<unsigned long long>(too_old), old_seen, holding_in_burst, old_ticks,
      1e3 * drift_m, fading_ticks, 1e3 * error_m);
  EXPECT_EQ(too_old, static_cast<std::uint64_t>(old_seen));
  EXPECT_GE(old_ticks, 75);
  EXPECT_EQ(holding_in_burst, old_ticks);  // held until the first young enough command
  EXPECT_LT(drift_m, 5e-3);
  EXPECT_NEAR(fading_ticks, 3000, 2);
  EXPECT_EQ(loop.controller().diagnostics().fades_started, 2u);  // start-up and this one
  EXPECT_LT(error_m, 3e-3);
}

TEST_F(BadCommandTest, NaNPositionIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.position_torso_hand_m.x() = std::numeric_limits<double>::quiet_NaN();
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kNonFinite), 1u);
  EXPECT_EQ(rejected(), 1u);
  EXPECT_EQ(loop_.controller().diagnostics().last_rejection, CommandStatus::kNonFinite);
  figure("NaN position", CommandStatus::kNonFinite);
}

TEST_F(BadCommandTest, InfiniteQuaternionIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.orientation_torso_hand.x() = std::numeric_limits<double>::infinity();
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kNonFinite), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("infinite quaternion", CommandStatus::kNonFinite);
}

TEST_F(BadCommandTest, QuaternionFarFromUnitIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.orientation_torso_hand.coeffs() *= 1.05;
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kQuaternionNotUnit), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("quaternion norm 1.05", CommandStatus::kQuaternionNotUnit);
}

TEST_F(BadCommandTest, QuaternionSlightlyOffUnitIsNormalisedAndFollowed) {
  PoseCommand slightly_off = good();
  slightly_off.orientation_torso_hand.coeffs() *= 1.0 + 5e-4;
  const std::uint64_t accepted = loop_.controller().diagnostics().commands.accepted();
  injectAndExpectFollowing(slightly_off);
  EXPECT_EQ(rejected(), 0u);
  EXPECT_EQ(loop_.controller().diagnostics().commands.accepted(), accepted + 201);
  EXPECT_NEAR(loop_.controller().output().goal_orientation_in_base.norm(), 1.0, 1e-12);
  figure("quaternion norm 1.0005 (normalised)", CommandStatus::kAccepted);
}

TEST_F(BadCommandTest, WrongFrameIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.frame_id = control::FixedName("operator/torso");
  bad.position_torso_hand_m.x() += 0.01;  // would move the goal if it were taken
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kWrongFrame), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("wrong frame", CommandStatus::kWrongFrame);
}

TEST_F(BadCommandTest, StampOlderThanTheLastAcceptedIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.stamp_ns = last_good_stamp_ns_ - 2 * kMs;  // an old sample, delivered late
  bad.position_torso_hand_m.y() += 0.01;
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kStampOlderThanLastAccepted), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("stamp 2 ms older than the last accepted", CommandStatus::kStampOlderThanLastAccepted);
}

TEST_F(BadCommandTest, StampInTheFutureIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.stamp_ns += 50 * kMs;  // beyond the 20 ms tolerance
  bad.position_torso_hand_m.z() += 0.01;
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kStampInFuture), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("stamp 50 ms in the future", CommandStatus::kStampInFuture);
}

TEST_F(BadCommandTest, DuplicateSequenceIsRejectedCountedAndTheArmKeepsFollowing) {
  PoseCommand bad = good();
  bad.sequence = sequence_ - 1;  // the last accepted command's number
  bad.position_torso_hand_m.x() -= 0.01;
  injectAndExpectFollowing(bad);
  EXPECT_EQ(count(CommandStatus::kDuplicateSequence), 1u);
  EXPECT_EQ(rejected(), 1u);
  figure("duplicate sequence", CommandStatus::kDuplicateSequence);
}

// Bad commands do not keep the stream alive: a stream of only future-stamped commands makes
// the arm hold after the timeout, every one of them counted.
TEST_F(BadCommandTest, AStreamOfOnlyBadCommandsHoldsAfterTheTimeout) {
  int ticks = 0;
  while (loop_.controller().state() == AvatarArmState::kFollowing && ticks < 1000) {
    PoseCommand bad = good();
    bad.stamp_ns += 50 * kMs;
    loop_.submit(bad);
    loop_.tick(false);
    ++ticks;
  }
  EXPECT_EQ(loop_.controller().state(), AvatarArmState::kHolding);
  EXPECT_EQ(ticks, 101);
  EXPECT_EQ(count(CommandStatus::kStampInFuture), 101u);
  std::printf(
      "FIGURE: bad command, a stream of only future stamps: holding after %d ticks (goal 101), "
      "%llu counted as \"%s\"\n",
      ticks, static_cast<unsigned long long>(count(CommandStatus::kStampInFuture)),
      control::toString(CommandStatus::kStampInFuture));
}

// A second publisher on the topic: the arm holds at once and reports it; when the intruder has
// been silent for 1 s the operator's stream is followed again, through the fade.
TEST_F(BadCommandTest, ASecondPublisherMakesTheArmHoldAndIsReportedByName) {
  PoseCommand intruder = good();
  intruder.publisher_id = control::FixedName("/rogue_teleop");
  intruder.position_torso_hand_m.x() += 0.05;
  loop_.submit(intruder);
  const control::AvatarArmOutput& out = loop_.tick(false);
  EXPECT_EQ(out.state, AvatarArmState::kHolding);
  const control::AvatarArmDiagnostics& d = loop_.controller().diagnostics();
  EXPECT_TRUE(d.publisher_conflict);
  EXPECT_STREQ(d.other_publisher.c_str(), "/rogue_teleop");
  EXPECT_STREQ(d.active_publisher.c_str(), "/operator");
  EXPECT_EQ(count(CommandStatus::kMultiplePublishers), 1u);
  // The operator goes on; the arm holds for the 1 s the intruder needs to count as gone.
  int held_ticks = 0;
  while (loop_.controller().state() == AvatarArmState::kHolding && held_ticks < 5000) {
    sendGood();
    loop_.tick(false);
    ++held_ticks;
  }
  EXPECT_EQ(held_ticks, 1001);
  EXPECT_EQ(loop_.controller().state(), AvatarArmState::kFadingIn);
  EXPECT_FALSE(loop_.controller().diagnostics().publisher_conflict);
  EXPECT_EQ(count(CommandStatus::kMultiplePublishers), 1001u);
  EXPECT_LT((loop_.handInTorso().translation() - hand_).norm(), 0.002);
  EXPECT_EQ(loop_.controller().diagnostics().command_timeouts, 0u);
  std::printf(
      "FIGURE: bad command, a second publisher \"%s\": holding at once, %d ticks until it "
      "counted as gone (goal 1001), %llu counted as \"%s\", hand moved %.3f mm (goal < 2 mm)\n",
      d.other_publisher.c_str(), held_ticks,
      static_cast<unsigned long long>(count(CommandStatus::kMultiplePublishers)),
      control::toString(CommandStatus::kMultiplePublishers),
      1e3 * (loop_.handInTorso().translation() - hand_).norm());
}

TEST_F(BadCommandTest, ASubscriberReportingTwoPublishersMakesTheArmHold) {
  PoseCommand c = good();
  c.publisher_count = 2;
  loop_.submit(c);
  EXPECT_EQ(loop_.tick(false).state, AvatarArmState::kHolding);
  EXPECT_EQ(count(CommandStatus::kMultiplePublishers), 1u);
  sendGood();
  EXPECT_EQ(loop_.tick(false).state, AvatarArmState::kFadingIn);
}

// Two free-running 1 kHz clocks (the operator's robot and the avatar's) deliver two commands
// within one avatar tick now and then: both are taken, in order, and the torque follows the newer.
class CommandsPerTickTest : public BadCommandTest {};

TEST_F(CommandsPerTickTest, TwoCommandsInOneTickAreBothTakenAndTheGoalIsTheNewer) {
  const std::uint64_t accepted_before = loop_.controller().diagnostics().commands.accepted();
  const Eigen::Vector3d step(0.0, 0.0, 0.001);  // 1 m/s over the tick: within the goal limiter's pass
  loop_.submit(makeCommand(goal_.position_m + 0.5 * step, goal_.orientation,
                           loop_.plant().stampNs() - kMs / 2, ++sequence_));
  loop_.submit(makeCommand(goal_.position_m + step, goal_.orientation, loop_.plant().stampNs(),
                           ++sequence_));
  const control::AvatarArmOutput& out = loop_.tick(false);
  const control::AvatarArmDiagnostics& d = loop_.controller().diagnostics();
  EXPECT_EQ(d.commands.accepted() - accepted_before, 2u);
  EXPECT_EQ(d.commands_superseded, 1u);
  EXPECT_EQ(out.state, AvatarArmState::kFollowing);
  EXPECT_NEAR((out.goal_position_in_base_m - goal_in_base_).norm(), step.norm(), 1e-9)
      << "the goal is the newer command's";
  std::printf("FIGURE: two commands in one tick: %llu accepted, %llu superseded, goal moved "
              "%.3f mm (the newer command's 1 mm)\n",
              static_cast<unsigned long long>(d.commands.accepted() - accepted_before),
              static_cast<unsigned long long>(d.commands_superseded),
              1e3 * (out.goal_position_in_base_m - goal_in_base_).norm());
}

TEST_F(CommandsPerTickTest, AGlitchBetweenTwoCommandsOfOneTickIsStillSeenByTheJumpCheck) {
  // Newest-only, an 8 cm glitch followed in the same tick by the steady command would never be
  // seen; taken in order, the jump to it (beyond jump_threshold 5 cm) is, and the arm fades
  // again instead of following it as motion.
  const control::AvatarArmDiagnostics& d = loop_.controller().diagnostics();
  const std::uint64_t accepted_before = d.commands.accepted();
  const std::uint64_t jumps_before = d.goal_jumps;
  loop_.submit(makeCommand(goal_.position_m + Eigen::Vector3d(0.08, 0.0, 0.0), goal_.orientation,
                           loop_.plant().stampNs() - kMs / 2, ++sequence_));
  loop_.submit(good());
  loop_.tick(false);
  EXPECT_EQ(loop_.controller().diagnostics().commands.accepted() - accepted_before, 2u);
  EXPECT_EQ(loop_.controller().diagnostics().goal_jumps - jumps_before, 1u);
  EXPECT_EQ(loop_.controller().state(), AvatarArmState::kFadingIn);
}

TEST_F(CommandsPerTickTest, AFullQueueRefusesTheNewestAndCountsIt) {
  const std::size_t n = control::AvatarArmController::kCommandQueue + 8;
  std::size_t refused = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!loop_.controller().submitCommand(good()))
      ++refused;
  }
  loop_.tick(false);
  EXPECT_EQ(refused, 8u);
  EXPECT_EQ(loop_.controller().diagnostics().commands_overflowed, 8u);
}

}  // namespace
}  // namespace avatar_test
}  // namespace avatar_telemanip
