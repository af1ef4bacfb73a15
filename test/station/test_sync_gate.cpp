// The synchronized plant's gate (station::SyncGate): when the next tick may be stepped, what a
// stalled input or remote plant costs, the first tick's wait, and that a tick allocates nothing.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <stdexcept>

#include "../control/allocation_counter.h"
#include "avatar_telemanip/station/sync_gate.h"

namespace avatar_telemanip {
namespace station {
namespace {

constexpr int kLeft = 0;
constexpr int kRight = 1;

SyncGateParameters parameters(std::int64_t link_delay_ticks = 1) {
  SyncGateParameters p;
  p.timeout_s = 1.0;
  p.start_timeout_s = 60.0;
  p.link_delay_ticks = link_delay_ticks;
  return p;
}

using PerSide = std::array<std::uint64_t, plant::kNumSides>;

/// All of the gate's counters: the missed ticks, the stalls by the arm command and by the hand
/// per side (left, right), and by the remote plant.
void expectCounters(const SyncGate& gate,
                    std::uint64_t missed_ticks,
                    const PerSide& arm,
                    const PerSide& hand,
                    std::uint64_t remote) {
  const SyncGate::Counters& c = gate.counters();
  EXPECT_EQ(c.missed_ticks, missed_ticks);
  EXPECT_EQ(c.stalled_arm, arm);
  EXPECT_EQ(c.stalled_hand, hand);
  EXPECT_EQ(c.stalled_remote, remote);
}

/// Drives a gate as the plant does: a step at a wall time, the states out, the answers taken.
class Plant {
 public:
  explicit Plant(const SyncGateParameters& p) : gate(p, 0.0) {}

  /// Steps tick k at now_s [s] (1 ms stepping and publishing) and takes the answers 1 ms later.
  void step(std::int64_t k, double now_s) {
    gate.stepping(now_s);
    gate.published(k, now_s + 0.001);
    gate.answersTaken(now_s + 0.002);
  }
  /// `input` of `side` answers the states of tick k; whether the next tick may be stepped then.
  bool answer(int side, SyncInput input, std::int64_t k) {
    gate.answered(side, input, k);
    return gate.mayStep();
  }
  /// The remote plant's frames of every tick up to k.
  void remoteUpTo(std::int64_t k) {
    for (std::int64_t t = 0; t <= k; ++t)
      gate.remoteFrame(t);
  }

