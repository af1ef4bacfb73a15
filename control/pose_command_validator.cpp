#include "avatar_telemanip/control/pose_command_validator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

const char* toString(CommandStatus status) {
  static constexpr EnumName<CommandStatus> kNames[] = {
      {CommandStatus::kAccepted, "accepted"},
      {CommandStatus::kNonFinite, "non-finite value"},
      {CommandStatus::kQuaternionNotUnit, "quaternion far from unit length"},
      {CommandStatus::kWrongFrame, "wrong frame"},
      {CommandStatus::kMultiplePublishers, "more than one publisher"},
      {CommandStatus::kDuplicateSequence, "duplicate sequence number"},
      {CommandStatus::kStampOlderThanLastAccepted, "stamp older than the last accepted"},
      {CommandStatus::kStampInFuture, "stamp in the future"},
      {CommandStatus::kStampTooOld, "stamp older than the maximum age"},
  };
  return nameOf(status, kNames);
}

std::uint64_t CommandCounters::rejected() const {
  std::uint64_t sum = 0;
  for (std::size_t i = 1; i < by_status.size(); ++i) {
    sum += by_status[i];
  }
  return sum;
}

void PoseCommandValidatorParameters::validate() const {
  if (expected_frame.empty() || expected_frame.size() > FixedName::kCapacity) {
    throw std::invalid_argument("expected_frame must be a non-empty frame id of at most " +
                                std::to_string(FixedName::kCapacity) + " characters");
  }
  if (!(quaternion_norm_tolerance > 0.0 && quaternion_norm_tolerance <= 0.1))
    valueOutside("quaternion_norm_tolerance", quaternion_norm_tolerance, "(0, 0.1]");
  if (!(future_stamp_tolerance_s >= 0.0 && future_stamp_tolerance_s <= 10.0))
    valueOutside("future_stamp_tolerance_s", future_stamp_tolerance_s, "[0, 10] s");
  if (!(max_command_age_s > 0.0 && max_command_age_s <= 10.0))
    valueOutside("max_command_age_s", max_command_age_s, "(0, 10] s");
  if (!(publisher_silence_s > 0.0 && publisher_silence_s <= 60.0))
    valueOutside("publisher_silence_s", publisher_silence_s, "(0, 60] s");
}

PoseCommandValidator::PoseCommandValidator(const PoseCommandValidatorParameters& parameters)
    : parameters_(parameters) {
  parameters_.validate();
  expected_frame_ = FixedName(parameters_.expected_frame);
  future_tolerance_ns_ =
      static_cast<std::int64_t>(std::llround(parameters_.future_stamp_tolerance_s * 1e9));
  max_age_ns_ = static_cast<std::int64_t>(std::llround(parameters_.max_command_age_s * 1e9));
  publisher_silence_ns_ =
      static_cast<std::int64_t>(std::llround(parameters_.publisher_silence_s * 1e9));
}

void PoseCommandValidator::handOver() {
  ++hand_overs_;
  has_last_accepted_ = false;
  has_active_publisher_ = false;
  has_other_publisher_ = false;
}

void PoseCommandValidator::resetHistory() {
  has_last_accepted_ = false;
  last_accepted_stamp_ns_ = 0;
  last_accepted_sequence_ = 0;
  has_active_publisher_ = false;
  has_other_publisher_ = false;
  conflict_by_count_ = false;
}

CommandStatus PoseCommandValidator::check(PoseCommand& command, std::int64_t now_ns) {
  const CommandStatus status = evaluate(command, now_ns);
  ++counters_.by_status[static_cast<std::size_t>(status)];
  if (status == CommandStatus::kAccepted) {
    has_last_accepted_ = true;
    last_accepted_stamp_ns_ = command.stamp_ns;
    last_accepted_sequence_ = command.sequence;
  }
  return status;
}

void PoseCommandValidator::followClockStep(const PoseCommand& command, std::int64_t now_ns) {
  // Against the later of the check's time and the command's receipt (as the future check): on a
  // loaded machine the robot state a command is checked at can lie well before its receipt,
  // which is no step of the clock.
  const std::int64_t ahead = std::max(now_ns, command.receipt_ns) + future_tolerance_ns_;
  const bool stepped = (has_last_accepted_ && last_accepted_stamp_ns_ > ahead) ||
                       (has_active_publisher_ && active_seen_ns_ > ahead) ||
                       (has_other_publisher_ && other_seen_ns_ > ahead);
  if (!stepped)
    return;
  ++clock_steps_;
  has_last_accepted_ = false;  // the stamp order starts again; the sequence with it
  active_seen_ns_ = std::min(active_seen_ns_, now_ns);
  other_seen_ns_ = std::min(other_seen_ns_, now_ns);
}

CommandStatus PoseCommandValidator::evaluate(PoseCommand& command, std::int64_t now_ns) {
  followClockStep(command, now_ns);
  if (!command.position_torso_hand_m.allFinite() ||
      !command.orientation_torso_hand.coeffs().allFinite()) {
    return CommandStatus::kNonFinite;
  }
  const double norm = command.orientation_torso_hand.norm();
  if (!(std::abs(norm - 1.0) <= parameters_.quaternion_norm_tolerance)) {
    return CommandStatus::kQuaternionNotUnit;
  }
  command.orientation_torso_hand.coeffs() /= norm;
  if (command.frame_id != expected_frame_) {
    return CommandStatus::kWrongFrame;
  }
  if (!trackPublisher(command, now_ns)) {
    return CommandStatus::kMultiplePublishers;
  }
  if (has_last_accepted_) {
    if (command.sequence == last_accepted_sequence_) {
      return CommandStatus::kDuplicateSequence;
    }
    if (command.stamp_ns < last_accepted_stamp_ns_) {
      return CommandStatus::kStampOlderThanLastAccepted;
    }
  }
  const std::int64_t checked_at_ns = std::max(now_ns, command.receipt_ns);
  if (command.stamp_ns > checked_at_ns + future_tolerance_ns_) {
    return CommandStatus::kStampInFuture;
  }
  if (command.stamp_ns < now_ns - max_age_ns_) {
    return CommandStatus::kStampTooOld;
  }
  return CommandStatus::kAccepted;
}

bool PoseCommandValidator::trackPublisher(const PoseCommand& command, std::int64_t now_ns) {
  conflict_by_count_ = command.publisher_count > 1;
  if (!has_active_publisher_) {
    has_active_publisher_ = true;
    active_publisher_ = command.publisher_id;
    active_seen_ns_ = now_ns;
  } else if (command.publisher_id == active_publisher_) {
    active_seen_ns_ = now_ns;
  } else {
    // Any other publisher (a third one replaces the second in the report).
    has_other_publisher_ = true;
    other_publisher_ = command.publisher_id;
    other_seen_ns_ = now_ns;
  }
  if (has_other_publisher_ && now_ns - other_seen_ns_ > publisher_silence_ns_) {
    has_other_publisher_ = false;
  }
  // The first publisher's silence hands nothing over: another one is refused until handOver().
  return !has_other_publisher_ && !conflict_by_count_;
}

}  // namespace control
}  // namespace avatar_telemanip
