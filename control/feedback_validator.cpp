#include "avatar_telemanip/control/feedback_validator.h"

#include <cmath>
#include <stdexcept>

#include "avatar_telemanip/control/parameter_checks.h"
#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace control {

const char* toString(FeedbackStatus status) {
  static constexpr EnumName<FeedbackStatus> kNames[] = {
      {FeedbackStatus::kOk, "ok"},
      {FeedbackStatus::kWrongJointCount, "wrong joint count"},
      {FeedbackStatus::kWrongFrame, "wrong frame"},
      {FeedbackStatus::kNonFinite, "non-finite value"},
      {FeedbackStatus::kOutOfOrder, "sequence not newer than the last accepted"},
      {FeedbackStatus::kJointsOutOfRange, "avatar joints beyond their limits"},
      {FeedbackStatus::kWrenchTooLarge, "implausible wrench"},
  };
  return nameOf(status, kNames);
}

void FeedbackValidatorParams::validate() const {
  const char* o = "FeedbackValidatorParams";
  require(std::isfinite(joint_margin_rad) && joint_margin_rad >= 0.0, o, "joint_margin_rad",
          "finite and >= 0 [rad]");
  require(finitePositive(max_force_n), o, "max_force_n", "finite and > 0 [N]");
  require(finitePositive(max_torque_nm), o, "max_torque_nm", "finite and > 0 [Nm]");
  if (expected_frame.empty() || expected_frame.size() > FixedName::kCapacity) {
    throw std::invalid_argument(
        "FeedbackValidatorParams.expected_frame must have 1 to 63 characters");
  }
}

FeedbackValidator::FeedbackValidator(const FeedbackValidatorParams& params,
                                     const Vector7d& lower_rad,
                                     const Vector7d& upper_rad)
    : params_(params),
      expected_frame_(params.expected_frame),
      lower_rad_(lower_rad),
      upper_rad_(upper_rad) {
  params_.validate();
  if (!(lower_rad.array() < upper_rad.array()).all()) {
    throw std::invalid_argument("FeedbackValidator: avatar joint limits need lower < upper");
  }
}

FeedbackStatus FeedbackValidator::check(const AvatarFeedback& feedback) {
  if (feedback.joint_count != kArmDof) {
    return FeedbackStatus::kWrongJointCount;
  }
  if (feedback.frame_id != expected_frame_) {
    return FeedbackStatus::kWrongFrame;
  }
  if (!feedback.sensor_wrench_in_hand.allFinite() || !feedback.panda_wrench_in_hand.allFinite() ||
      !feedback.q_rad.allFinite()) {
    return FeedbackStatus::kNonFinite;
  }
  if (has_accepted_ && feedback.sequence <= last_sequence_) {
    return FeedbackStatus::kOutOfOrder;
  }
  const double margin = params_.joint_margin_rad;
  if ((feedback.q_rad.array() < lower_rad_.array() - margin).any() ||
      (feedback.q_rad.array() > upper_rad_.array() + margin).any()) {
    return FeedbackStatus::kJointsOutOfRange;
  }
  if (feedback.sensor_wrench_in_hand.head<3>().norm() > params_.max_force_n ||
      feedback.panda_wrench_in_hand.head<3>().norm() > params_.max_force_n ||
      feedback.sensor_wrench_in_hand.tail<3>().norm() > params_.max_torque_nm ||
      feedback.panda_wrench_in_hand.tail<3>().norm() > params_.max_torque_nm) {
    return FeedbackStatus::kWrenchTooLarge;
  }
  last_sequence_ = feedback.sequence;
  has_accepted_ = true;
  return FeedbackStatus::kOk;
}

}  // namespace control
}  // namespace avatar_telemanip
