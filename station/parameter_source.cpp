#include "avatar_telemanip/station/parameter_source.h"

#include <cmath>
#include <sstream>

namespace avatar_telemanip {
namespace station {

namespace {

template <typename T>
std::string text(T value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

}  // namespace

void readOptional(const ParameterSource& source, const std::string& key, double& value,
                  double lo, double hi) {
  double v = value;
  if (!source.get(key, v))
    return;
  if (!std::isfinite(v) || v < lo || v > hi)
    throw ParameterError("parameter '" + source.qualified(key) + "' = " + text(v) +
                         " is outside [" + text(lo) + ", " + text(hi) + "]");
  value = v;
}

void readOptional(const ParameterSource& source, const std::string& key, int& value, int lo,
                  int hi) {
  int v = value;
  if (!source.get(key, v))
    return;
  if (v < lo || v > hi)
    throw ParameterError("parameter '" + source.qualified(key) + "' = " + text(v) +
                         " is outside [" + text(lo) + ", " + text(hi) + "]");
  value = v;
}

void readOptional(const ParameterSource& source, const std::string& key, bool& value) {
  source.get(key, value);
}

void readOptional(const ParameterSource& source, const std::string& key, std::string& value) {
  source.get(key, value);
}

void readOptional(const ParameterSource& source, const std::string& key,
                  std::vector<double>& value, std::size_t size) {
  std::vector<double> v;
  if (!source.get(key, v))
    return;
  if (v.size() != size)
    throw ParameterError("parameter '" + source.qualified(key) + "' must have " + text(size) +
                         " values, has " + text(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw ParameterError("parameter '" + source.qualified(key) + "' value " + text(i + 1) +
                           " is not finite");
  value = v;
}

std::string readRequired(const ParameterSource& source, const std::string& key) {
  std::string value;
  if (!source.get(key, value))
    throw ParameterError("parameter '" + source.qualified(key) + "' is missing");
  return value;
}

std::string readSide(const ParameterSource& source, const std::string& key) {
  const std::string side = readRequired(source, key);
  if (side != "left" && side != "right")
    throw ParameterError("parameter '" + source.qualified(key) + "' = '" + side +
                         "' must be left or right");
  return side;
}

}  // namespace station
}  // namespace avatar_telemanip
