#include "avatar_telemanip/station/yaml_parameter_source.h"

#include <yaml-cpp/yaml.h>

namespace avatar_telemanip {
namespace station {

YamlParameterSource YamlParameterSource::fromFile(const std::string& path) {
  try {
    return YamlParameterSource(std::make_unique<YAML::Node>(YAML::LoadFile(path)), path, "");
  } catch (const YAML::BadFile&) {
    throw ParameterError("parameter file '" + path + "' cannot be read");
  } catch (const YAML::Exception& e) {
    throw ParameterError("parameter file '" + path + "' is not valid YAML: " + e.what());
  }
}

YamlParameterSource YamlParameterSource::fromString(const std::string& yaml,
                                                    const std::string& origin) {
  try {
    return YamlParameterSource(std::make_unique<YAML::Node>(YAML::Load(yaml)), origin, "");
  } catch (const YAML::Exception& e) {
    throw ParameterError("parameters '" + origin + "' are not valid YAML: " + e.what());
  }
}

YamlParameterSource::YamlParameterSource(std::unique_ptr<YAML::Node> node, std::string origin,
                                         std::string path)
    : node_(std::move(node)), origin_(std::move(origin)), path_(std::move(path)) {}

YamlParameterSource::YamlParameterSource(const YamlParameterSource& other)
    : node_(std::make_unique<YAML::Node>(*other.node_)),
      origin_(other.origin_),
      path_(other.path_) {}

YamlParameterSource& YamlParameterSource::operator=(const YamlParameterSource& other) {
  if (this != &other) {
    node_ = std::make_unique<YAML::Node>(*other.node_);
    origin_ = other.origin_;
    path_ = other.path_;
  }
  return *this;
}

YamlParameterSource::~YamlParameterSource() = default;

std::string YamlParameterSource::qualified(const std::string& key) const {
  return origin_ + ": " + path_ + key;
}

YAML::Node YamlParameterSource::find(const std::string& key) const {
  // Walked through const nodes (operator[] on a non-const node inserts) and rebound with reset()
  // (assignment would write into the tree).
  YAML::Node current;
  current.reset(*node_);
  std::size_t start = 0;
  while (start <= key.size()) {
    const std::size_t slash = key.find('/', start);
    const std::string part =
        key.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      if (!current.IsMap())
        return YAML::Node(YAML::NodeType::Undefined);
      const YAML::Node& const_current = current;
      const YAML::Node next = const_current[part];
      if (!next)
        return YAML::Node(YAML::NodeType::Undefined);
      current.reset(next);
    }
    if (slash == std::string::npos)
      break;
    start = slash + 1;
  }
  return current;
}

bool YamlParameterSource::has(const std::string& key) const {
  return find(key).IsDefined();
}

template <typename T>
bool YamlParameterSource::getScalar(const std::string& key, T& value, const char* what) const {
  const YAML::Node node = find(key);
  if (!node.IsDefined() || node.IsNull())
    return false;
  if (!node.IsScalar())
    throw ParameterError("parameter '" + qualified(key) + "' must be " + what);
  try {
    value = node.as<T>();
  } catch (const YAML::Exception&) {
    throw ParameterError("parameter '" + qualified(key) + "' must be " + what);
  }
  return true;
}

bool YamlParameterSource::get(const std::string& key, double& value) const {
  return getScalar(key, value, "a number");
}

bool YamlParameterSource::get(const std::string& key, int& value) const {
  return getScalar(key, value, "an integer");
}

bool YamlParameterSource::get(const std::string& key, bool& value) const {
  return getScalar(key, value, "true or false");
}

bool YamlParameterSource::get(const std::string& key, std::string& value) const {
  return getScalar(key, value, "a string");
}

bool YamlParameterSource::get(const std::string& key, std::vector<double>& value) const {
  const YAML::Node node = find(key);
  if (!node.IsDefined() || node.IsNull())
    return false;
  if (!node.IsSequence())
    throw ParameterError("parameter '" + qualified(key) + "' must be a list of numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < node.size(); ++i) {
    try {
      v.push_back(node[i].as<double>());
    } catch (const YAML::Exception&) {
      throw ParameterError("parameter '" + qualified(key) + "' must be a list of numbers");
    }
  }
  value = v;
  return true;
}

std::unique_ptr<ParameterSource> YamlParameterSource::section(const std::string& name) const {
  YAML::Node node = find(name);
  if (node.IsDefined() && !node.IsNull() && !node.IsMap())
    throw ParameterError("parameter '" + qualified(name) + "' must be a section (a map)");
  if (!node.IsDefined() || node.IsNull())
    node = YAML::Node(YAML::NodeType::Map);
  std::string path = path_ + name;
  if (!path.empty() && path.back() != '/')
    path += '/';
  return std::unique_ptr<ParameterSource>(
      new YamlParameterSource(std::make_unique<YAML::Node>(node), origin_, path));
}

}  // namespace station
}  // namespace avatar_telemanip
