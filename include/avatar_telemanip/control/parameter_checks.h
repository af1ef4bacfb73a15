// The checks the parameter structs' validate() share, and the wordings of their messages
// (ROS-free). A failed check throws std::invalid_argument in the wording of its struct's family;
// tests and users match these texts, so each wording is written here once. The caller states the
// range; a message is built only when a check fails, because some validate() run on a
// controller's thread (a retuning applies new parameters there) where nothing may allocate.
#pragma once

#include <cmath>
#include <string>

namespace avatar_telemanip {
namespace control {

/// x is finite and in [lo, hi].
inline bool finiteIn(double x, double lo, double hi) {
  return std::isfinite(x) && x >= lo && x <= hi;
}

/// x is finite and > 0.
inline bool finitePositive(double x) {
  return std::isfinite(x) && x > 0.0;
}

/// Throws "<owner>.<name> must be <range>" unless `ok`.
void require(bool ok, const char* owner, const char* name, const char* range);

/// Throws "<owner>: <name> = <value> must be <range>", the value as a stream prints a double.
[[noreturn]] void invalidValue(const char* owner,
                               const std::string& name,
                               double value,
                               const std::string& range);

/// Throws "<owner>: <name> = <value> must lie in <interval>", the value by std::to_string.
[[noreturn]] void valueNotIn(const char* owner,
                             const std::string& name,
                             double value,
                             const std::string& interval);

/// Throws "<name> = <value> is outside <interval>", the value by std::to_string.
[[noreturn]] void valueOutside(const std::string& name, double value, const std::string& interval);

/// `parameters` after their validate() passed (it throws otherwise): for a member initialiser.
template <typename Parameters>
const Parameters& validated(const Parameters& parameters) {
  parameters.validate();
  return parameters;
}

}  // namespace control
}  // namespace avatar_telemanip
