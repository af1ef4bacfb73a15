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

}  // namespace station
}  // namespace avatar_telemanip
