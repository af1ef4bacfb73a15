#include "avatar_telemanip/control/avatar_hand_controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

namespace {

constexpr double kNsPerS = 1e9;

constexpr const char* kOwner = "AvatarHandParameters";

void checkOpenClosed(const char* name, double value, double lo, double hi) {
  if (!(value > lo && value <= hi))
    valueNotIn(kOwner, name, value, "(" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::int64_t toNs(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * kNsPerS));
}

}  // namespace

void GloveSample::assign(const double* values, std::size_t count) {
  joints = static_cast<int>(std::min<std::size_t>(count, std::numeric_limits<int>::max()));
  const std::size_t kept = std::min<std::size_t>(count, kMaxGloveSampleJoints);
  std::copy(values, values + kept, joints_rad.begin());
}

const char* toString(GloveStatus status) {
  static constexpr EnumName<GloveStatus> kNames[] = {
      {GloveStatus::kOk, "ok"},
      {GloveStatus::kWrongJointCount, "wrong joint count"},
      {GloveStatus::kNonFinite, "non-finite reading"},
      {GloveStatus::kStale, "stale stamp"},
      {GloveStatus::kFuture, "stamp in the future"},
      {GloveStatus::kOutOfOrder, "out-of-order stamp"},
  };
  return nameOf(status, kNames);
}

const char* toString(AvatarHandState state) {
  static constexpr EnumName<AvatarHandState> kNames[] = {
      {AvatarHandState::kWaiting, "waiting for the glove"},
      {AvatarHandState::kFollowing, "following the glove"},
      {AvatarHandState::kHolding, "holding (no glove samples)"},
  };
  return nameOf(state, kNames);
}

void AvatarHandParameters::validate() const {
  checkOpenClosed("comm_timeout_s", comm_timeout_s, 0.0, 10.0);
  checkOpenClosed("max_sample_age_s", max_sample_age_s, 0.0, 10.0);
  if (!(future_stamp_tolerance_s >= 0.0 && future_stamp_tolerance_s <= 1.0))
    valueNotIn(kOwner, "future_stamp_tolerance_s", future_stamp_tolerance_s, "[0, 1]");
  for (int f = 0; f < kGloveFingers; ++f) {
    const double on = brake_on_current_a[f], off = brake_off_current_a[f];
    if (!(std::isfinite(on) && on > 0.0 && on <= 100.0))
      valueNotIn(kOwner, "brake_on_current_a[" + std::to_string(f) + "]", on, "(0, 100] A");
    if (!(std::isfinite(off) && off >= 0.0 && off <= on)) {
      valueNotIn(
          kOwner, "brake_off_current_a[" + std::to_string(f) + "]", off,
          "[0, brake_on_current_a[" + std::to_string(f) + "] = " + std::to_string(on) + "] A");
    }
  }
}

AvatarHandController::AvatarHandController(HandMapping mapping,
                                           const AvatarHandParameters& parameters)
    : mapping_(std::move(mapping)),
      parameters_(validated(parameters)),
      brakes_(mapping_, parameters.brake_on_current_a[0], parameters.brake_off_current_a[0]),
      targets_rad_(Eigen::VectorXd::Zero(mapping_.channels())),
      mapped_rad_(Eigen::VectorXd::Zero(mapping_.channels())) {
  for (int f = 0; f < kGloveFingers; ++f)
    brakes_.setThresholds(f, parameters_.brake_on_current_a[f], parameters_.brake_off_current_a[f]);
}

AvatarHandController::AvatarHandController(HandMapping mapping,
                                           const std::vector<int>& channel_finger,
                                           const AvatarHandParameters& parameters)
    : mapping_(std::move(mapping)),
      parameters_(validated(parameters)),
      brakes_(channel_finger, parameters.brake_on_current_a[0], parameters.brake_off_current_a[0]),
      targets_rad_(Eigen::VectorXd::Zero(mapping_.channels())),
      mapped_rad_(Eigen::VectorXd::Zero(mapping_.channels())) {
  if (static_cast<int>(channel_finger.size()) != mapping_.channels()) {
    throw std::invalid_argument("AvatarHandController: channel_finger has " +
                                std::to_string(channel_finger.size()) + " entries, the mapping " +
                                std::to_string(mapping_.channels()) + " channels");
  }
  for (int f = 0; f < kGloveFingers; ++f)
    brakes_.setThresholds(f, parameters_.brake_on_current_a[f], parameters_.brake_off_current_a[f]);
}

std::array<bool, kGloveFingers> AvatarHandController::brakes() const {
  std::array<bool, kGloveFingers> out{};
  for (int f = 0; f < kGloveFingers; ++f)
    out[f] = (diagnostics_.brake_mask >> f) & 1u;
  return out;
}

