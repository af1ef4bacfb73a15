// Reading one key of a parameter struct through a ParameterSource, with the struct's own
// validate() as the range check: the loaders state no range of their own, so a range is written
// once (in the controller). When validate() fails after one key was read and passes without it,
// that key is the one at fault, and the message names it where it came from.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace station {

template <typename Parameters, typename T>
void readChecked(const ParameterSource& source, const std::string& key, Parameters& parameters,
                 T& field) {
  const T previous = field;
  if (!source.get(key, field))
    return;
  try {
    parameters.validate();
  } catch (const std::invalid_argument& e) {
    std::ostringstream value;
    value << field;
    field = previous;
    // The key is at fault only if the struct was valid without it (a caller's invalid start
    // value is reported as it is).
    parameters.validate();
    throw ParameterError("parameter '" + source.qualified(key) + "' = " + value.str() +
                         " refused: " + e.what());
  }
}

/// The keys both arm stations' controllers have, read through readChecked.
template <typename ControllerParameters>
void readRecoveryAndTuningKeys(const ParameterSource& source, ControllerParameters& c) {
  readChecked(source, "reflex_wait_s", c, c.reflex_wait_s);
  readChecked(source, "recover_retry_s", c, c.recover_retry_s);
  readChecked(source, "tuning_time_constant_s", c, c.tuning_time_constant_s);
}

/// The keys both arm stations have themselves.
template <typename StationParameters>
void readWristSensorKeys(const ParameterSource& source, StationParameters& p) {
  readChecked(source, "ft_tare_samples", p, p.ft_tare_samples);
  readChecked(source, "max_ft_age_s", p, p.max_ft_age_s);
}

/// A field of a station's parameters outside [lo, hi]: std::invalid_argument naming it.
inline void requireStationRange(const char* owner, const char* name, double value, double lo,
                                double hi, const char* unit) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream s;
    s << owner << "." << name << " = " << value << " outside [" << lo << ", " << hi << "] "
      << unit;
    throw std::invalid_argument(s.str());
  }
}

}  // namespace station
}  // namespace avatar_telemanip
