// Avatar hand controller: mapping, rejection of bad glove samples with the hand holding, the
// communication-loss hold with all brakes released, brakes with hysteresis; the operator side's
// brake watchdog.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "allocation_counter.h"
#include "avatar_telemanip/control/avatar_hand_controller.h"
#include "avatar_telemanip/control/operator_hand_controller.h"
#include "hand_mappings.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::int64_t kMs = 1000000;  // [ns]

GloveVector gloveAt(double closure) {
  // Flexion joints closed by `closure` over the nominal human ranges; abduction at rest.
  GloveVector g = GloveVector::Zero();
  for (int f = 0; f < kGloveFingers; ++f) {
    g[gloveIndex(f, 0)] = f == 0 ? 1.0 * closure : 0.35 * (1.0 - closure);
    g[gloveIndex(f, 1)] = 1.4 * closure;
    g[gloveIndex(f, 2)] = 1.4 * closure;
    g[gloveIndex(f, 3)] = 1.4 * closure;
  }
  return g;
}

GloveSample sampleOf(const GloveVector& g, std::int64_t stamp_ns, std::uint64_t sequence) {
  GloveSample s;
  s.assign(g.data(), kGloveJoints);
  s.stamp_ns = stamp_ns;
  s.sequence = sequence;
  return s;
}

// A hand whose channels sit at their targets, with settable currents.
struct FakeHand {
  explicit FakeHand(int channels)
      : position_rad(Eigen::VectorXd::Zero(channels)), current_a(Eigen::VectorXd::Zero(channels)) {}
  Eigen::VectorXd position_rad;
  Eigen::VectorXd current_a;
};

class AvatarHandControllerTest : public ::testing::Test {
 protected:
  AvatarHandControllerTest() : controller(svhMapping()), hand(controller.channels()) {}

  // One tick at time now_ns; the fingers then reach their targets (a perfect servo).
  const Eigen::VectorXd& tick(bool follow = true) {
    const Eigen::VectorXd& targets = controller.update(now_ns, hand.position_rad, hand.current_a);
    if (follow)
      hand.position_rad = targets;
    now_ns += kMs;
    return targets;
  }
  void send(const GloveVector& g) { controller.submitGlove(sampleOf(g, now_ns, ++sequence)); }

  AvatarHandController controller;
  FakeHand hand;
  std::int64_t now_ns = 1000 * kMs;
  std::uint64_t sequence = 0;
};

TEST_F(AvatarHandControllerTest, FistClosesAndOpenGloveOpensTheSvhAsTheMappingSays) {
  const HandMapping svh = svhMapping();
  EXPECT_EQ(controller.state(), AvatarHandState::kWaiting);
  send(gloveAt(1.0));
  const Eigen::VectorXd closed = tick();
  EXPECT_EQ(controller.state(), AvatarHandState::kFollowing);
  Eigen::VectorXd expected(svh.channels());
  ASSERT_EQ(svh.map(gloveAt(1.0), expected), MapStatus::kOk);
  EXPECT_LT((closed - expected).cwiseAbs().maxCoeff(), 1e-12);
  // A fist: every flexion channel at its upper limit (closed), the fingers together.
  for (const char* name : {"thumb_flexion", "index_distal", "index_proximal", "middle_distal",
                           "middle_proximal", "ring", "pinky"}) {
    const int c = svh.channelIndex(name);
    EXPECT_NEAR(closed[c], svh.channel(c).upper_rad, 1e-9) << name;
  }
  EXPECT_NEAR(closed[svh.channelIndex("finger_spread")], 0.0, 1e-9);
  send(gloveAt(0.0));
  const Eigen::VectorXd open = tick();
  for (const char* name : {"thumb_flexion", "index_distal", "index_proximal", "middle_distal",
                           "middle_proximal", "ring", "pinky", "thumb_opposition"}) {
    EXPECT_NEAR(open[svh.channelIndex(name)], 0.0, 1e-9) << name;
  }
  EXPECT_GT(open[svh.channelIndex("finger_spread")], 0.5);  // open hand: fingers spread
  EXPECT_EQ(controller.diagnostics().accepted, 2u);
}

