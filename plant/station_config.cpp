// The station's configuration: the station file config/stations/<station>.yaml read into a
// StationSimulatorConfig, the integrators' names, and the checks of the whole configuration.
#include "station_world.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

namespace station_world {

YAML::Node loadYaml(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("StationSimulator: cannot read '" + path + "': " + e.what());
  }
}

void requireInRange(bool ok,
                    const char* owner,
                    const std::string& name,
                    double value,
                    const std::string& range) {
  if (!ok)
    throw std::invalid_argument(std::string(owner) + "." + name + " = " + std::to_string(value) +
                                " outside " + range);
}

}  // namespace station_world

namespace {

Vector7d readVector7(const YAML::Node& node, const std::string& what) {
  if (!node || !node.IsSequence() || node.size() != 7)
    throw std::invalid_argument("StationSimulator: " + what + " must be a list of 7 numbers");
  Vector7d v;
  for (int i = 0; i < 7; ++i)
    v[i] = node[i].as<double>();
  return v;
}

Eigen::Vector3d readVector3(const YAML::Node& node, const std::string& what) {
  if (!node || !node.IsSequence() || node.size() != 3)
    throw std::invalid_argument("StationSimulator: " + what + " must be a list of 3 numbers");
  return Eigen::Vector3d(node[0].as<double>(), node[1].as<double>(), node[2].as<double>());
}

}  // namespace

const char* StationSimulatorConfig::integratorName(Integrator integrator) {
  return integrator == Integrator::kSemiExplicitEuler ? "semi_explicit_euler"
                                                      : "semi_explicit_euler2";
}

StationSimulatorConfig::Integrator StationSimulatorConfig::parseIntegrator(
    const std::string& name) {
  for (Integrator i : {Integrator::kSemiExplicitEuler2, Integrator::kSemiExplicitEuler})
    if (name == integratorName(i))
      return i;
  throw std::invalid_argument("integrator = '" + name +
                              "' must be semi_explicit_euler2 or semi_explicit_euler");
}

