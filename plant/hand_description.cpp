#include "avatar_telemanip/plant/hand_description.h"

#include <cmath>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace avatar_telemanip {
namespace plant {

namespace {

constexpr int kGloveReadings = 20;  // 4 per finger
constexpr int kReadingsPerFinger = 4;

class HandFile {
 public:
  explicit HandFile(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw std::invalid_argument("hand description '" + path_ + "': " + where + ": " + what);
  }

  YAML::Node require(const YAML::Node& node, const std::string& where) const {
    if (!node)
      fail(where, "missing");
    return node;
  }

  template <typename T>
  T as(const YAML::Node& node, const std::string& where) const {
    require(node, where);
    try {
      return node.as<T>();
    } catch (const YAML::Exception& e) {
      fail(where, std::string("not a valid value: ") + e.what());
    }
  }

  double finite(const YAML::Node& node, const std::string& where) const {
    const double v = as<double>(node, where);
    if (!std::isfinite(v))
      fail(where, "not finite");
    return v;
  }

  std::vector<int> fingers(const YAML::Node& node, const std::string& where) const {
    std::vector<int> out;
    for (std::size_t i = 0; i < require(node, where).size(); ++i) {
      const std::string name = as<std::string>(node[i], where);
      const int f = handFingerIndex(name);
      if (f < 0)
        fail(where, "'" + name + "' is not a finger (thumb, index, middle, ring, pinky)");
      out.push_back(f);
    }
    return out;
  }

  /// "finger/joint", e.g. "index/2": the glove index 4 * finger + joint.
  int reading(const YAML::Node& node, const std::string& where) const {
    const std::string text = as<std::string>(node, where);
    const std::size_t slash = text.find('/');
    const int finger = slash == std::string::npos ? -1 : handFingerIndex(text.substr(0, slash));
    const std::string joint = slash == std::string::npos ? "" : text.substr(slash + 1);
    if (finger < 0 || joint.size() != 1 || joint[0] < '0' || joint[0] > '3')
      fail(where, "'" + text + "' is not a glove reading <finger>/<0..3>");
    const int index = kReadingsPerFinger * finger + (joint[0] - '0');
    return index < kGloveReadings ? index : -1;
  }

  std::string pose(const YAML::Node& node, const std::string& where,
                   const std::string& fallback) const {
    if (!node)
      return fallback;
    const std::string name = as<std::string>(node, where);
    if (name != "open" && name != "fist" && name != "thumb_opposed")
      fail(where, "'" + name + "' is not a calibration pose (open, fist, thumb_opposed)");
    return name;
  }

 private:
  std::string path_;
};

}  // namespace

int handFingerIndex(const std::string& name) {
  static const char* names[kHandFingers] = {"thumb", "index", "middle", "ring", "pinky"};
  for (int i = 0; i < kHandFingers; ++i)
    if (name == names[i])
      return i;
  return -1;
}

HandDescription readHandDescription(const std::string& path) {
  const HandFile file(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    file.fail("file", std::string("cannot be read: ") + e.what());
  }
  HandDescription hand;
  hand.hand = file.as<std::string>(root["hand"], "hand");
  const YAML::Node channels = file.require(root["channels"], "channels");
  if (!channels.IsMap() || channels.size() == 0)
    file.fail("channels", "not a map of channels");
  for (const auto& item : channels) {
    HandChannelDescription c;
    c.name = file.as<std::string>(item.first, "channels");
    const std::string at = "channel '" + c.name + "'";
    const YAML::Node& n = item.second;
    c.joint = file.as<std::string>(n["joint"], at + ": joint");
    const YAML::Node limits = file.require(n["limits"], at + ": limits");
    if (limits.size() != 2)
      file.fail(at + ": limits", "not [lower, upper]");
    c.lower_rad = file.finite(limits[0], at + ": limits");
    c.upper_rad = file.finite(limits[1], at + ": limits");
    if (!(c.lower_rad < c.upper_rad))
      file.fail(at + ": limits", "lower is not below upper");
    c.velocity_rad_per_s = file.finite(n["velocity"], at + ": velocity");
    c.effort_nm = file.finite(n["effort"], at + ": effort");
    if (c.velocity_rad_per_s <= 0.0 || c.effort_nm <= 0.0)
      file.fail(at, "velocity and effort must be positive");
    c.fingers = file.fingers(n["fingers"], at + ": fingers");
    c.brake_fingers =
        n["brake_fingers"] ? file.fingers(n["brake_fingers"], at + ": brake_fingers") : c.fingers;
    if (const YAML::Node coupled = n["coupled"]) {
      for (std::size_t i = 0; i < coupled.size(); ++i) {
        HandCoupling k;
        k.joint = file.as<std::string>(coupled[i]["joint"], at + ": coupled joint");
        const std::string where = at + ": coupled joint " + k.joint;
        k.multiplier = file.finite(coupled[i]["multiplier"], where + ": multiplier");
        k.offset = file.finite(coupled[i]["offset"], where + ": offset");
        c.coupled.push_back(k);
      }
    }
    const YAML::Node glove = file.require(n["glove"], at + ": glove");
    const YAML::Node readings = file.require(glove["readings"], at + ": glove: readings");
    if (readings.size() == 0)
      file.fail(at + ": glove: readings", "empty");
    for (std::size_t i = 0; i < readings.size(); ++i)
      c.glove.readings.push_back(file.reading(readings[i], at + ": glove: readings"));
    c.glove.range_rad = file.finite(glove["range"], at + ": glove: range");
    if (c.glove.range_rad <= 0.0)
      file.fail(at + ": glove: range", "must be positive");
    c.glove.lower_pose = file.pose(glove["lower_pose"], at + ": glove: lower_pose", "open");
    c.glove.upper_pose = file.pose(glove["upper_pose"], at + ": glove: upper_pose", "fist");
    hand.channels.push_back(std::move(c));
  }
  return hand;
}

}  // namespace plant
}  // namespace avatar_telemanip