TEST_F(AvatarHandControllerTest, EachBadSampleIsRejectedCountedByReasonAndTheHandHolds) {
  send(gloveAt(0.5));
  tick();
  const Eigen::VectorXd held = controller.targets();
  const std::int64_t last_stamp = controller.lastAcceptedStampNs();
  ASSERT_GT(held.norm(), 0.5);

  struct Case {
    const char* what;
    GloveSample sample;
    GloveStatus expected;
  };
  std::vector<Case> cases;
  GloveVector closed = gloveAt(1.0);
  GloveSample s;
  s = sampleOf(closed, now_ns, 10);
  s.joints = 19;
  cases.push_back({"19 joints", s, GloveStatus::kWrongJointCount});
  s = sampleOf(closed, now_ns, 11);
  s.joints = 21;
  cases.push_back({"21 joints", s, GloveStatus::kWrongJointCount});
  s = sampleOf(closed, now_ns, 12);
  s.joints = 0;
  cases.push_back({"empty", s, GloveStatus::kWrongJointCount});
  {
    std::vector<double> forty(40, 0.5);  // more than the hand-over keeps
    s.assign(forty.data(), forty.size());
    s.stamp_ns = now_ns;
    s.sequence = 12;
    cases.push_back({"40 joints", s, GloveStatus::kWrongJointCount});
  }
  GloveVector nan = closed;
  nan[7] = kNaN;
  cases.push_back({"NaN", sampleOf(nan, now_ns, 13), GloveStatus::kNonFinite});
  GloveVector inf = closed;
  inf[0] = std::numeric_limits<double>::infinity();
  cases.push_back({"inf", sampleOf(inf, now_ns, 14), GloveStatus::kNonFinite});
  cases.push_back({"stale by 51 ms", sampleOf(closed, now_ns - 51 * kMs, 15), GloveStatus::kStale});
  cases.push_back({"11 ms ahead", sampleOf(closed, now_ns + 11 * kMs, 16), GloveStatus::kFuture});
  cases.push_back(
      {"stamp of the last accepted", sampleOf(closed, last_stamp, 17), GloveStatus::kOutOfOrder});
  cases.push_back({"stamp before the last accepted", sampleOf(closed, last_stamp - kMs, 18),
                   GloveStatus::kOutOfOrder});

  std::array<std::uint64_t, kGloveStatusCount> expected_counts{};
  for (const Case& c : cases) {
    controller.submitGlove(c.sample);
    controller.update(now_ns, hand.position_rad, hand.current_a);  // the same instant
    ++expected_counts[static_cast<int>(c.expected)];
    EXPECT_EQ(controller.lastGloveStatus(), c.expected) << c.what;
    EXPECT_EQ(controller.targets(), held) << c.what << ": the hand holds its last valid target";
    EXPECT_EQ(controller.state(), AvatarHandState::kFollowing) << c.what;
  }
  EXPECT_EQ(controller.diagnostics().rejected, expected_counts);
  EXPECT_EQ(controller.diagnostics().accepted, 1u);
  // A valid sample is taken again at once.
  controller.submitGlove(sampleOf(closed, now_ns, 20));
  tick();
  EXPECT_EQ(controller.lastGloveStatus(), GloveStatus::kOk);
  EXPECT_GT((controller.targets() - held).norm(), 0.5);
  EXPECT_EQ(controller.diagnostics().sequence_gaps, 20u - 1u - 1u);  // 2..19 never accepted
}

