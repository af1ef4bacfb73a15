// PoseCommandValidator: every rejection reason, counted; small quaternion errors normalised;
// one publisher at a time.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/pose_command_validator.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr std::int64_t kMs = 1000000;  // [ns]

PoseCommand command(std::int64_t stamp_ns, std::uint64_t sequence, const char* publisher = "/op") {
  PoseCommand c;
  c.position_torso_hand_m = Eigen::Vector3d(0.4, 0.2, -0.1);
  c.orientation_torso_hand = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  c.frame_id = FixedName("torso");
  c.stamp_ns = stamp_ns;
  c.sequence = sequence;
  c.publisher_id = FixedName(publisher);
  c.publisher_count = 1;
  return c;
}

class ValidatorTest : public ::testing::Test {
 protected:
  // A stream of 10 good commands, 1 ms apart, received at their stamps.
  void SetUp() override {
    for (int i = 0; i < 10; ++i) {
      PoseCommand c = command(now_, ++sequence_);
      ASSERT_EQ(validator_.check(c, now_), CommandStatus::kAccepted);
      now_ += kMs;
    }
  }
  CommandStatus next(PoseCommand c) { return validator_.check(c, now_); }
  PoseCommand good() { return command(now_, ++sequence_); }

  PoseCommandValidator validator_;
  std::int64_t now_ = 1000 * kMs;
  std::uint64_t sequence_ = 0;
};

TEST_F(ValidatorTest, AcceptsAWellFormedStreamAndCountsIt) {
  EXPECT_EQ(validator_.counters().accepted(), 10u);
  EXPECT_EQ(validator_.counters().rejected(), 0u);
  EXPECT_EQ(validator_.lastAcceptedSequence(), 10u);
  EXPECT_EQ(validator_.lastAcceptedStampNs(), 1009 * kMs);
}

TEST_F(ValidatorTest, RejectsNonFinitePositionOrQuaternionAndCountsIt) {
  PoseCommand c = good();
  c.position_torso_hand_m.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(next(c), CommandStatus::kNonFinite);
  c = good();
  c.orientation_torso_hand.w() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(next(c), CommandStatus::kNonFinite);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kNonFinite), 2u);
  EXPECT_EQ(validator_.counters().accepted(), 10u);
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
}

TEST_F(ValidatorTest, NormalisesAQuaternionWithinToleranceOfUnitLength) {
  PoseCommand c = good();
  c.orientation_torso_hand.coeffs() *= 1.0 + 0.9e-3;
  EXPECT_EQ(validator_.check(c, now_), CommandStatus::kAccepted);
  EXPECT_NEAR(c.orientation_torso_hand.norm(), 1.0, 1e-15);
  EXPECT_EQ(validator_.counters().rejected(), 0u);
}

TEST_F(ValidatorTest, RejectsAQuaternionFarFromUnitLengthAndCountsIt) {
  PoseCommand c = good();
  c.orientation_torso_hand.coeffs() *= 1.0 + 1.1e-3;
  EXPECT_EQ(next(c), CommandStatus::kQuaternionNotUnit);
  c = good();
  c.orientation_torso_hand.coeffs().setZero();
  EXPECT_EQ(next(c), CommandStatus::kQuaternionNotUnit);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kQuaternionNotUnit), 2u);
}

TEST_F(ValidatorTest, RejectsAWrongOrOverlongFrameAndCountsIt) {
  PoseCommand c = good();
  c.frame_id = FixedName("avatar/torso");
  EXPECT_EQ(next(c), CommandStatus::kWrongFrame);
  c = good();
  c.frame_id = FixedName("torso" + std::string(100, 'x'));
  EXPECT_TRUE(c.frame_id.truncated());
  EXPECT_EQ(next(c), CommandStatus::kWrongFrame);
  c = good();
  c.frame_id = FixedName("");
  EXPECT_EQ(next(c), CommandStatus::kWrongFrame);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kWrongFrame), 3u);
}

TEST_F(ValidatorTest, RejectsADuplicateSequenceAndCountsIt) {
  PoseCommand c = command(now_, sequence_);  // the sequence of the last accepted command
  EXPECT_EQ(next(c), CommandStatus::kDuplicateSequence);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kDuplicateSequence), 1u);
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
}

