// station::ParameterSource over a ros::NodeHandle: the nodelets read their components'
// parameters through the same loaders as TeleopSystem (station/), from the parameter server.
// Qualified names are the resolved ROS names.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "avatar_telemanip/station/parameter_source.h"

namespace avatar_telemanip {
namespace nodelets {

class RosParameterSource : public station::ParameterSource {
 public:
  explicit RosParameterSource(const ros::NodeHandle& nh) : nh_(nh) {}

  std::string qualified(const std::string& key) const override { return nh_.resolveName(key); }
  bool has(const std::string& key) const override { return nh_.hasParam(key); }
  bool get(const std::string& key, double& value) const override {
    // An integer in the YAML (1 for 1.0) is a double here too.
    if (!nh_.hasParam(key))
      return false;
    int integer = 0;
    if (nh_.getParam(key, value))
      return true;
    if (nh_.getParam(key, integer)) {
      value = integer;
      return true;
    }
    throw station::ParameterError("parameter '" + qualified(key) + "' must be a number");
  }
  bool get(const std::string& key, int& value) const override {
    return read(key, value, "an integer");
  }
  bool get(const std::string& key, bool& value) const override {
    return read(key, value, "true or false");
  }
  bool get(const std::string& key, std::string& value) const override {
    return read(key, value, "a string");
  }
  bool get(const std::string& key, std::vector<double>& value) const override {
    return read(key, value, "a list of numbers");
  }
  std::unique_ptr<station::ParameterSource> section(const std::string& name) const override {
    return std::make_unique<RosParameterSource>(ros::NodeHandle(nh_, name));
  }

 private:
  template <typename T>
  bool read(const std::string& key, T& value, const char* what) const {
    if (!nh_.hasParam(key))
      return false;
    if (!nh_.getParam(key, value))
      throw station::ParameterError("parameter '" + qualified(key) + "' must be " + what);
    return true;
  }

  ros::NodeHandle nh_;
};

}  // namespace nodelets
}  // namespace avatar_telemanip
