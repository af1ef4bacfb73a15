// The checks an avatar -> operator feedback sample (station_contract.h) passes before the
// operator arm controller uses it (ROS-free).
//
// Everything is in the common hand frame (see force_feedback.h for the wrench convention).
// check() runs in the 1 kHz loop: the frame name and the joint count the message carried,
// finite values, plausible magnitudes, joints within the avatar's limits (plus a margin), and a
// sequence number newer than the last accepted sample. It allocates nothing and builds no
// string (names are FixedName).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "avatar_telemanip/control/fixed_name.h"
#include "avatar_telemanip/control/station_contract.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {



enum class FeedbackStatus {
  kOk,
  kWrongJointCount,
  kWrongFrame,
  kNonFinite,
  kOutOfOrder,        // sequence not newer than the last accepted one
  kJointsOutOfRange,  // beyond the avatar limits by more than the margin
  kWrenchTooLarge,
};
const char* toString(FeedbackStatus status);

struct FeedbackValidatorParams {
  std::string expected_frame = "hand";  // station-neutral common hand frame
  double joint_margin_rad = 0.05;       // allowed excess over the avatar limits [rad], >= 0
  double max_force_n = 500.0;           // plausible wrench bounds [N], > 0
  double max_torque_nm = 50.0;          // [Nm], > 0

  void validate() const;
};

class FeedbackValidator {
 public:
  /// lower/upper: avatar joint limits [rad]. Throws std::invalid_argument.
  FeedbackValidator(const FeedbackValidatorParams& params,
                    const Vector7d& lower_rad,
                    const Vector7d& upper_rad);

  /// Contents; on kOk the sample's sequence becomes the last accepted one. Allocates nothing.
  FeedbackStatus check(const AvatarFeedback& feedback);

  /// Forgets the last accepted sequence (the avatar restarted its counter).
  void reset() { has_accepted_ = false; }

 private:
  FeedbackValidatorParams params_;
  FixedName expected_frame_;
  Vector7d lower_rad_;
  Vector7d upper_rad_;
  std::uint64_t last_sequence_ = 0;
  bool has_accepted_ = false;
};

}  // namespace control
}  // namespace avatar_telemanip
