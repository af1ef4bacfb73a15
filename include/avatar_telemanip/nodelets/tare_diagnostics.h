// The arm nodelets' diagnostics while the wrist F/T sensor is tared: how many windows were
// refused and why, so the operator knows to let go of (or stop leaning on) the hand.
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>

#include "avatar_telemanip/station/ft_tare.h"

namespace avatar_telemanip {
namespace nodelets {

inline void reportTare(const station::FtTare& tare,
                       diagnostic_updater::DiagnosticStatusWrapper& status) {
  status.add("tare windows refused", tare.refusals());
  switch (tare.lastRefusal()) {
    case station::FtTare::Refusal::kNone:
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "taring the F/T sensor");
      return;
    case station::FtTare::Refusal::kNotStill:
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "taring the F/T sensor: the reading is not still (hands off the sensor)");
      return;
    case station::FtTare::Refusal::kImplausibleBias:
      status.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                     "taring the F/T sensor: implausible bias (something leans on the hand, or "
                     "the sensor is broken)");
      return;
  }
}

}  // namespace nodelets
}  // namespace avatar_telemanip
