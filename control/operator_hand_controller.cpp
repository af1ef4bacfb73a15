#include "avatar_telemanip/control/operator_hand_controller.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/control/parameter_checks.h"

namespace avatar_telemanip {
namespace control {

namespace {

void checkRange(const char* name, double value) {
  if (!(value > 0.0 && value <= 10.0))
    valueNotIn("OperatorHandParameters", name, value, "(0, 10] s");
}

std::int64_t toNs(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

}  // namespace

void OperatorHandParameters::validate() const {
  checkRange("timeout_s", timeout_s);
  checkRange("max_age_s", max_age_s);
}

OperatorHandController::OperatorHandController(const OperatorHandParameters& parameters)
    : parameters_(parameters) {
  parameters_.validate();
}

const std::array<bool, kGloveFingers>& OperatorHandController::update(std::int64_t now_ns) {
  if (buffer_.pull()) {
    const BrakeSample& sample = buffer_.latest();
    if (sample.stamp_ns < now_ns - toNs(parameters_.max_age_s)) {
      ++stale_;
    } else {
      ++accepted_;
      last_received_ = sample.brake;
      last_received_ns_ = now_ns;
      ever_received_ = true;
    }
  }
  const bool fresh = ever_received_ && now_ns - last_received_ns_ <= toNs(parameters_.timeout_s);
  if (fresh_ && !fresh)
    ++timeouts_;
  fresh_ = fresh;
  if (fresh_) {
    applied_ = last_received_;
  } else {
    applied_.fill(false);
  }
  return applied_;
}

}  // namespace control
}  // namespace avatar_telemanip