  SyncGate gate;
};

TEST(SyncGate, TheNextTickWaitsForTheAnswersToBeTakenAndForAnInputOnceItHasAnswered) {
  Plant plant(parameters());
  EXPECT_FALSE(plant.gate.started());
  EXPECT_FALSE(plant.gate.mayStep());
  plant.gate.stepping(0.0);
  plant.gate.published(0, 0.001);
  EXPECT_TRUE(plant.gate.started());
  EXPECT_EQ(plant.gate.pendingTick(), 0);
  plant.gate.remoteFrame(0);
  // Nothing has answered yet (a controller taring its sensor), but the markers have not run.
  EXPECT_TRUE(plant.gate.localReady(0));
  EXPECT_FALSE(plant.gate.mayStep());
  plant.gate.answersTaken(0.002);
  EXPECT_TRUE(plant.gate.mayStep());

  plant.step(1, 0.010);
  plant.gate.remoteFrame(1);
  EXPECT_TRUE(plant.answer(kLeft, SyncInput::kArmCommand, 1));  // the left arm answers from now on
  EXPECT_TRUE(plant.gate.answers(kLeft, SyncInput::kArmCommand, 1));

  plant.step(2, 0.020);
  plant.gate.remoteFrame(2);
  EXPECT_FALSE(plant.gate.localReady(2));
  EXPECT_FALSE(plant.gate.mayStep());
  EXPECT_FALSE(plant.answer(kLeft, SyncInput::kArmCommand, 1));  // an old answer does not do
  EXPECT_FALSE(plant.answer(kRight, SyncInput::kArmCommand, 2));
  EXPECT_TRUE(plant.answer(kLeft, SyncInput::kArmCommand, 2));
  EXPECT_FALSE(plant.gate.answers(kLeft, SyncInput::kArmCommand, 1));

  // Both arms answer now: the right one is waited for too.
  plant.step(3, 0.030);
  plant.gate.remoteFrame(3);
  EXPECT_FALSE(plant.answer(kLeft, SyncInput::kArmCommand, 3));
  EXPECT_TRUE(plant.answer(kRight, SyncInput::kArmCommand, 3));
  EXPECT_FALSE(plant.gate.giveUpStalled(0.033));
}

TEST(SyncGate, EveryKindOfInputOfEitherSideIsWaitedFor) {
  for (const SyncInput input :
       {SyncInput::kArmCommand, SyncInput::kFingerCommand, SyncInput::kGloveBrakes}) {
    for (const int side : {kLeft, kRight}) {
      Plant plant(parameters());
      plant.remoteUpTo(10);
      plant.step(0, 0.0);
      EXPECT_TRUE(plant.answer(side, input, 0));
      plant.step(1, 0.010);
      EXPECT_FALSE(plant.gate.mayStep()) << static_cast<int>(input) << " side " << side;
      EXPECT_TRUE(plant.answer(side, input, 1)) << static_cast<int>(input) << " side " << side;
    }
  }
}

TEST(SyncGate, AStalledInputProceedsAfterTheBoundIsCountedAndNotWaitedForUntilItAnswersAgain) {
  Plant plant(parameters());
  plant.remoteUpTo(100);
  plant.step(0, 10.0);
  plant.gate.answered(kRight, SyncInput::kArmCommand, 0);
  ASSERT_TRUE(plant.answer(kLeft, SyncInput::kArmCommand, 0));
  plant.step(1, 10.010);  // the states of 1 are out at 10.011 s; the right arm does not answer
  EXPECT_FALSE(plant.answer(kLeft, SyncInput::kArmCommand, 1));
  EXPECT_FALSE(plant.gate.giveUpStalled(10.5));
  EXPECT_FALSE(plant.gate.giveUpStalled(11.0105));
  expectCounters(plant.gate, 0, {0, 0}, {0, 0}, 0);
  EXPECT_TRUE(plant.gate.giveUpStalled(11.012));  // timeout_s after the states went out
  expectCounters(plant.gate, 1, {0, 1}, {0, 0}, 0);

  // The next ticks do not wait for the right arm; the left one still counts.
  plant.step(2, 11.011);
  EXPECT_FALSE(plant.gate.mayStep());
  EXPECT_TRUE(plant.answer(kLeft, SyncInput::kArmCommand, 2));
  plant.step(3, 11.020);
  EXPECT_TRUE(plant.answer(kLeft, SyncInput::kArmCommand, 3));

  // It answers again (late, to tick 3): waited for from then on.
  plant.gate.answered(kRight, SyncInput::kArmCommand, 3);
  plant.step(4, 11.030);
  EXPECT_FALSE(plant.answer(kLeft, SyncInput::kArmCommand, 4));
  EXPECT_TRUE(plant.gate.giveUpStalled(12.032));
  expectCounters(plant.gate, 2, {0, 2}, {0, 0}, 0);
}

TEST(SyncGate, AStalledHandCountsOncePerTickForItsFingersAndBrakes) {
  Plant plant(parameters());
  plant.remoteUpTo(10);
  plant.step(0, 0.0);
  plant.gate.answered(kLeft, SyncInput::kFingerCommand, 0);
  plant.gate.answered(kLeft, SyncInput::kGloveBrakes, 0);
  ASSERT_TRUE(plant.answer(kRight, SyncInput::kGloveBrakes, 0));
  plant.step(1, 0.010);
  plant.gate.answered(kRight, SyncInput::kGloveBrakes, 1);
  EXPECT_TRUE(plant.gate.giveUpStalled(1.012));
  expectCounters(plant.gate, 1, {0, 0}, {1, 0}, 0);  // both of the left hand's inputs stalled
  // Neither is waited for until it answers again; the brakes do, the fingers not.
  plant.step(2, 1.011);
  EXPECT_TRUE(plant.answer(kRight, SyncInput::kGloveBrakes, 2));
  plant.gate.answered(kLeft, SyncInput::kGloveBrakes, 2);
  plant.step(3, 1.020);
  EXPECT_FALSE(plant.answer(kRight, SyncInput::kGloveBrakes, 3));
  EXPECT_TRUE(plant.answer(kLeft, SyncInput::kGloveBrakes, 3));
}

TEST(SyncGate, TheRemoteFramesGateTheStepByTheLinkDelay) {
  Plant plant(parameters(3));
  // The states of ticks 1 and 2 need no remote frame (they would answer ticks before 0).
  plant.step(0, 0.0);
  EXPECT_TRUE(plant.gate.mayStep());
  plant.step(1, 0.010);
  EXPECT_TRUE(plant.gate.mayStep());
  // Tick 3 needs the frame of tick 0, tick 4 that of 1.
  plant.step(2, 0.020);
  EXPECT_FALSE(plant.gate.remoteReady(3));
  EXPECT_FALSE(plant.gate.mayStep());
  plant.gate.remoteFrame(0);
  EXPECT_TRUE(plant.gate.mayStep());
  plant.step(3, 0.030);
  EXPECT_FALSE(plant.gate.mayStep());
  // A frame ahead counts for the ticks before it.
  plant.gate.remoteFrame(2);
  EXPECT_TRUE(plant.gate.mayStep());
  EXPECT_TRUE(plant.gate.remoteReady(5));
  EXPECT_FALSE(plant.gate.remoteReady(6));
  plant.gate.remoteFrame(1);  // late: does not move the gate back
  EXPECT_TRUE(plant.gate.remoteReady(5));
  // Local answers and remote frames both.
  plant.gate.answered(kLeft, SyncInput::kArmCommand, 3);
  plant.step(4, 0.040);
  plant.step(5, 0.050);
  EXPECT_FALSE(plant.answer(kLeft, SyncInput::kArmCommand, 5));  // tick 6 needs the frame of 3
  plant.gate.remoteFrame(3);
  EXPECT_TRUE(plant.gate.mayStep());
}

TEST(SyncGate, AStalledRemoteIsGivenUpAfterTheStartBoundThenTheBoundUntilAFrameComes) {
  SyncGateParameters p = parameters(1);
  p.timeout_s = 0.5;
  p.start_timeout_s = 20.0;
  Plant plant(p);
  plant.step(0, 0.0);
  EXPECT_FALSE(plant.gate.mayStep());
  // No frame has come yet (the remote plant may still be starting): the start bound.
  EXPECT_FALSE(plant.gate.giveUpStalled(10.0));
  EXPECT_TRUE(plant.gate.giveUpStalled(20.1));
  expectCounters(plant.gate, 1, {0, 0}, {0, 0}, 1);
  // Given up: not waited for until its next frame comes.
  plant.step(1, 20.2);
  EXPECT_TRUE(plant.gate.mayStep());
  plant.gate.remoteFrame(0);
  plant.step(2, 20.3);
  EXPECT_FALSE(plant.gate.mayStep());  // tick 3 needs the frame of 2
  // After a frame, the bound is timeout_s.
  EXPECT_FALSE(plant.gate.giveUpStalled(20.7));
  EXPECT_TRUE(plant.gate.giveUpStalled(20.9));
  expectCounters(plant.gate, 2, {0, 0}, {0, 0}, 2);
}

TEST(SyncGate, NothingIsGivenUpBeforeTheAnswersAreTakenOrBeforeTheStart) {
  Plant plant(parameters());
  EXPECT_FALSE(plant.gate.giveUpStalled(1000.0));
  plant.gate.stepping(0.0);
  plant.gate.published(0, 0.001);  // the remote plant's frame of 0 never comes
  // The markers have not run: the controllers may still be answering.
  EXPECT_FALSE(plant.gate.giveUpStalled(1000.0));
  plant.gate.answersTaken(1000.0);
  EXPECT_TRUE(plant.gate.giveUpStalled(1000.0));
  expectCounters(plant.gate, 1, {0, 0}, {0, 0}, 1);
}

TEST(SyncGate, TheFirstTickWaitsForTheConnectionsAtMostTheStartTimeout) {
  SyncGateParameters p = parameters();
  p.start_timeout_s = 5.0;
  const SyncGate gate(p, 100.0);
  EXPECT_TRUE(gate.startDue(true, 100.0));
  EXPECT_FALSE(gate.startDue(false, 104.9));
  EXPECT_FALSE(gate.startDue(false, 105.0));
  EXPECT_TRUE(gate.startDue(false, 105.1));
  EXPECT_DOUBLE_EQ(gate.startWaitS(103.5), 3.5);
  EXPECT_FALSE(gate.started());
}

TEST(SyncGate, AStartWithoutTheRemoteDoesNotWaitForItUntilItsFirstFrame) {
  Plant plant(parameters(1));
  plant.gate.giveUpRemote();
  plant.step(0, 0.0);
  EXPECT_TRUE(plant.gate.mayStep());
  plant.step(1, 0.010);
  EXPECT_TRUE(plant.gate.mayStep());
  plant.gate.remoteFrame(0);
  EXPECT_FALSE(plant.gate.mayStep());  // tick 2 needs the frame of 1
  plant.gate.remoteFrame(1);
  EXPECT_TRUE(plant.gate.mayStep());
}

TEST(SyncGate, SumsTheWallTimeOfStepsAnswersAndWaits) {
  SyncGate gate(parameters(), 0.0);
  gate.stepping(1.0);
  gate.published(0, 1.003);
  gate.answersTaken(1.010);
  gate.stepping(1.030);  // 20 ms waiting for the inputs
  gate.published(1, 1.031);
  gate.answersTaken(1.035);
  EXPECT_NEAR(gate.wallTimes().step_s, 0.004, 1e-12);
  EXPECT_NEAR(gate.wallTimes().answer_s, 0.011, 1e-12);
  EXPECT_NEAR(gate.wallTimes().wait_s, 0.020, 1e-12);  // none before the first tick
}

TEST(SyncGate, ATickAllocatesNothing) {
  Plant plant(parameters(2));
  plant.step(0, 0.0);
  const test::AllocationCounter allocations;
  for (std::int64_t k = 1; k < 1000; ++k) {
    const double now_s = 0.001 * static_cast<double>(k);
    for (int side : {kLeft, kRight}) {
      plant.gate.answered(side, SyncInput::kArmCommand, k - 1);
      plant.gate.answered(side, SyncInput::kFingerCommand, k - 1);
    }
    plant.gate.remoteFrame(k - 1);
    ASSERT_TRUE(plant.gate.mayStep());
    ASSERT_FALSE(plant.gate.giveUpStalled(now_s));
    plant.step(k, now_s);
  }
  EXPECT_EQ(allocations.count(), 0);
}

TEST(SyncGateParameters, ALinkDelayBelowOneTickOrABadTimeoutIsRefused) {
  SyncGateParameters p = parameters(0);
  EXPECT_THROW(SyncGate(p, 0.0), std::invalid_argument);
  p = parameters();
  p.timeout_s = 0.0;
  EXPECT_THROW(SyncGate(p, 0.0), std::invalid_argument);
  p = parameters();
  p.start_timeout_s = -1.0;
  EXPECT_THROW(SyncGate(p, 0.0), std::invalid_argument);
  EXPECT_NO_THROW(SyncGate(parameters(), 0.0));
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
