#include "avatar_telemanip/plant/scenario.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace avatar_telemanip {
namespace plant {
namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node,
                         const std::string& field,
                         const std::string& what) const {
    std::ostringstream s;
    const YAML::Mark mark = node.Mark();
    s << source_;
    if (mark.line >= 0)
      s << ":" << (mark.line + 1) << ":" << (mark.column + 1);
    s << ": " << field << ": " << what;
    throw ScenarioError(s.str());
  }

  /// Refuses keys outside `allowed` (a typo must not be silently ignored).
  void checkKeys(const YAML::Node& map,
                 const std::string& field,
                 const std::set<std::string>& allowed) const {
    if (!map.IsMap())
      fail(map, field, "expected a map");
    for (const auto& item : map) {
      const std::string key = item.first.as<std::string>();
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed)
          list += (list.empty() ? "" : ", ") + a;
        fail(item.first, join(field, key), "unknown field (allowed: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  YAML::Node required(const YAML::Node& map,
                      const std::string& parent,
                      const std::string& key) const {
    const YAML::Node node = map[key];
    if (!node)
      fail(map, join(parent, key), "missing required field");
    return node;
  }

  double number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar())
      fail(node, field, "expected a number");
    double value = 0.0;
    try {
      value = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(node, field, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(value))
      fail(node, field, "expected a finite number");
    return value;
  }

  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() != 3)
      fail(node, field, "expected [x, y, z] (3 numbers)");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i)
      v[i] = number(node[i], field + "[" + std::to_string(i) + "]");
    return v;
  }

  std::string word(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar() || node.Scalar().empty())
      fail(node, field, "expected a non-empty string");
    return node.Scalar();
  }

 private:
  std::string source_;
};

double smoothStep(double x) {
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}
double smoothStepRate(double x) {
  return 30.0 * x * x * (1.0 - x) * (1.0 - x);
}

}  // namespace

Eigen::Quaterniond quaternionFromRpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

Scenario Scenario::fromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw ScenarioError(path + ": cannot open the scenario file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return fromYaml(buffer.str(), path);
}

Scenario Scenario::fromYaml(const std::string& yaml_text, const std::string& source) {
  Reader r(source);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    std::ostringstream s;
    s << source << ":" << (e.mark.line + 1) << ":" << (e.mark.column + 1)
      << ": YAML syntax error: " << e.msg;
    throw ScenarioError(s.str());
  }
  if (!root || !root.IsMap())
    throw ScenarioError(source + ": expected a YAML map at the top");
  r.checkKeys(root, "", {"name", "description", "duration_s", "interpolation", "hands", "objects"});

  Scenario scenario;
  scenario.name_ = r.word(r.required(root, "", "name"), "name");
  if (root["description"])
    scenario.description_ = r.word(root["description"], "description");
  const YAML::Node duration = r.required(root, "", "duration_s");
  scenario.duration_s_ = r.number(duration, "duration_s");
  if (scenario.duration_s_ <= 0.0 || scenario.duration_s_ > 3600.0)
    r.fail(duration, "duration_s", "must be in (0, 3600] s");
  if (const YAML::Node interpolation = root["interpolation"]) {
    const std::string value = r.word(interpolation, "interpolation");
    if (value == "smooth")
      scenario.interpolation_ = Interpolation::kSmooth;
    else if (value == "linear")
      scenario.interpolation_ = Interpolation::kLinear;
    else
      r.fail(interpolation, "interpolation", "expected 'smooth' or 'linear', got '" + value + "'");
  }

  const YAML::Node hands = r.required(root, "", "hands");
  r.checkKeys(hands, "hands", {"left", "right"});
  if (hands.size() == 0)
    r.fail(hands, "hands", "expected at least one of left, right");
  for (int side_index = 0; side_index < kNumSides; ++side_index) {
    const std::string side_name = toString(static_cast<Side>(side_index));
    const YAML::Node list = hands[side_name];
    if (!list)
      continue;
    const std::string field = "hands." + side_name;
    if (!list.IsSequence() || list.size() == 0)
      r.fail(list, field, "expected a non-empty list of keyframes");
    auto& keyframes = scenario.keyframes_[side_index];
    for (std::size_t i = 0; i < list.size(); ++i) {
      const YAML::Node k = list[i];
      const std::string kf = field + "[" + std::to_string(i) + "]";
      r.checkKeys(k, kf, {"t", "position", "rpy", "fingers"});
      HandKeyframe keyframe;
      const YAML::Node t = r.required(k, kf, "t");
      keyframe.time_s = r.number(t, kf + ".t");
      if (keyframe.time_s < 0.0 || keyframe.time_s > scenario.duration_s_)
        r.fail(t, kf + ".t", "must lie in [0, duration_s]");
      if (!keyframes.empty() && keyframe.time_s <= keyframes.back().time_s)
        r.fail(t, kf + ".t", "keyframe times must increase strictly");
      keyframe.position_torso_hand = r.vector3(r.required(k, kf, "position"), kf + ".position");
      const Eigen::Vector3d rpy = r.vector3(r.required(k, kf, "rpy"), kf + ".rpy");
      keyframe.orientation_torso_hand = quaternionFromRpy(rpy[0], rpy[1], rpy[2]);
      if (!keyframes.empty()) {
        // The hand turns along the shorter arc between keyframes; near 180 deg that arc has no
        // defined direction (a hand turned palm up -> palm down could go either way round).
        const double turn_rad =
            keyframes.back().orientation_torso_hand.angularDistance(keyframe.orientation_torso_hand);
        if (turn_rad > kMaxKeyframeTurnRad) {
          std::ostringstream what;
          what << "turns the hand by " << turn_rad * 180.0 / M_PI << " deg from the keyframe before"
               << " (more than " << kMaxKeyframeTurnRad * 180.0 / M_PI
               << " deg has no defined direction of turn); add a keyframe in between";
          r.fail(k["rpy"], kf + ".rpy", what.str());
        }
      }
      if (const YAML::Node fingers = k["fingers"]) {
        const std::string ff = kf + ".fingers";
        if (fingers.IsScalar()) {
          keyframe.finger_closure.fill(r.number(fingers, ff));
        } else if (fingers.IsSequence() && fingers.size() == kNumFingers) {
          for (int f = 0; f < kNumFingers; ++f)
            keyframe.finger_closure[f] = r.number(fingers[f], ff + "[" + std::to_string(f) + "]");
        } else {
          r.fail(fingers, ff, "expected one closure or 5 (thumb, index, middle, ring, pinky)");
        }
        for (double c : keyframe.finger_closure)
          if (c < 0.0 || c > 1.0)
            r.fail(fingers, ff, "closure must lie in [0, 1]");
      } else if (!keyframes.empty()) {
        keyframe.finger_closure = keyframes.back().finger_closure;
      }
      keyframes.push_back(keyframe);
    }
  }

  if (const YAML::Node objects = root["objects"]) {
    if (!objects.IsMap())
      r.fail(objects, "objects", "expected a map of object name to pose");
    for (const auto& item : objects) {
      const std::string name = item.first.as<std::string>();
      const std::string of = "objects." + name;
      r.checkKeys(item.second, of, {"position", "rpy"});
      ScenarioObject object;
      object.name = name;
      const Eigen::Vector3d p =
          r.vector3(r.required(item.second, of, "position"), of + ".position");
      Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
      if (item.second["rpy"])
        rpy = r.vector3(item.second["rpy"], of + ".rpy");
      object.pose_torso_object.linear() = quaternionFromRpy(rpy[0], rpy[1], rpy[2]).matrix();
      object.pose_torso_object.translation() = p;
      scenario.objects_.push_back(object);
    }
  }
  return scenario;
}