TEST_F(ValidatorTest, RejectsAStampOlderThanTheLastAcceptedAndCountsIt) {
  PoseCommand c = command(validator_.lastAcceptedStampNs() - 1, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kStampOlderThanLastAccepted);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kStampOlderThanLastAccepted), 1u);
  // The same stamp with a new sequence number is not older.
  c = command(validator_.lastAcceptedStampNs(), ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
}

TEST_F(ValidatorTest, AClockStepBackIsFollowedAtOnceNotAfterTheClockPassesTheOldValue) {
  // The receiver's clock (and the stamps, one clock) goes back 10 s: the next command, stamped
  // on the stepped clock, is taken at once.
  now_ -= 10000 * kMs;
  const std::uint64_t accepted = validator_.counters().accepted();
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
  EXPECT_EQ(validator_.clockSteps(), 1u);
  EXPECT_EQ(validator_.counters().accepted(), accepted + 1);
  // The order holds again from there.
  PoseCommand late = command(validator_.lastAcceptedStampNs() - 1, ++sequence_);
  EXPECT_EQ(next(late), CommandStatus::kStampOlderThanLastAccepted);
  // A step forward needs nothing: the stamps are newer.
  now_ += 10000 * kMs;
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
  EXPECT_EQ(validator_.clockSteps(), 1u);
  // A far-future stamp is refused and leaves no trace in the history.
  PoseCommand far = command(now_ + 1000000 * kMs, ++sequence_);
  EXPECT_EQ(next(far), CommandStatus::kStampInFuture);
  now_ += kMs;
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
}

TEST_F(ValidatorTest, AnIntruderSeenBeforeAClockStepBackIsGoneAfterTheSilenceNotAfterTheStep) {
  PoseCommand intruder = command(now_, 99, "/intruder");
  EXPECT_EQ(next(intruder), CommandStatus::kMultiplePublishers);
  now_ -= 10000 * kMs;
  // Seen "now" on the stepped clock: the conflict lasts publisher_silence_s from here (without
  // the step's correction it would last the 10 s back as well).
  EXPECT_EQ(next(good()), CommandStatus::kMultiplePublishers);
  EXPECT_EQ(validator_.clockSteps(), 1u);
  now_ += static_cast<std::int64_t>(validator_.parameters().publisher_silence_s * 1e9) + kMs;
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
  EXPECT_FALSE(validator_.publisherConflict());
}

TEST_F(ValidatorTest, RejectsAStampInTheFutureBeyondTheToleranceAndCountsIt) {
  const std::int64_t tolerance_ns = 20 * kMs;  // the default 0.02 s
  PoseCommand c = command(now_ + tolerance_ns + 1, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kStampInFuture);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kStampInFuture), 1u);
  c = command(now_ + tolerance_ns, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
}

// The controller checks at its robot state's stamp; a state handled late (here 50 ms after its
// stamp) must not make a command stamped at its arrival read as future.
TEST_F(ValidatorTest, TheFutureIsJudgedFromTheCommandsReceiptWhenThatIsLater) {
  const std::int64_t tolerance_ns = 20 * kMs;
  // A receipt time before the check's time does not move the check earlier.
  PoseCommand c = command(now_ + tolerance_ns, ++sequence_);
  c.receipt_ns = now_ - 100 * kMs;
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
  // Without one (0), the check's time alone.
  c = command(now_ + 60 * kMs, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kStampInFuture);
  // Received 50 ms after the state the controller checks at, stamped at its arrival: accepted.
  const std::int64_t receipt_ns = now_ + 50 * kMs;
  c = command(receipt_ns, ++sequence_);
  c.receipt_ns = receipt_ns;
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
  // Stamped beyond the tolerance after its own receipt: future.
  c = command(receipt_ns + kMs + tolerance_ns + 1, ++sequence_);
  c.receipt_ns = receipt_ns + kMs;
  EXPECT_EQ(next(c), CommandStatus::kStampInFuture);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kStampInFuture), 2u);
}

