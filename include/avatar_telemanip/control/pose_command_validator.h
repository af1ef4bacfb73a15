// Checks of a stamped 6-D pose command stream (ROS-free): the part shared by every controller
// that follows an operator's pose.
//
// A command is refused, and counted by reason, when it holds a non-finite value, when its
// quaternion is far from unit length (a small error is normalised instead), when its frame is
// not the expected one, when more than one publisher commands the stream, when it repeats the
// sequence number of the last accepted command, when its stamp is older than the last accepted
// one, when its stamp lies in the future (after its receipt) beyond a tolerance, or when it is
// older than a maximum age (a backlog after a link outage). The stream belongs to one publisher,
// the first seen: another one's commands are refused, and while another one has been seen within
// publisher_silence_s the first one's are refused too (the arm holds: two commanders). The first
// publisher's silence hands nothing over; handOver() does (a person's explicit hand-over), and the
// next publisher seen then commands, with a fresh history.
//
// A step of the clock: when the receiver's clock has gone back behind the history (the last
// accepted stamp, or a publisher last seen, lies ahead of the later of now and the command's
// receipt by more than the future tolerance), the history is of another timeline: the stamp order starts again from the next
// command, the publishers' last-seen times are taken as now, and the step is counted
// (clockSteps()). Commands stamped on the stepped clock are then accepted at once, where they
// would otherwise be refused as older than the last accepted until the clock passed the old
// value.
//
// Real time: check() allocates nothing, takes no lock and builds no string; toString() returns
// a literal for the diagnostics outside the loop. Not thread-safe: one thread calls check().
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "avatar_telemanip/control/fixed_name.h"
#include "avatar_telemanip/control/station_contract.h"

namespace avatar_telemanip {
namespace control {


/// Verdict of PoseCommandValidator::check(); every value but kAccepted is a rejection reason.
enum class CommandStatus : std::uint8_t {
  kAccepted = 0,
  kNonFinite,
  kQuaternionNotUnit,
  kWrongFrame,
  kMultiplePublishers,
  kDuplicateSequence,
  kStampOlderThanLastAccepted,
  kStampInFuture,
  kStampTooOld,  // older than max_command_age_s at its check: a backlog, not the operator now
};
constexpr int kCommandStatusCount = 9;
const char* toString(CommandStatus status);

struct PoseCommandValidatorParameters {
  std::string expected_frame = "torso";     // station-neutral torso frame of the common contract
  double quaternion_norm_tolerance = 1e-3;  // [1] |norm - 1| up to this is normalised
  double future_stamp_tolerance_s = 0.02;   // [s] clock offset allowed between the stations
  /// [s] a command stamped longer ago than this at its check is refused, (0, 10]: what a link
  /// delivers after an outage (the commands it buffered) is where the operator's hand was, and
  /// following it would replay the past. Above the link's delay and the clock offset.
  double max_command_age_s = 0.25;
  /// [s] a second publisher counts as gone after this long without a command from it.
  double publisher_silence_s = 1.0;

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

/// Rejections by reason and acceptances, for diagnostics (index = CommandStatus).
struct CommandCounters {
  std::array<std::uint64_t, kCommandStatusCount> by_status{};

  std::uint64_t count(CommandStatus status) const {
    return by_status[static_cast<std::size_t>(status)];
  }
  std::uint64_t accepted() const { return count(CommandStatus::kAccepted); }
  std::uint64_t rejected() const;
};

class PoseCommandValidator {
 public:
  explicit PoseCommandValidator(const PoseCommandValidatorParameters& parameters = {});

  /// Checks command at the receiver's time now_ns (same clock as the stamps; the future check
  /// takes the later of now_ns and command.receipt_ns), normalises its
  /// quaternion when the error is small, counts the verdict and returns it. An accepted command
  /// becomes the stream's last accepted one.
  CommandStatus check(PoseCommand& command, std::int64_t now_ns);

  /// Forgets the stream's history and publishers (counters stay).
  void resetHistory();
  /// The explicit hand-over: the next publisher seen commands the stream (counted).
  void handOver();
  std::uint64_t handOvers() const { return hand_overs_; }

  const CommandCounters& counters() const { return counters_; }
  /// Times the receiver's clock was found stepped back behind the history.
  std::uint64_t clockSteps() const { return clock_steps_; }
  /// True while a second publisher is active on the stream.
  bool publisherConflict() const { return has_other_publisher_ || conflict_by_count_; }
  /// The publisher whose commands are accepted, and the last other one seen (for diagnostics).
  const FixedName& activePublisher() const { return active_publisher_; }
  const FixedName& otherPublisher() const { return other_publisher_; }
  bool hasAcceptedCommand() const { return has_last_accepted_; }
  std::int64_t lastAcceptedStampNs() const { return last_accepted_stamp_ns_; }
  std::uint64_t lastAcceptedSequence() const { return last_accepted_sequence_; }
  const PoseCommandValidatorParameters& parameters() const { return parameters_; }

 private:
  CommandStatus evaluate(PoseCommand& command, std::int64_t now_ns);
  bool trackPublisher(const PoseCommand& command, std::int64_t now_ns);
  void followClockStep(const PoseCommand& command, std::int64_t now_ns);

  PoseCommandValidatorParameters parameters_;
  FixedName expected_frame_;
  std::int64_t future_tolerance_ns_ = 0;
  std::int64_t max_age_ns_ = 0;
  std::int64_t publisher_silence_ns_ = 0;

  CommandCounters counters_;
  std::uint64_t clock_steps_ = 0;
  std::uint64_t hand_overs_ = 0;
  bool has_last_accepted_ = false;
  std::int64_t last_accepted_stamp_ns_ = 0;
  std::uint64_t last_accepted_sequence_ = 0;

  bool has_active_publisher_ = false;
  FixedName active_publisher_;
  std::int64_t active_seen_ns_ = 0;
  bool has_other_publisher_ = false;
  FixedName other_publisher_;
  std::int64_t other_seen_ns_ = 0;
  bool conflict_by_count_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
