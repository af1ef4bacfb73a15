#include "avatar_telemanip/system/command_line.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace avatar_telemanip {
namespace system {

bool ArgumentWalker::next() {
  if (i_ + 1 >= argc_)
    return false;
  arg_ = argv_[++i_];
  return true;
}

std::string ArgumentWalker::value() {
  if (i_ + 1 >= argc_)
    throw UsageError(arg_ + " needs a value");
  return argv_[++i_];
}

double ArgumentWalker::number(double lo, double hi) {
  const std::string flag = arg_;
  return parseNumberArgument(flag, value(), lo, hi);
}

void ArgumentWalker::unknown() const { throw UsageError("unknown argument '" + arg_ + "'"); }

double parseNumberArgument(const std::string& flag, const std::string& text, double lo,
                           double hi) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream m;
    m << flag << " '" << text << "' must be a number in [" << lo << ", " << hi << "]";
    throw UsageError(m.str());
  }
  return v;
}

std::vector<std::string> parseListArgument(const std::string& flag, const std::string& text) {
  std::vector<std::string> names;
  std::stringstream list(text);
  std::string name;
  while (std::getline(list, name, ','))
    if (!name.empty())
      names.push_back(name);
  if (names.empty())
    throw UsageError(flag + " needs at least one name");
  return names;
}

plant::StationSimulatorConfig::UnmodelledLoad parseUnmodelledLoadArgument(
    const std::string& flag, const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream list(text);
  std::string part;
  while (std::getline(list, part, ','))
    parts.push_back(part);
  if (parts.size() != 1 && parts.size() != 4)
    throw UsageError(flag + " '" + text + "' must be M or M,X,Y,Z (kg, m in the sensor frame)");
  plant::StationSimulatorConfig::UnmodelledLoad load;
  load.mass_kg = parseNumberArgument(flag, parts[0], 0.0, 5.0);
  load.com_in_sensor_m = Eigen::Vector3d(0.03, 0.0, 0.04);
  for (std::size_t i = 1; i < parts.size(); ++i)
    load.com_in_sensor_m[static_cast<int>(i) - 1] = parseNumberArgument(flag, parts[i], -0.25, 0.25);
  return load;
}

}  // namespace system
}  // namespace avatar_telemanip
