#include "avatar_telemanip/station/controller_preset.h"

#include <algorithm>
#include <cctype>

namespace avatar_telemanip {
namespace station {

namespace {

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

bool isPresetName(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::islower(static_cast<unsigned char>(c)) ||
           std::isdigit(static_cast<unsigned char>(c)) || c == '_';
  });
}

}  // namespace

std::string controllerPresetName(const std::string& requested,
                                 const ParameterSource& station_file) {
  std::string name = requested;
  if (name.empty())
    readOptional(station_file, "controller", name);
  if (name.empty())
    name = kDefaultControllerPreset;
  if (!isPresetName(name) && !endsWith(name, ".yaml"))
    throw ParameterError("controller preset '" + name +
                         "': not a preset's name (config/controllers/<name>.yaml: lower-case "
                         "letters, digits, '_') nor a .yaml file");
  return name;
}

std::string controllerPresetPath(const std::string& source_dir, const std::string& name) {
  if (endsWith(name, ".yaml"))
    return name;
  return source_dir + "/config/controllers/" + name + ".yaml";
}

}  // namespace station
}  // namespace avatar_telemanip
