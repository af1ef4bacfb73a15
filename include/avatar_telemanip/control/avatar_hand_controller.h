// Avatar hand controller (paper section 4.2; ROS-free): glove readings from the operator in,
// finger channel targets for the robot hand and per-finger glove brake states out.
//
// Each tick (update(), called with every hand state, 1 kHz):
//  1. the newest glove sample handed over by submitGlove() (wait-free, any one producer
//     thread) is checked: 20 joints, all finite, stamp not older than max_sample_age_s behind
//     the hand's clock, not more than future_stamp_tolerance_s ahead of it, and later than the
//     last accepted one. A rejected sample is counted by reason and changes nothing: the hand
//     holds its last valid target;
//  2. an accepted sample is mapped (HandMapping) to the channel targets;
//  3. the channel currents switch the per-finger brakes (HandBrakes, hysteresis);
//  4. communication loss: when no sample with a fresh, in-order stamp arrived for
//     comm_timeout_s (a glove that sends readings, even bad ones, is still connected; a link
//     that delivers only old samples is not), the hand holds where it is (each target latched
//     to the channel's position at that instant: no opening, no closing) and every brake is
//     released until samples come again. Before the first sample the hand holds likewise.
//
// Threading: one thread calls submitGlove() (the subscriber), one calls update() (the hand's
// state loop), one may call readDiagnostics(). Real time: submitGlove(), update() and
// readDiagnostics() allocate nothing, take no lock and build no string.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "avatar_telemanip/control/finger_brake.h"
#include "avatar_telemanip/control/hand_mapping.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/control/station_contract.h"

namespace avatar_telemanip {
namespace control {

/// Largest glove message the hand-over keeps; longer ones are rejected as a wrong joint count.

enum class GloveStatus {
  kOk,
  kWrongJointCount,  // not 20 readings
  kNonFinite,        // a NaN or inf reading
  kStale,            // stamp older than max_sample_age_s behind the hand's clock
  kFuture,           // stamp more than future_stamp_tolerance_s ahead of the hand's clock
  kOutOfOrder,       // stamp not later than the last accepted sample's
};
constexpr int kGloveStatusCount = 6;
const char* toString(GloveStatus status);

enum class AvatarHandState {
  kWaiting,    // no glove sample yet: holding where the hand is
  kFollowing,  // mapping the operator's glove
  kHolding,    // communication lost: holding where the hand was, brakes released
};
const char* toString(AvatarHandState state);

struct AvatarHandParameters {
  double comm_timeout_s = 0.1;             // [s] no fresh glove sample -> hold, (0, 10]
  double max_sample_age_s = 0.05;          // [s] older samples are stale, (0, 10]
  double future_stamp_tolerance_s = 0.01;  // [s] clock offset accepted, [0, 1]
  // Per-finger brake thresholds on the motor current (thumb, index, middle, ring, pinky) [A]:
  // on above brake_on_current_a, off below brake_off_current_a (hysteresis).
  std::array<double, kGloveFingers> brake_on_current_a{{0.3, 0.3, 0.3, 0.3, 0.3}};
  std::array<double, kGloveFingers> brake_off_current_a{{0.15, 0.15, 0.15, 0.15, 0.15}};

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

struct AvatarHandDiagnostics {
  std::uint64_t clock_steps = 0;  // the clock found stepped back behind the glove history
  AvatarHandState state = AvatarHandState::kWaiting;
  std::uint64_t ticks = 0;
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kGloveStatusCount> rejected{};  // by GloveStatus (kOk unused)
  GloveStatus last_status = GloveStatus::kOk;
  std::uint64_t sequence_gaps = 0;        // samples missing between accepted sequences
  std::uint64_t comm_losses = 0;          // transitions to kHolding
  std::uint64_t invalid_hand_states = 0;  // hand positions/currents of wrong size or non-finite
  unsigned brake_mask = 0;                // bit f: brake of finger f on
};

class AvatarHandController {
 public:
  /// Throws std::invalid_argument for invalid parameters.
  AvatarHandController(HandMapping mapping, const AvatarHandParameters& parameters = {});
  /// Explicit brake map: channel_finger[c] = glove finger driven by channel c's current, -1 none.
  AvatarHandController(HandMapping mapping,
                       const std::vector<int>& channel_finger,
                       const AvatarHandParameters& parameters = {});

  const HandMapping& mapping() const { return mapping_; }
  const AvatarHandParameters& parameters() const { return parameters_; }
  int channels() const { return mapping_.channels(); }

  /// Producer side: hands a glove sample to the next update(). Wait-free.
  void submitGlove(const GloveSample& sample) { glove_buffer_.write(sample); }

  /// One tick: the hand's clock [ns], each channel's position [rad] and motor current [A] (in
  /// the mapping's channel order). Returns the targets [rad], one per channel. A hand state of
  /// the wrong size or with a non-finite value keeps the previous targets and brakes.
  const Eigen::VectorXd& update(std::int64_t stamp_ns,
                                const Eigen::Ref<const Eigen::VectorXd>& position_rad,
                                const Eigen::Ref<const Eigen::VectorXd>& current_a);

  const Eigen::VectorXd& targets() const { return targets_rad_; }
  AvatarHandState state() const { return diagnostics_.state; }
  /// Brake states per finger (thumb .. pinky) after the last update().
  std::array<bool, kGloveFingers> brakes() const;
  unsigned brakeMask() const { return diagnostics_.brake_mask; }
  GloveStatus lastGloveStatus() const { return diagnostics_.last_status; }
  /// Stamp of the last accepted glove sample [ns] (0 before the first).
  std::int64_t lastAcceptedStampNs() const { return last_stamp_ns_; }
  const HandBrakes& handBrakes() const { return brakes_; }
  /// Loop thread: the counters after the last update().
  const AvatarHandDiagnostics& diagnostics() const { return diagnostics_; }
  /// Any one other thread: a snapshot of the counters as of a recent update(). Wait-free.
  void readDiagnostics(AvatarHandDiagnostics& out) {
    diagnostics_buffer_.pull();
    out = diagnostics_buffer_.latest();
  }

 private:
  GloveStatus check(const GloveSample& sample, std::int64_t now_ns) const;
  void holdWhereTheHandIs(const Eigen::Ref<const Eigen::VectorXd>& position_rad);

  HandMapping mapping_;
  AvatarHandParameters parameters_;
  HandBrakes brakes_;
  RealtimeBuffer<GloveSample> glove_buffer_;
  RealtimeBuffer<AvatarHandDiagnostics> diagnostics_buffer_;
  AvatarHandDiagnostics diagnostics_;

  Eigen::VectorXd targets_rad_;      // [rad] per channel
  Eigen::VectorXd mapped_rad_;       // scratch [rad]
  bool have_sample_ = false;         // a sample was ever accepted
  bool holding_latched_ = false;     // targets latched at the hand's position
  std::int64_t last_stamp_ns_ = 0;   // last accepted stamp [ns]
  std::uint64_t last_sequence_ = 0;  // last accepted sequence
  std::int64_t last_fresh_ns_ = 0;   // hand clock when a fresh sample last arrived [ns]
  bool ever_fresh_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
