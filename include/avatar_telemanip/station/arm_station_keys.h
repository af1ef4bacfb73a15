// The keys both arm stations' loaders read alike (ROS-free): the reflex recovery's timing, which
// both arm controllers take under the same names (control/reflex_recovery.h), and the start-up
// tare's sample count (wrist_sensor.h).
#pragma once

#include "avatar_telemanip/station/checked_read.h"
#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace station {

/// reflex_wait_s, then recover_retry_s, each checked by the controller's validate().
template <typename ControllerParameters>
void readReflexRecoveryKeys(const ParameterSource& source, ControllerParameters& controller) {
  readChecked(source, "reflex_wait_s", controller, controller.reflex_wait_s);
  readChecked(source, "recover_retry_s", controller, controller.recover_retry_s);
}

/// ft_tare_samples: the raw F/T samples the start-up tare averages, [1, 100000].
inline void readTareSamples(const ParameterSource& source, int& samples) {
  readOptional(source, "ft_tare_samples", samples, 1, 100000);
}

}  // namespace station
}  // namespace avatar_telemanip