const ScenarioObject* Scenario::object(const std::string& name) const {
  for (const auto& o : objects_)
    if (o.name == name)
      return &o;
  return nullptr;
}

IntendedHand Scenario::sample(Side side, double time_s) const {
  IntendedHand out;
  const auto& k = keyframes_[static_cast<int>(side)];
  if (k.empty())
    return out;
  out.scripted = true;
  auto fill = [&out](const HandKeyframe& f) {
    out.pose_torso_hand.linear() = f.orientation_torso_hand.toRotationMatrix();
    out.pose_torso_hand.translation() = f.position_torso_hand;
    out.finger_closure = f.finger_closure;
  };
  if (time_s <= k.front().time_s) {
    fill(k.front());
    return out;
  }
  if (time_s >= k.back().time_s) {
    fill(k.back());
    return out;
  }
  // Binary search for the segment [i, i + 1] holding time_s.
  std::size_t lo = 0, hi = k.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (k[mid].time_s <= time_s)
      lo = mid;
    else
      hi = mid;
  }
  const HandKeyframe& a = k[lo];
  const HandKeyframe& b = k[hi];
  const double span = b.time_s - a.time_s;
  const double x = (time_s - a.time_s) / span;
  double s = x, s_rate = 1.0 / span;  // s(x) and ds/dt [1/s]
  if (interpolation_ == Interpolation::kSmooth) {
    s = smoothStep(x);
    s_rate = smoothStepRate(x) / span;
  }
  const Eigen::Vector3d dp = b.position_torso_hand - a.position_torso_hand;
  out.pose_torso_hand.translation() = a.position_torso_hand + s * dp;
  out.linear_velocity_in_torso = s_rate * dp;
  // Rotation a -> b about a fixed axis: R(s) = R_a exp(s [w]), w the rotation vector of
  // R_a^T R_b in a's axes; the angular velocity in the torso frame is R_a w ds/dt.
  Eigen::Quaterniond qa = a.orientation_torso_hand;
  Eigen::Quaterniond qb = b.orientation_torso_hand;
  if (qa.dot(qb) < 0.0)
    qb.coeffs() = -qb.coeffs();
  const Eigen::AngleAxisd relative(qa.conjugate() * qb);
  const Eigen::Vector3d w_in_a = relative.axis() * relative.angle();
  const Eigen::Quaterniond q =
      qa * Eigen::Quaterniond(Eigen::AngleAxisd(s * relative.angle(), relative.axis()));
  out.pose_torso_hand.linear() = q.normalized().toRotationMatrix();
  out.angular_velocity_in_torso = (qa * w_in_a) * s_rate;
  for (int f = 0; f < kNumFingers; ++f)
    out.finger_closure[f] = a.finger_closure[f] + s * (b.finger_closure[f] - a.finger_closure[f]);
  return out;
}

}  // namespace plant
}  // namespace avatar_telemanip
