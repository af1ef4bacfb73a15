// Where a station component's parameters come from (ROS-free): one interface, implemented by a
// YAML file section (yaml_parameter_source.h: TeleopSystem, tools, tests) and by a ROS node
// handle (nodelets/ros_parameter_source.h: the nodelets). Each component has one loader that
// reads its keys through this interface, so a key is read in one place and a bad value is
// refused with the same message, naming the key where it came from, in both.
//
// Every read is optional: an absent key leaves the value at its default (the controllers'
// defaults are the paper's values). A key that is present with the wrong type, a non-finite
// number or a value outside its range throws ParameterError.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace avatar_telemanip {
namespace station {

class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class ParameterSource {
 public:
  virtual ~ParameterSource() = default;

  /// The key's full name where it comes from (a ROS name, or "file: section/key").
  virtual std::string qualified(const std::string& key) const = 0;
  virtual bool has(const std::string& key) const = 0;
  /// False when the key is absent; throws ParameterError when it has another type.
  virtual bool get(const std::string& key, double& value) const = 0;
  virtual bool get(const std::string& key, int& value) const = 0;
  virtual bool get(const std::string& key, bool& value) const = 0;
  virtual bool get(const std::string& key, std::string& value) const = 0;
  virtual bool get(const std::string& key, std::vector<double>& value) const = 0;
  /// The source of a nested section ("left_arm", "station/arms/left").
  virtual std::unique_ptr<ParameterSource> section(const std::string& name) const = 0;
};

/// A finite number in [lo, hi], when present.
void readOptional(const ParameterSource& source, const std::string& key, double& value,
                  double lo, double hi);
/// An integer in [lo, hi], when present.
void readOptional(const ParameterSource& source, const std::string& key, int& value, int lo,
                  int hi);
void readOptional(const ParameterSource& source, const std::string& key, bool& value);
void readOptional(const ParameterSource& source, const std::string& key, std::string& value);
/// Exactly `size` finite numbers, when present.
void readOptional(const ParameterSource& source, const std::string& key,
                  std::vector<double>& value, std::size_t size);

template <int N>
void readOptional(const ParameterSource& source, const std::string& key,
                  Eigen::Matrix<double, N, 1>& value) {
  std::vector<double> v(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i)
    v[static_cast<std::size_t>(i)] = value[i];
  readOptional(source, key, v, static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i)
    value[i] = v[static_cast<std::size_t>(i)];
}

/// A string that must be present.
std::string readRequired(const ParameterSource& source, const std::string& key);

/// "left" or "right" under `key`.
std::string readSide(const ParameterSource& source, const std::string& key = "side");

}  // namespace station
}  // namespace avatar_telemanip