GloveStatus AvatarHandController::check(const GloveSample& sample, std::int64_t now_ns) const {
  // Time first: a stale or reordered sample says nothing about the link being alive.
  if (sample.stamp_ns < now_ns - toNs(parameters_.max_sample_age_s))
    return GloveStatus::kStale;
  if (sample.stamp_ns >
      std::max(now_ns, sample.receipt_ns) + toNs(parameters_.future_stamp_tolerance_s))
    return GloveStatus::kFuture;
  if (have_sample_ && sample.stamp_ns <= last_stamp_ns_)
    return GloveStatus::kOutOfOrder;
  if (sample.joints != kGloveJoints)
    return GloveStatus::kWrongJointCount;
  for (int i = 0; i < kGloveJoints; ++i) {
    if (!std::isfinite(sample.joints_rad[i]))
      return GloveStatus::kNonFinite;
  }
  return GloveStatus::kOk;
}

void AvatarHandController::holdWhereTheHandIs(
    const Eigen::Ref<const Eigen::VectorXd>& position_rad) {
  if (!holding_latched_) {
    // Clamped to the channel limits, so a finger pushed beyond them is not driven further.
    for (int c = 0; c < mapping_.channels(); ++c) {
      const HandChannel& ch = mapping_.channel(c);
      targets_rad_[c] = std::clamp(position_rad[c], ch.lower_rad, ch.upper_rad);
    }
    holding_latched_ = true;
  }
  brakes_.releaseAll();
}

const Eigen::VectorXd& AvatarHandController::update(
    std::int64_t stamp_ns,
    const Eigen::Ref<const Eigen::VectorXd>& position_rad,
    const Eigen::Ref<const Eigen::VectorXd>& current_a) {
  AvatarHandDiagnostics& d = diagnostics_;
  ++d.ticks;
  const int n = mapping_.channels();
  const bool hand_ok = position_rad.size() == n && current_a.size() == n &&
                       position_rad.allFinite() && current_a.allFinite();
  if (!hand_ok)
    ++d.invalid_hand_states;

  // 0. A step back of the clock (the history lies ahead of now): the stamp order starts again
  // and the link's last fresh sample counts as now, so the watchdog times out within
  // comm_timeout_s instead of seeing a negative age as alive.
  const std::int64_t ahead = stamp_ns + toNs(parameters_.future_stamp_tolerance_s);
  if ((have_sample_ && last_stamp_ns_ > ahead) || (ever_fresh_ && last_fresh_ns_ > ahead)) {
    ++d.clock_steps;
    last_stamp_ns_ = std::numeric_limits<std::int64_t>::min();
    last_fresh_ns_ = std::min(last_fresh_ns_, stamp_ns);
  }

  // 1. The newest glove sample, if any.
  if (glove_buffer_.pull()) {
    const GloveSample& sample = glove_buffer_.latest();
    const GloveStatus status = check(sample, stamp_ns);
    d.last_status = status;
    if (status != GloveStatus::kStale && status != GloveStatus::kFuture &&
        status != GloveStatus::kOutOfOrder) {
      last_fresh_ns_ = stamp_ns;  // the link delivers current samples
      ever_fresh_ = true;
    }
    if (status == GloveStatus::kOk) {
      const Eigen::Map<const Eigen::VectorXd> glove(sample.joints_rad.data(), kGloveJoints);
      if (mapping_.map(glove, mapped_rad_) == MapStatus::kOk) {
        if (have_sample_ && sample.sequence > last_sequence_ + 1)
          d.sequence_gaps += sample.sequence - last_sequence_ - 1;
        have_sample_ = true;
        last_stamp_ns_ = sample.stamp_ns;
        last_sequence_ = sample.sequence;
        ++d.accepted;
        targets_rad_ = mapped_rad_;
        holding_latched_ = false;
      }
    } else {
      ++d.rejected[static_cast<int>(status)];
    }
  }

  // 2. Communication watchdog.
  const bool link_alive =
      ever_fresh_ && stamp_ns - last_fresh_ns_ <= toNs(parameters_.comm_timeout_s);
  AvatarHandState next = d.state;
  if (!have_sample_) {
    next = AvatarHandState::kWaiting;
  } else if (!link_alive) {
    next = AvatarHandState::kHolding;
  } else if (!holding_latched_) {
    next = AvatarHandState::kFollowing;  // a valid sample came after the loss
  }
  if (next == AvatarHandState::kHolding && d.state != AvatarHandState::kHolding)
    ++d.comm_losses;
  d.state = next;

  // 3. Targets and brakes.
  if (d.state == AvatarHandState::kFollowing) {
    if (hand_ok)
      brakes_.update(current_a);
  } else if (hand_ok) {
    holdWhereTheHandIs(position_rad);
  } else {
    brakes_.releaseAll();
  }
  d.brake_mask = brakes_.engagedMask();
  diagnostics_buffer_.write(d);
  return targets_rad_;
}

}  // namespace control
}  // namespace avatar_telemanip
