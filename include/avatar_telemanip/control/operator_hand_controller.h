// Operator side of the hands (paper section 4.2; ROS-free): applies the avatar's per-finger brake
// states to the glove, and releases every brake when they stop coming.
//
// The avatar answers its hand states with the brake of each finger. update() (once per glove
// tick) takes the newest brake sample handed over by submitBrakes(): a sample whose stamp is
// older than max_age_s behind the operator's clock is stale and ignored (counted); when no
// fresh sample arrived for timeout_s, or before the first one, all brakes are released, so an
// operator is never left with locked fingers by a lost link.
//
// Threading: one thread calls submitBrakes() (the subscriber), one update(). Real time: both
// allocate nothing and take no lock.
#pragma once

#include <array>
#include <cstdint>

#include "avatar_telemanip/control/hand_mapping.h"
#include "avatar_telemanip/control/realtime_buffer.h"
#include "avatar_telemanip/control/station_contract.h"

namespace avatar_telemanip {
namespace control {


struct OperatorHandParameters {
  double timeout_s = 0.1;  // [s] no fresh brake sample -> all released, (0, 10]
  double max_age_s = 0.1;  // [s] older samples are stale, (0, 10]

  /// Throws std::invalid_argument naming the parameter and its allowed range.
  void validate() const;
};

class OperatorHandController {
 public:
  /// Throws std::invalid_argument for invalid parameters.
  explicit OperatorHandController(const OperatorHandParameters& parameters = {});

  /// Producer side: hands a brake sample to the next update(). Wait-free.
  void submitBrakes(const BrakeSample& sample) { buffer_.write(sample); }

  /// One glove tick at the operator's clock [ns]: the brakes to apply to the glove.
  const std::array<bool, kGloveFingers>& update(std::int64_t now_ns);

  const std::array<bool, kGloveFingers>& brakes() const { return applied_; }
  /// True while fresh brake samples arrive (within timeout_s).
  bool fresh() const { return fresh_; }
  std::uint64_t acceptedSamples() const { return accepted_; }
  std::uint64_t staleSamples() const { return stale_; }
  /// Number of times the brakes were released for want of fresh samples.
  std::uint64_t timeouts() const { return timeouts_; }

 private:
  OperatorHandParameters parameters_;
  RealtimeBuffer<BrakeSample> buffer_;
  std::array<bool, kGloveFingers> applied_{};
  std::array<bool, kGloveFingers> last_received_{};
  bool ever_received_ = false;
  bool fresh_ = false;
  std::int64_t last_received_ns_ = 0;  // operator clock at the last fresh sample [ns]
  std::uint64_t accepted_ = 0;
  std::uint64_t stale_ = 0;
  std::uint64_t timeouts_ = 0;
};

}  // namespace control
}  // namespace avatar_telemanip
