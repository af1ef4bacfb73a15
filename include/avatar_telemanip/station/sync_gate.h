// When a station plant in the synchronized mode may step its next tick (ROS-free; DESIGN.md,
// Time): the bookkeeping of the inputs one step waits for, apart from the messages that carry
// them, so the rule is tested without ROS.
//
// After the states of tick k are published (published()), tick k + 1 may be stepped once
//  - the station's controllers have answered them: the gate is closed (answersTaken(), the
//    plant's markers ran) and every input that is waited for (per side the arm command, the
//    finger command and the glove brakes) has last answered tick k;
//  - the remote plant's frames have come up to tick k + 1 - link_delay_ticks.
// An input is waited for once it has answered (a controller taring its F/T sensor does not
// answer yet). One that has not answered within timeout_s of wall time after the states went
// out is given up (giveUpStalled()): the step proceeds as a missed tick, counted per input, and
// that input is not waited for again until it answers again. The remote plant likewise, with
// start_timeout_s as the bound until its first frame came. The first tick waits for the
// connections, at most start_timeout_s from the gate's construction (startDue()).
//
// Time: the caller passes wall-clock time as seconds from any fixed origin; nothing here reads
// a clock. The gate also sums where the wall time of a tick goes (stepping and publishing, the
// controllers answering, waiting for the inputs).
//
// Real time: no call allocates. Threading: not thread-safe; one thread (the plant's callback
// queue) calls everything.
#pragma once

#include <array>
#include <cstdint>

#include "avatar_telemanip/plant/side.h"

namespace avatar_telemanip {
namespace station {

/// What a plant's step waits for per side: the arm controller's torque command (answering
/// ArmState.tick), the hand controller's finger targets (avatar) and the glove controller's
/// brakes (operator), the latter two answering the stamp of the states they were computed from.
enum class SyncInput : int { kArmCommand = 0, kFingerCommand = 1, kGloveBrakes = 2 };
constexpr int kNumSyncInputs = 3;

struct SyncGateParameters {
  double timeout_s = 1.0;         // [s] wall clock after which a stalled input is given up
  double start_timeout_s = 60.0;  // [s] wall clock: the first tick's wait, the remote's first
  // [ticks] the remote plant's frame answering tick k is handed over at tick k + delay; at least
  // 1, since a frame reaches the other station with its next states at the earliest.
  std::int64_t link_delay_ticks = 1;

  /// Throws std::invalid_argument naming the field and its range.
  void validate() const;
};

class SyncGate {
 public:
  struct Counters {
    std::uint64_t missed_ticks = 0;  // ticks that proceeded without every input
    std::array<std::uint64_t, plant::kNumSides> stalled_arm{};   // by the arm command
    std::array<std::uint64_t, plant::kNumSides> stalled_hand{};  // by finger command or brakes
    std::uint64_t stalled_remote = 0;                            // by the remote plant's frames
  };
  /// Wall time summed over the ticks [s].
  struct WallTimes {
    double step_s = 0.0;    // stepping and publishing
    double answer_s = 0.0;  // from the states out to the controllers' answers taken
    double wait_s = 0.0;    // from the answers taken to the next step (waiting for inputs)
  };

  /// A gate before the first tick, with default parameters, created at time 0.
  SyncGate();
  /// now_s [s]: the time the first tick's start timeout runs from. Throws std::invalid_argument
  /// for invalid parameters.
  SyncGate(const SyncGateParameters& parameters, double now_s);

  const SyncGateParameters& parameters() const { return parameters_; }
  const Counters& counters() const { return counters_; }
  const WallTimes& wallTimes() const { return wall_; }

  // --- what arrives ----------------------------------------------------------------------------
  /// `input` of `side` answered the states of `tick`; from now on it is waited for.
  void answered(int side, SyncInput input, std::int64_t tick);
  /// Whether the latest answer of `input` of `side` answers the states of `tick`.
  bool answers(int side, SyncInput input, std::int64_t tick) const;
  /// The remote plant's frame of `tick` came; the remote is waited for again.
  void remoteFrame(std::int64_t tick);
  /// The remote plant is not waited for until its next frame comes (a start without it).
  void giveUpRemote() { remote_lost_ = true; }

  // --- the phases of a tick --------------------------------------------------------------------
  /// A step begins at now_s [s].
  void stepping(double now_s);
  /// The states of `tick` are out at now_s [s]: their answers are awaited.
  void published(std::int64_t tick, double now_s);
  /// Every answer the controllers gave to the pending states has been taken, at now_s [s].
  void answersTaken(double now_s);

  // --- decisions -------------------------------------------------------------------------------
  /// Whether the first tick has been stepped.
  bool started() const { return pending_tick_ >= 0; }
  /// The tick whose states are out; -1 before the start.
  std::int64_t pendingTick() const { return pending_tick_; }
  /// Whether the first tick may be stepped at now_s [s]: when everything is connected, or when
  /// start_timeout_s has passed since construction without.
  bool startDue(bool connected, double now_s) const;
  /// How long the first tick has waited at now_s [s].
  double startWaitS(double now_s) const { return now_s - created_s_; }
  /// Whether every input that is waited for has answered the states of tick k.
  bool localReady(std::int64_t k) const;
  /// Whether the remote frames the states of tick `next` need have come (or the remote is given
  /// up).
  bool remoteReady(std::int64_t next) const;
  /// Whether tick pendingTick() + 1 may be stepped now: the answers to the pending states taken,
  /// the local inputs and the remote frames there.
  bool mayStep() const;
  /// At now_s [s]: when the answers to the pending states are taken and the bound has passed
  /// since they went out, gives up what did not come (counted, not waited for until it answers
  /// again) and returns true: the next tick proceeds as a missed tick. False otherwise.
  bool giveUpStalled(double now_s);

 private:
  // An input is waited for once it has answered and until it stalled.
  struct Input {
    std::int64_t tick = -1;  // the states its latest answer answers
    bool answered = false;
    bool lost = false;
    bool waitedFor() const { return answered && !lost; }
  };
  const Input& input(int side, SyncInput which) const {
    return inputs_[static_cast<std::size_t>(side)][static_cast<std::size_t>(which)];
  }
  Input& input(int side, SyncInput which) {
    return inputs_[static_cast<std::size_t>(side)][static_cast<std::size_t>(which)];
  }
  /// Whether `which` of `side` is waited for and has not answered the states of tick k.
  bool missing(int side, SyncInput which, std::int64_t k) const;

  SyncGateParameters parameters_;
  std::array<std::array<Input, kNumSyncInputs>, plant::kNumSides> inputs_{};
  std::int64_t remote_received_tick_ = -1;  // the latest remote frame's tick
  bool remote_lost_ = false;                // given up: not waited for until a frame comes
  std::int64_t pending_tick_ = -1;
  bool closed_ = false;           // the answers to the pending states are taken
  double created_s_ = 0.0;        // [s]
  double step_started_s_ = 0.0;   // [s]
  double waiting_since_s_ = 0.0;  // [s] the pending states went out
  double closed_at_s_ = 0.0;      // [s] their answers were taken
  Counters counters_;
  WallTimes wall_;
};

}  // namespace station
}  // namespace avatar_telemanip
