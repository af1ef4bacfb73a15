#include "avatar_telemanip/system/command_line.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace avatar_telemanip {
namespace system {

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

}  // namespace system
}  // namespace avatar_telemanip