// After a link outage the link delivers what it buffered: newer than the last command that came
// through, but from where the operator's hand was up to the outage's length ago.
TEST_F(ValidatorTest, ABacklogOlderThanTheMaximumAgeIsRefusedAndCounted) {
  const std::int64_t last_ns = now_ - kMs;  // the last accepted command's stamp
  now_ += 2000 * kMs;                       // a 2 s outage
  PoseCommand c = command(last_ns + kMs, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kStampTooOld);
  c = command(now_ - 250 * kMs - 1, ++sequence_);  // just over the default 0.25 s
  EXPECT_EQ(next(c), CommandStatus::kStampTooOld);
  EXPECT_EQ(validator_.counters().count(CommandStatus::kStampTooOld), 2u);
  c = command(now_ - 250 * kMs, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
  c = command(now_, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
  // A replay older than the last accepted one is named as that, whatever its age.
  c = command(now_ - 1000 * kMs, ++sequence_);
  EXPECT_EQ(next(c), CommandStatus::kStampOlderThanLastAccepted);
}

TEST_F(ValidatorTest, ASecondPublisherStopsTheStreamUntilItHasBeenSilentFor1s) {
  EXPECT_EQ(next(command(now_, ++sequence_, "/intruder")), CommandStatus::kMultiplePublishers);
  EXPECT_TRUE(validator_.publisherConflict());
  EXPECT_STREQ(validator_.otherPublisher().c_str(), "/intruder");
  EXPECT_STREQ(validator_.activePublisher().c_str(), "/op");
  // The first publisher's commands are refused too while the second one is around.
  int refused = 0;
  for (int i = 0; i < 1000; ++i) {
    now_ += kMs;
    if (next(good()) == CommandStatus::kMultiplePublishers)
      ++refused;
  }
  EXPECT_EQ(refused, 1000);
  // 1 s and 1 ms after the intruder's only command, the stream is the first publisher's again.
  now_ += kMs;
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
  EXPECT_FALSE(validator_.publisherConflict());
  EXPECT_EQ(validator_.counters().count(CommandStatus::kMultiplePublishers), 1001u);
}

TEST_F(ValidatorTest, MoreThanOnePublisherSeenByTheSubscriberIsAConflict) {
  PoseCommand c = good();
  c.publisher_count = 2;
  EXPECT_EQ(next(c), CommandStatus::kMultiplePublishers);
  EXPECT_TRUE(validator_.publisherConflict());
  EXPECT_EQ(next(good()), CommandStatus::kAccepted);
}

TEST_F(ValidatorTest, SilenceHandsNothingOverAnotherPublisherCommandsOnlyAfterAnExplicitHandOver) {
  now_ += 1500 * kMs;  // the operator fell silent
  // An intruder is refused however long the operator has been silent ...
  for (int i = 0; i < 3000; ++i) {
    now_ += kMs;
    ASSERT_EQ(next(command(now_, 1000 + i, "/intruder")), CommandStatus::kMultiplePublishers) << i;
  }
  EXPECT_STREQ(validator_.activePublisher().c_str(), "/op");
  // ... until a person hands the stream over: the next publisher commands, with a fresh history
  // (its counter starts again).
  validator_.handOver();
  now_ += 1500 * kMs;
  PoseCommand c = command(now_, 1, "/operator2");
  EXPECT_EQ(next(c), CommandStatus::kAccepted);
  EXPECT_STREQ(validator_.activePublisher().c_str(), "/operator2");
  EXPECT_FALSE(validator_.publisherConflict());
  EXPECT_EQ(validator_.handOvers(), 1u);
  // The first operator is now the intruder.
  now_ += kMs;
  EXPECT_EQ(next(command(now_, 5000, "/op")), CommandStatus::kMultiplePublishers);
}

TEST(PoseCommandValidatorParameters, ValidateNamesTheBadParameter) {
  PoseCommandValidatorParameters p;
  p.quaternion_norm_tolerance = 0.5;
  try {
    p.validate();
    FAIL() << "accepted a bad tolerance";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("quaternion_norm_tolerance"), std::string::npos);
  }
  p = PoseCommandValidatorParameters();
  p.expected_frame = "";
  EXPECT_THROW(PoseCommandValidator{p}, std::invalid_argument);
  p = PoseCommandValidatorParameters();
  p.max_command_age_s = 0.0;
  try {
    p.validate();
    FAIL() << "accepted a zero maximum age";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_command_age_s"), std::string::npos);
  }
  p = PoseCommandValidatorParameters();
  p.future_stamp_tolerance_s = -1.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(PoseCommandValidatorStatus, EveryStatusHasAName) {
  for (int i = 0; i < kCommandStatusCount; ++i) {
    EXPECT_STRNE(toString(static_cast<CommandStatus>(i)), "unknown");
  }
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
