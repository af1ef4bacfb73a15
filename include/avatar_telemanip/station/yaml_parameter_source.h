// A ParameterSource over a YAML file (or one section of it): what TeleopSystem, the tools and the
// tests read the nodelets' configuration files (config/nodelets/*.yaml) with. Keys and sections
// may be paths ("station/arms/left"); qualified names read "<file>: <section>/<key>".
#pragma once

#include <memory>
#include <string>

#include "avatar_telemanip/station/parameter_source.h"

namespace YAML {
class Node;
}

namespace avatar_telemanip {
namespace station {

class YamlParameterSource : public ParameterSource {
 public:
  /// Reads the file; throws ParameterError naming it when it cannot be read or parsed.
  static YamlParameterSource fromFile(const std::string& path);
  /// The source of YAML text (tests); `origin` names it in messages.
  static YamlParameterSource fromString(const std::string& yaml, const std::string& origin);

  YamlParameterSource(const YamlParameterSource& other);
  YamlParameterSource& operator=(const YamlParameterSource& other);
  ~YamlParameterSource() override;

  std::string qualified(const std::string& key) const override;
  bool has(const std::string& key) const override;
  bool get(const std::string& key, double& value) const override;
  bool get(const std::string& key, int& value) const override;
  bool get(const std::string& key, bool& value) const override;
  bool get(const std::string& key, std::string& value) const override;
  bool get(const std::string& key, std::vector<double>& value) const override;
  std::unique_ptr<ParameterSource> section(const std::string& name) const override;

 private:
  YamlParameterSource(std::unique_ptr<YAML::Node> node, std::string origin, std::string path);
  /// The node at key, or an undefined node.
  YAML::Node find(const std::string& key) const;
  template <typename T>
  bool getScalar(const std::string& key, T& value, const char* what) const;

  std::unique_ptr<YAML::Node> node_;
  std::string origin_;  // the file
  std::string path_;    // the section within it ("" or "left_arm/")
};

}  // namespace station
}  // namespace avatar_telemanip