// The controller checks at its hand state's stamp; a state handled late (here 30 ms after its
// stamp) must not make a sample stamped at its arrival read as future.
TEST_F(AvatarHandControllerTest, TheFutureIsJudgedFromTheSamplesReceiptWhenThatIsLater) {
  send(gloveAt(0.2));
  tick();
  GloveSample s = sampleOf(gloveAt(0.4), now_ns + 30 * kMs, ++sequence);
  s.receipt_ns = now_ns + 30 * kMs;
  controller.submitGlove(s);
  tick();
  EXPECT_EQ(controller.lastGloveStatus(), GloveStatus::kOk);
  // Stamped beyond the 10 ms tolerance after its own receipt: future.
  s = sampleOf(gloveAt(0.6), now_ns + 42 * kMs, ++sequence);
  s.receipt_ns = now_ns + 31 * kMs;
  controller.submitGlove(s);
  tick();
  EXPECT_EQ(controller.lastGloveStatus(), GloveStatus::kFuture);
  // Without a receipt time, the check's time alone.
  controller.submitGlove(sampleOf(gloveAt(0.6), now_ns + 31 * kMs, ++sequence));
  tick();
  EXPECT_EQ(controller.lastGloveStatus(), GloveStatus::kFuture);
}

TEST_F(AvatarHandControllerTest, CommunicationLossAfter100msHoldsWhereTheHandIsAndReleasesBrakes) {
  const HandMapping svh = svhMapping();
  const int index = svh.channelIndex("index_distal");
  send(gloveAt(0.6));
  tick();
  hand.current_a[index] = 0.5;  // the index presses on an object
  tick();
  ASSERT_TRUE(controller.brakes()[1]);
  // The samples stop. The hand lags (it has not reached the last target when the link drops).
  hand.position_rad *= 0.9;
  int ticks_to_hold = 0;
  while (controller.state() == AvatarHandState::kFollowing && ticks_to_hold < 1000) {
    tick(false);
    ++ticks_to_hold;
  }
  // The last fresh sample came at the first tick (t0); the loop starts at t0 + 2 ms: following
  // up to t0 + 100 ms, holding at t0 + 101 ms.
  EXPECT_EQ(ticks_to_hold, 100);
  EXPECT_EQ(controller.state(), AvatarHandState::kHolding);
  EXPECT_EQ(controller.brakeMask(), 0u);
  EXPECT_LT((controller.targets() - hand.position_rad).cwiseAbs().maxCoeff(), 1e-12)
      << "targets are where the hand is";
  // The targets stay latched while the fingers are pushed, and the brakes stay released however
  // high the current.
  const Eigen::VectorXd latched = controller.targets();
  hand.position_rad.array() += 0.05;
  hand.current_a.setConstant(2.0);
  for (int k = 0; k < 500; ++k)
    tick(false);
  EXPECT_EQ(controller.targets(), latched);
  EXPECT_EQ(controller.brakeMask(), 0u);
  EXPECT_EQ(controller.diagnostics().comm_losses, 1u);
  // Samples again: following, brakes from the currents.
  send(gloveAt(0.2));
  tick();
  EXPECT_EQ(controller.state(), AvatarHandState::kFollowing);
  EXPECT_NE(controller.brakeMask(), 0u);
}

TEST_F(AvatarHandControllerTest, AClockStepBackNeitherLocksOutSamplesNorKeepsALostLinkAlive) {
  for (int k = 0; k < 50; ++k) {
    send(gloveAt(0.3));
    tick();
  }
  ASSERT_EQ(controller.state(), AvatarHandState::kFollowing);
  // The clock steps back 10 s: the next sample, stamped on the stepped clock, is taken at once
  // (not refused as older than the last one until the clock passes the old value).
  now_ns -= 10000 * kMs;
  const std::uint64_t accepted = controller.diagnostics().accepted;
  send(gloveAt(0.5));
  tick();
  EXPECT_EQ(controller.diagnostics().accepted, accepted + 1);
  EXPECT_EQ(controller.diagnostics().clock_steps, 1u);
  EXPECT_EQ(controller.state(), AvatarHandState::kFollowing);
  // Samples stop at a second step back: the link is lost after comm_timeout_s (100 ms), not
  // after the 10 s the clock went back.
  now_ns -= 10000 * kMs;
  int ticks_to_hold = 0;
  while (controller.state() == AvatarHandState::kFollowing && ticks_to_hold < 20000) {
    tick();
    ++ticks_to_hold;
  }
  std::printf("FIGURE: hand watchdog after a 10 s clock step back with the samples stopped: holds "
              "after %d ticks\n", ticks_to_hold);
  EXPECT_EQ(controller.state(), AvatarHandState::kHolding);
  EXPECT_LE(ticks_to_hold, 102);  // 100 ms after the step's tick, which is the last fresh one
  EXPECT_EQ(controller.diagnostics().clock_steps, 2u);
}

