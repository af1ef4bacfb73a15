#include "avatar_telemanip/system/ft_calibration_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace avatar_telemanip {
namespace system {

using control::FtCalibrationError;

namespace {

std::string vector3(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << std::setprecision(10) << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw FtCalibrationError("F/T calibration file " + path + ": " + what);
}

double readNumber(const YAML::Node& root, const std::string& key, const std::string& path) {
  const YAML::Node node = root[key];
  if (!node || !node.IsScalar())
    refuse(path, "missing number '" + key + "'");
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    refuse(path, "'" + key + "' is not a number");
  }
  if (!std::isfinite(value))
    refuse(path, "'" + key + "' is not finite");
  return value;
}

Eigen::Vector3d readVector3(const YAML::Node& root,
                            const std::string& key,
                            const std::string& path) {
  const YAML::Node node = root[key];
  if (!node || !node.IsSequence() || node.size() != 3)
    refuse(path, "'" + key + "' must be a list of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    try {
      v[i] = node[i].as<double>();
    } catch (const YAML::Exception&) {
      refuse(path, "'" + key + "' must be a list of 3 numbers");
    }
  }
  if (!v.allFinite())
    refuse(path, "'" + key + "' holds a non-finite number");
  return v;
}

YAML::Node loadYaml(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    refuse(path, "cannot be read");
  } catch (const YAML::Exception& e) {
    refuse(path, std::string("is not valid YAML: ") + e.what());
  }
}

void writeAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << text;
    out.close();
    if (!out)
      throw std::runtime_error("cannot write " + temporary);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot rename " + temporary + " to " + path);
  }
}

}  // namespace

std::string ftCalibrationFileName(const std::string& station, const std::string& side) {
  return station + "_" + side + "_ft_calibration.yaml";
}

void writeFtCalibrationFile(const std::string& path, const FtSensorCalibration& calibration) {
  const control::FtCalibrationResult& r = calibration.result;
  std::ostringstream s;
  s << std::setprecision(10);
  s << "# F/T sensor calibration (least squares over " << r.samples << " static poses, "
    << r.orientations << " distinct orientations).\n"
    << "# A raw reading minus force_bias_n / torque_bias_nm and minus the weight of mass_kg at\n"
    << "# com_in_sensor_m is the external wrench. Frames: the sensor frame below.\n"
    << "station: " << calibration.station << "\n"
    << "side: " << calibration.side << "\n"
    << "sensor_frame: " << calibration.sensor_frame << "\n"
    << "force_bias_n: " << vector3(r.force_bias_n) << "  # [N]\n"
    << "torque_bias_nm: " << vector3(r.torque_bias_nm) << "  # [Nm]\n"
    << "mass_kg: " << r.mass_kg << "  # [kg] everything mounted on the sensor\n"
    << "com_in_sensor_m: " << vector3(r.com_in_sensor_m) << "  # [m]\n"
    << "residual_force_rms_n: " << r.residual_force_rms_n << "  # [N]\n"
    << "residual_torque_rms_nm: " << r.residual_torque_rms_nm << "  # [Nm]\n"
    << "condition_number: " << r.condition_number << "  # scaled regressor, 1 = ideal\n"
    << "samples: " << r.samples << "\n"
    << "orientations: " << r.orientations << "\n"
    << "# The load for the robot's own gravity compensation (Panda setLoad: centre of mass in\n"
    << "# the flange frame, link8).\n"
    << "robot_load:\n"
    << "  mass_kg: " << r.mass_kg << "  # [kg]\n"
    << "  com_in_flange_m: " << vector3(calibration.com_in_flange_m) << "  # [m]\n";
  writeAtomically(path, s.str());
}

control::FtCalibrationResult loadFtCalibrationFile(const std::string& path) {
  std::string sensor_frame;
  return loadFtCalibrationFile(path, sensor_frame);
}

control::FtCalibrationResult loadFtCalibrationFile(const std::string& path,
                                                   std::string& sensor_frame) {
  const YAML::Node root = loadYaml(path);
  if (!root.IsMap())
    refuse(path, "is not a YAML map");
  control::FtCalibrationResult r;
  r.force_bias_n = readVector3(root, "force_bias_n", path);
  r.torque_bias_nm = readVector3(root, "torque_bias_nm", path);
  r.mass_kg = readNumber(root, "mass_kg", path);
  if (r.mass_kg < 0.0)
    refuse(path, "mass_kg = " + std::to_string(r.mass_kg) + " must be >= 0 [kg]");
  r.com_in_sensor_m = readVector3(root, "com_in_sensor_m", path);
  r.residual_force_rms_n = readNumber(root, "residual_force_rms_n", path);
  r.residual_torque_rms_nm = readNumber(root, "residual_torque_rms_nm", path);
  r.condition_number = readNumber(root, "condition_number", path);
  r.samples = static_cast<int>(readNumber(root, "samples", path));
  r.orientations = static_cast<int>(readNumber(root, "orientations", path));
  sensor_frame = root["sensor_frame"] && root["sensor_frame"].IsScalar()
                     ? root["sensor_frame"].as<std::string>()
                     : std::string();
  return r;
}

std::array<std::vector<Vector7d>, plant::kNumSides> loadFtCalibrationPoses(
    const std::string& path) {
  const YAML::Node root = loadYaml(path);
  std::array<std::vector<Vector7d>, plant::kNumSides> poses;
  for (plant::Side side : {plant::Side::kLeft, plant::Side::kRight}) {
    const std::string name = plant::toString(side);
    const YAML::Node list = root[name];
    if (!list)
      continue;
    if (!list.IsSequence())
      refuse(path, "'" + name + "' must be a list of joint poses");
    for (std::size_t k = 0; k < list.size(); ++k) {
      const YAML::Node pose = list[k];
      const std::string where = name + " pose " + std::to_string(k);
      if (!pose.IsSequence() || pose.size() != kArmDof)
        refuse(path, where + " must be a list of 7 joint values [rad]");
      Vector7d q;
      for (int j = 0; j < kArmDof; ++j) {
        try {
          q[j] = pose[j].as<double>();
        } catch (const YAML::Exception&) {
          refuse(path, where + ": joint " + std::to_string(j + 1) + " is not a number");
        }
      }
      if (!q.allFinite())
        refuse(path, where + " holds a non-finite joint value");
      poses[static_cast<int>(side)].push_back(q);
    }
  }
  return poses;
}

void writeFtCalibrationPoses(const std::string& path,
                             const std::array<std::vector<Vector7d>, plant::kNumSides>& poses) {
  std::ostringstream s;
  s << std::setprecision(8) << "# Joint poses of the F/T calibration [rad], joint1..joint7.\n";
  for (plant::Side side : {plant::Side::kLeft, plant::Side::kRight}) {
    s << plant::toString(side) << ":\n";
    for (const Vector7d& q : poses[static_cast<int>(side)]) {
      s << "  - [";
      for (int j = 0; j < kArmDof; ++j)
        s << q[j] << (j + 1 < kArmDof ? ", " : "]\n");
    }
  }
  writeAtomically(path, s.str());
}

}  // namespace system
}  // namespace avatar_telemanip