StationSimulatorConfig StationSimulatorConfig::load(StationKind kind,
                                                    const std::string& source_dir,
                                                    const std::string& urdf_path) {
  StationSimulatorConfig c;
  c.kind = kind;
  c.station = kind == StationKind::kAvatar ? "avatar" : "operator";
  c.source_dir = source_dir;
  std::ifstream in(urdf_path);
  if (!in)
    throw std::invalid_argument("StationSimulator: cannot read URDF '" + urdf_path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  c.urdf_xml = buffer.str();
  const std::string station_file = source_dir + "/config/stations/" + c.station + ".yaml";
  const YAML::Node root = station_world::loadYaml(station_file);
  for (int s = 0; s < kNumSides; ++s) {
    const std::string side = toString(static_cast<Side>(s));
    const YAML::Node arm = root["arms"][side];
    // The home joints sit with the arm (avatar) or with the selected mount preset (operator).
    YAML::Node home = arm["home"];
    std::string where = "arms." + side + ".home";
    if (!home && root["default_mount"] && root["mounts"]) {
      const std::string preset = root["default_mount"].as<std::string>();
      home = root["mounts"][preset][side]["home"];
      where = "mounts." + preset + "." + side + ".home";
    }
    c.home_q[s] = readVector7(home, station_file + ": " + where);
    c.end_effector[s] = arm["end_effector"] ? arm["end_effector"].as<std::string>() : "";
    if (const YAML::Node box = arm["workspace"]) {
      const std::string what = station_file + ": arms." + side + ".workspace";
      c.workspace_min_m[s] = readVector3(box["min"], what + ".min");
      c.workspace_max_m[s] = readVector3(box["max"], what + ".max");
      if (!((c.workspace_max_m[s] - c.workspace_min_m[s]).array() >= 0.01).all())
        throw std::invalid_argument(what + ": max must exceed min by at least 1 cm on every axis");
    }
    c.ft[s].seed =
        1000 + 17 * static_cast<std::uint64_t>(s) + (kind == StationKind::kAvatar ? 0 : 5);
  }
  if (const YAML::Node reflex = root["reflex"]) {
    // Collision thresholds of the station's arms (FCI setCollisionBehavior), both sides.
    for (int s = 0; s < kNumSides; ++s) {
      ArmInterfaceParameters& a = c.arm[s];
      if (reflex["external_torque_threshold_nm"])
        a.external_torque_threshold_nm =
            readVector7(reflex["external_torque_threshold_nm"],
                        station_file + ": reflex.external_torque_threshold_nm");
      if (reflex["external_force_threshold_n"])
        a.external_force_threshold_n =
            readVector3(reflex["external_force_threshold_n"],
                        station_file + ": reflex.external_force_threshold_n");
      if (reflex["external_moment_threshold_nm"])
        a.external_moment_threshold_nm =
            readVector3(reflex["external_moment_threshold_nm"],
                        station_file + ": reflex.external_moment_threshold_nm");
    }
  }
  if (const YAML::Node couplings = root["finger_couplings"]) {
    try {
      c.finger_couplings = couplings.as<bool>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(station_file + ": finger_couplings must be true or false");
    }
  }
  if (const YAML::Node integrator = root["integrator"]) {
    try {
      c.integrator = parseIntegrator(integrator.as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(station_file + ": " + e.what());
    }
  }
  if (kind == StationKind::kAvatar) {
    const YAML::Node table = root["table"];
    if (table) {
      c.table_top_centre = readVector3(table["top_centre"], station_file + ": table.top_centre");
      c.table_size = readVector3(table["size"], station_file + ": table.size");
    }
    for (const WorldObject& o : defaultWorldObjects())
      if (!o.optional)
        c.objects.push_back(o);
  } else {
    c.table_enabled = false;
  }
  return c;
}

void StationSimulatorConfig::validate() const {
  if (urdf_xml.empty())
    throw std::invalid_argument("StationSimulatorConfig.urdf_xml is empty");
  if (station.empty())
    throw std::invalid_argument("StationSimulatorConfig.station is empty");
  for (int s = 0; s < kNumSides; ++s) {
    arm[s].validate();
    ft[s].validate();
    if (!home_q[s].allFinite())
      throw std::invalid_argument("StationSimulatorConfig.home_q has a non-finite value");
    const UnmodelledLoad& load = unmodelled_load[s];
    if (!(load.mass_kg >= 0.0 && load.mass_kg <= 5.0) || !load.com_in_sensor_m.allFinite() ||
        load.com_in_sensor_m.norm() > 0.5)
      throw std::invalid_argument(
          "StationSimulatorConfig.unmodelled_load: mass outside [0, 5] kg or its point not "
          "finite and within 0.5 m of the sensor");
  }
  contact.validate();
  finger_servo.validate();
  human.validate();
  if (!(integrator_accuracy > 1e-8 && integrator_accuracy <= 0.5))
    throw std::invalid_argument("StationSimulatorConfig.integrator_accuracy = " +
                                std::to_string(integrator_accuracy) + " outside (1e-8, 0.5]");
  if (!(gravity_m_per_s2 >= 0.0 && gravity_m_per_s2 <= 20.0))
    throw std::invalid_argument("StationSimulatorConfig.gravity_m_per_s2 = " +
                                std::to_string(gravity_m_per_s2) + " outside [0, 20] m/s^2");
  for (const WorldObject& o : objects) {
    if (o.spheres.empty() || !(o.mass_kg > 0.0))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "' needs a positive mass and at least one sphere");
    if (!(o.stiffness_pa <= 1e12) || (o.stiffness_pa >= 0.0 && o.stiffness_pa < 1e3))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "'.stiffness_pa = " + std::to_string(o.stiffness_pa) +
                                  " must lie in [1e3, 1e12] Pa (negative: the station's)");
    if (!(o.dissipation_s_per_m <= 10.0))  // negative: the station's; NaN refused
      throw std::invalid_argument(
          "StationSimulatorConfig.objects: '" + o.name +
          "'.dissipation_s_per_m = " + std::to_string(o.dissipation_s_per_m) +
          " must be at most 10 s/m (negative: the station's)");
    if (!(o.static_friction <= 5.0) || !(o.dynamic_friction <= 5.0) ||
        (o.static_friction >= 0.0) != (o.dynamic_friction >= 0.0) ||
        (o.static_friction >= 0.0 && o.dynamic_friction > o.static_friction))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "': static_friction = " + std::to_string(o.static_friction) +
                                  ", dynamic_friction = " + std::to_string(o.dynamic_friction) +
                                  ": both at most 5, dynamic at most static, or both negative "
                                  "(the station's)");
  }
}

}  // namespace plant
}  // namespace avatar_telemanip