TEST_F(AvatarHandControllerTest, StaleSamplesDoNotKeepTheLinkAliveButNonFiniteOnesDo) {
  send(gloveAt(0.4));
  tick();
  const Eigen::VectorXd held = controller.targets();
  // A glove sending NaN for 300 ms: connected, the hand holds its last valid target.
  GloveVector nan = gloveAt(0.9);
  nan[3] = kNaN;
  for (int k = 0; k < 300; ++k) {
    controller.submitGlove(sampleOf(nan, now_ns, ++sequence));
    tick();
  }
  EXPECT_EQ(controller.state(), AvatarHandState::kFollowing);
  EXPECT_EQ(controller.targets(), held);
  EXPECT_EQ(controller.diagnostics().rejected[static_cast<int>(GloveStatus::kNonFinite)], 300u);
  // A link that delivers only old samples (200 ms late): lost after 100 ms.
  int ticks = 0;
  while (controller.state() == AvatarHandState::kFollowing && ticks < 1000) {
    controller.submitGlove(sampleOf(gloveAt(0.9), now_ns - 200 * kMs, ++sequence));
    tick();
    ++ticks;
  }
  EXPECT_EQ(ticks, 101);  // holding once more than 100 ms passed since the last NaN sample
  EXPECT_EQ(controller.state(), AvatarHandState::kHolding);
  EXPECT_LT((controller.targets() - held).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(AvatarHandControllerTest, BrakesSwitchWithHysteresisPerFingerFromTheirChannels) {
  AvatarHandParameters p;
  p.brake_on_current_a = {{0.6, 0.3, 0.3, 0.3, 0.3}};  // the thumb motor is stronger
  p.brake_off_current_a = {{0.4, 0.15, 0.15, 0.15, 0.15}};
  const HandMapping svh = svhMapping();
  AvatarHandController c(svh, p);
  FakeHand h(c.channels());
  std::int64_t t = now_ns;
  auto step = [&](double current, const char* channel) {
    h.current_a.setZero();
    h.current_a[svh.channelIndex(channel)] = current;
    c.submitGlove(sampleOf(gloveAt(0.5), t, static_cast<std::uint64_t>(t / kMs)));
    c.update(t, h.position_rad, h.current_a);
    t += kMs;
    return c.brakeMask();
  };
  // Middle finger: on above 0.3 A, held in the band, off below 0.15 A.
  EXPECT_EQ(step(0.29, "middle_proximal"), 0u);
  EXPECT_EQ(step(0.31, "middle_proximal"), 1u << 2);
  EXPECT_EQ(step(0.20, "middle_proximal"), 1u << 2);
  EXPECT_EQ(step(-0.25, "middle_distal"), 1u << 2);  // either channel, either sign
  EXPECT_EQ(step(0.14, "middle_proximal"), 0u);
  EXPECT_EQ(step(0.25, "middle_proximal"), 0u);  // in the band from below: stays off
  // Thumb: its own thresholds.
  EXPECT_EQ(step(0.5, "thumb_flexion"), 0u);
  EXPECT_EQ(step(0.61, "thumb_opposition"), 1u << 0);
  EXPECT_EQ(step(0.45, "thumb_flexion"), 1u << 0);
  EXPECT_EQ(step(0.39, "thumb_flexion"), 0u);
  // The spread motor switches no brake.
  EXPECT_EQ(step(2.0, "finger_spread"), 0u);
  // SIH: the ring_pinky channel drives both brakes.
  AvatarHandController sih(sihMapping());
  FakeHand hs(sih.channels());
  hs.current_a[4] = 0.4;
  sih.submitGlove(sampleOf(gloveAt(0.5), t, 1));
  sih.update(t, hs.position_rad, hs.current_a);
  EXPECT_EQ(sih.brakeMask(), 0b11000u);
}

TEST_F(AvatarHandControllerTest, InvalidHandStateKeepsTargetsAndIsCounted) {
  send(gloveAt(0.5));
  tick();
  const Eigen::VectorXd held = controller.targets();
  Eigen::VectorXd bad = hand.position_rad;
  bad[2] = kNaN;
  controller.update(now_ns, bad, hand.current_a);
  controller.update(now_ns, Eigen::VectorXd::Zero(5), hand.current_a);
  EXPECT_EQ(controller.diagnostics().invalid_hand_states, 2u);
  EXPECT_EQ(controller.targets(), held);
}

TEST_F(AvatarHandControllerTest, UpdateAndHandOverAllocateNothing) {
  send(gloveAt(0.1));
  tick();
  GloveSample s = sampleOf(gloveAt(0.7), now_ns, 100);
  AvatarHandDiagnostics snapshot;
  test::AllocationCounter counter;
  for (int k = 0; k < 300; ++k) {
    s.stamp_ns = now_ns;
    ++s.sequence;
    s.joints_rad[0] = (k % 7 == 0) ? kNaN : 0.3;
    controller.submitGlove(s);
    hand.current_a.setConstant(0.01 * (k % 50));
    tick();
    controller.readDiagnostics(snapshot);
  }
  for (int k = 0; k < 300; ++k)
    tick();  // communication loss
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(snapshot.ticks, controller.diagnostics().ticks - 300);
}

TEST(AvatarHandParameters, InvalidValuesNameTheParameterAndRange) {
  auto message = [](AvatarHandParameters p) {
    try {
      p.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  AvatarHandParameters p;
  EXPECT_EQ(message(p), "");
  p.comm_timeout_s = 0.0;
  EXPECT_NE(message(p).find("comm_timeout_s"), std::string::npos);
  p = {};
  p.max_sample_age_s = kNaN;
  EXPECT_NE(message(p).find("max_sample_age_s"), std::string::npos);
  p = {};
  p.brake_off_current_a[3] = 0.5;  // above on
  EXPECT_NE(message(p).find("brake_off_current_a[3]"), std::string::npos);
  p = {};
  p.brake_on_current_a[1] = -1.0;
  EXPECT_NE(message(p).find("brake_on_current_a[1]"), std::string::npos);
  p.brake_on_current_a[1] = 0.3;
  EXPECT_THROW(AvatarHandController(svhMapping(), std::vector<int>{0, 1}, p),
               std::invalid_argument);
}

TEST(OperatorHandController, AppliesFreshBrakesAndReleasesStaleOrMissingOnes) {
  OperatorHandController op;
  std::int64_t t = 5000 * kMs;
  EXPECT_EQ(op.update(t), (std::array<bool, 5>{}));  // nothing yet: released
  BrakeSample s;
  s.brake = {{true, true, false, false, true}};
  s.stamp_ns = t - 2 * kMs;  // a little network delay
  op.submitBrakes(s);
  EXPECT_EQ(op.update(t), s.brake);
  // A sample 101 ms old is stale: ignored, the last fresh one still applies.
  BrakeSample old = s;
  old.brake.fill(true);
  old.stamp_ns = t + 10 * kMs - 101 * kMs;
  t += 10 * kMs;
  op.submitBrakes(old);
  EXPECT_EQ(op.update(t), s.brake);
  EXPECT_EQ(op.staleSamples(), 1u);
  // No fresh sample for 100 ms after the last one (at 5000 ms): released at 5101 ms.
  int releases_at_ms = -1;
  for (int ms = 11; ms <= 200; ++ms) {
    t = 5000 * kMs + ms * kMs;
    if (op.update(t) == std::array<bool, 5>{}) {
      releases_at_ms = ms;
      break;
    }
  }
  EXPECT_EQ(releases_at_ms, 101);
  EXPECT_FALSE(op.fresh());
  EXPECT_EQ(op.timeouts(), 1u);
  OperatorHandParameters bad;
  bad.timeout_s = -1.0;
  EXPECT_THROW(OperatorHandController{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
