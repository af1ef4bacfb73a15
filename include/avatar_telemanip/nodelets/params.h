// Parameter loading for the nodelets: every missing key, wrong type or out-of-range value stops
// start-up with a message that names the parameter and what was expected.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <ros/console.h>
#include <ros/node_handle.h>

#include <Eigen/Core>

namespace avatar_telemanip {
namespace nodelets {

class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

inline std::string qualified(const ros::NodeHandle& nh, const std::string& name) {
  return nh.resolveName(name);
}

/// Reads a parameter that may be absent (then `value` keeps its default). A present parameter of
/// the wrong type is an error.
template <typename T>
void readOptional(const ros::NodeHandle& nh, const std::string& name, T& value) {
  if (!nh.hasParam(name)) return;
  if (!nh.getParam(name, value)) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' has the wrong type");
  }
}

template <typename T>
T readRequired(const ros::NodeHandle& nh, const std::string& name) {
  T value{};
  if (!nh.hasParam(name)) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' is missing");
  }
  if (!nh.getParam(name, value)) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' has the wrong type");
  }
  return value;
}

inline void checkRange(const ros::NodeHandle& nh, const std::string& name, double value,
                       double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' = " + std::to_string(value) +
                         " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

/// The private `side` parameter of an arm or hand nodelet: "left" or "right".
inline std::string readSide(const ros::NodeHandle& pnh) {
  const std::string side = readRequired<std::string>(pnh, "side");
  if (side != "left" && side != "right") {
    throw ParameterError("parameter '" + qualified(pnh, "side") + "' = '" + side +
                         "' must be left or right");
  }
  return side;
}

/// A fixed-size vector parameter (a YAML list of exactly N numbers).
template <int N>
void readOptionalVector(const ros::NodeHandle& nh, const std::string& name,
                        Eigen::Matrix<double, N, 1>& value) {
  if (!nh.hasParam(name)) return;
  std::vector<double> v;
  if (!nh.getParam(name, v)) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' must be a list of numbers");
  }
  if (static_cast<int>(v.size()) != N) {
    throw ParameterError("parameter '" + qualified(nh, name) + "' must have " +
                         std::to_string(N) + " values, has " + std::to_string(v.size()));
  }
  for (int i = 0; i < N; ++i) value[i] = v[static_cast<size_t>(i)];
}

/// Runs a nodelet's configuration step (reading its parameters and building what they describe).
/// What it throws is logged as fatal under the nodelet's name (its getName()), prefixed with
/// `label`, and thrown on, so that the manager refuses the nodelet with the reason in the log.
template <typename Configure>
void configureOrFail(const std::string& nodelet_name, const char* label, Configure&& configure) {
  try {
    configure();
  } catch (const std::exception& e) {
    ROS_FATAL_NAMED(nodelet_name, "%s: %s", label, e.what());
    throw;
  }
}

}  // namespace nodelets
}  // namespace avatar_telemanip
