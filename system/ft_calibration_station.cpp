#include "avatar_telemanip/system/ft_calibration_station.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "avatar_telemanip/station/wrist_sensor.h"
#include "avatar_telemanip/system/ft_calibration_file.h"

namespace avatar_telemanip {
namespace system {

using control::FtCalibrationError;
using plant::Side;

namespace {

constexpr std::array<Side, plant::kNumSides> kSides{Side::kLeft, Side::kRight};

std::string armPrefix(const plant::StationSimulatorConfig& config, Side side) {
  return config.station + "/" + plant::toString(side);
}

}  // namespace

void FtStationCalibrationOptions::validate() const {
  procedure.validate();
  pose_generation.validate();
  if (!(std::isfinite(table_clearance_m) && table_clearance_m > 0.0)) {
    throw std::invalid_argument("FtStationCalibrationOptions: table_clearance_m = " +
                                std::to_string(table_clearance_m) + " must be finite and > 0 [m]");
  }
  if (!(std::isfinite(max_duration_s) && max_duration_s > 0.0)) {
    throw std::invalid_argument("FtStationCalibrationOptions: max_duration_s = " +
                                std::to_string(max_duration_s) + " must be finite and > 0 [s]");
  }
}

plant::ArmModel stationArmModel(const plant::StationSimulatorConfig& config, Side side) {
  plant::ArmModelOptions options;
  options.gravity_magnitude = config.gravity_m_per_s2;
  const std::string prefix = armPrefix(config, side);
  return plant::ArmModel(config.urdf_xml, prefix + "/link0", prefix + "/hand", options);
}

FtCalibrationWorkspace stationCalibrationWorkspace(const plant::StationSimulator& sim,
                                                   Side side,
                                                   double table_clearance_m) {
  const plant::StationSimulatorConfig& config = sim.config();
  FtCalibrationWorkspace w;
  w.pose_world_base = sim.poseWorldBase(side);
  w.pose_world_torso = sim.poseWorldTorso();
  w.lateral_sign = side == Side::kLeft ? 1.0 : -1.0;
  if (config.kind == plant::StationKind::kAvatar && config.table_enabled) {
    w.min_height_in_world_m = config.table_top_centre.z() + table_clearance_m;
  } else {
    // Operator: keep above the seated operator's lap (0.40 m below the shoulders).
    w.min_height_in_world_m = w.pose_world_torso.translation().z() - 0.40;
  }
  return w;
}

FtStationCalibration calibrateStation(plant::StationSimulator& sim,
                                      const FtStationCalibrationOptions& options) {
  options.validate();
  const plant::StationSimulatorConfig& config = sim.config();
  std::vector<std::unique_ptr<plant::ArmModel>> models;
  std::vector<std::unique_ptr<FtCalibrationProcedure>> procedures;
  FtStationCalibration out;
  for (Side side : kSides) {
    const std::string prefix = armPrefix(config, side);
    try {
      models.push_back(std::make_unique<plant::ArmModel>(stationArmModel(config, side)));
      std::vector<Vector7d> poses = options.poses[static_cast<int>(side)];
      if (poses.empty()) {
        poses = generateFtCalibrationPoses(
            *models.back(), sim.armState(side).q,
            stationCalibrationWorkspace(sim, side, options.table_clearance_m),
            options.pose_generation, options.procedure.controller.joint_limit_margin_rad);
      }
      procedures.push_back(std::make_unique<FtCalibrationProcedure>(
          *models.back(), prefix + "/ft_sensor", poses, options.procedure));
    } catch (const FtCalibrationError& e) {
      throw FtCalibrationError(prefix + ": " + e.what());
    }
  }

  const std::int64_t max_ticks =
      static_cast<std::int64_t>(std::ceil(options.max_duration_s / kControlPeriodS));
  const double start_s = sim.timeS();
  std::string failures;
  Vector7d tau = Vector7d::Zero();
  for (std::int64_t tick = 0; tick < max_ticks; ++tick) {
    bool all_finished = true;
    bool any_failed = false;
    for (Side side : kSides) {
      const int i = static_cast<int>(side);
      const plant::ArmState& state = sim.armState(side);
      procedures[i]->update(state.q, state.qd, sim.ftSampleReady(side), sim.ftSample(side), tau);
      sim.arm(side).setTorqueCommand(tau);
      all_finished = all_finished && procedures[i]->finished();
      any_failed = any_failed || procedures[i]->phase() == FtCalibrationPhase::kFailed;
    }
    if (all_finished || any_failed)
      break;  // a failed side stops the run: both arms hold where they are
    sim.step();
    out.max_contact_force_n =
        std::max({out.max_contact_force_n, sim.handContactForceInWorld(Side::kLeft).norm(),
                  sim.handContactForceInWorld(Side::kRight).norm(),
                  sim.armLinkContactForceInWorld(Side::kLeft).norm(),
                  sim.armLinkContactForceInWorld(Side::kRight).norm()});
    for (Side side : kSides) {
      const plant::ArmState& state = sim.armState(side);
      if (state.mode == plant::ArmMode::kReflex) {
        throw FtCalibrationError(armPrefix(config, side) + ": the arm stopped with the " +
                                 plant::toString(state.reflex_reason) + " reflex at pose " +
                                 std::to_string(procedures[static_cast<int>(side)]->poseIndex()));
      }
    }
  }
  out.duration_s = sim.timeS() - start_s;

  const bool any_failed = std::any_of(
      procedures.begin(), procedures.end(),
      [](const auto& procedure) { return procedure->phase() == FtCalibrationPhase::kFailed; });
  for (Side side : kSides) {
    const FtCalibrationProcedure& procedure = *procedures[static_cast<int>(side)];
    const std::string prefix = armPrefix(config, side);
    FtSensorCalibration& sensor = out.sensors[static_cast<int>(side)];
    sensor.station = config.station;
    sensor.side = plant::toString(side);
    sensor.sensor_frame = prefix + "/ft_sensor";
    sensor.poses = procedure.poses();
    sensor.samples = procedure.samples();
    if (procedure.phase() == FtCalibrationPhase::kFailed) {
      failures += (failures.empty() ? "" : "; ") + prefix + ": " + procedure.error();
      continue;
    }
    if (any_failed)
      continue;  // stopped because the other side failed
    if (!procedure.finished()) {
      std::ostringstream msg;
      msg << prefix << ": the procedure did not finish within " << options.max_duration_s
          << " s (pose " << procedure.poseIndex() << " of " << procedure.poses().size() << ", "
          << toString(procedure.phase()) << ")";
      failures += (failures.empty() ? "" : "; ") + msg.str();
      continue;
    }
    try {
      sensor.result = procedure.solve();
    } catch (const FtCalibrationError& e) {
      failures += (failures.empty() ? "" : "; ") + prefix + ": " + e.what();
      continue;
    }
    const plant::ArmModel& model = *models[static_cast<int>(side)];
    const int flange = model.linkIndex(prefix + "/link8");
    const int sensor_link = model.linkIndex(sensor.sensor_frame);
    sensor.com_in_flange_m = sensor.result.com_in_sensor_m;
    if (flange >= 0 && sensor_link >= 0) {
      std::unique_ptr<plant::ArmModel> kinematics = model.clone();
      kinematics->setState(sim.armState(side).q, Vector7d::Zero(), false);
      sensor.com_in_flange_m = kinematics->linkPose(flange).inverse() *
                               kinematics->linkPose(sensor_link) * sensor.result.com_in_sensor_m;
    }
  }
  if (!failures.empty())
    throw FtCalibrationError(failures);
  if (options.set_load) {
    for (Side side : kSides) {
      const control::FtCalibrationResult& r = out.sensors[static_cast<int>(side)].result;
      sim.arm(side).setLoad(r.mass_kg, r.com_in_sensor_m);
    }
  }
  return out;
}

FtStationCalibration calibrateStationToFiles(plant::StationSimulator& sim,
                                             const FtStationCalibrationOptions& options,
                                             const std::string& output_dir) {
  FtStationCalibration calibration = calibrateStation(sim, options);
  std::filesystem::create_directories(output_dir);
  for (const FtSensorCalibration& sensor : calibration.sensors) {
    const std::string path =
        (std::filesystem::path(output_dir) / ftCalibrationFileName(sensor.station, sensor.side))
            .string();
    writeFtCalibrationFile(path, sensor);
    calibration.files.push_back(path);
  }
  return calibration;
}

std::array<control::FtCalibrationResult, plant::kNumSides> tareStation(plant::StationSimulator& sim,
                                                                       int samples) {
  // The arms are not commanded meanwhile: they stay on their brakes, as a station's robot does
  // until its controller's tare is done.
  const plant::StationSimulatorConfig& config = sim.config();
  std::vector<std::unique_ptr<station::WristSensor>> sensors;
  for (Side side : kSides) {
    sensors.push_back(std::make_unique<station::WristSensor>(
        config.urdf_xml, stationArmModel(config, side), armPrefix(config, side) + "/ft_sensor",
        samples));
  }
  std::array<bool, plant::kNumSides> done{};
  const std::int64_t max_ticks = static_cast<std::int64_t>(std::ceil(10.0 / kControlPeriodS));
  for (std::int64_t tick = 0; tick < max_ticks && !(done[0] && done[1]); ++tick) {
    for (Side side : kSides) {
      const int i = static_cast<int>(side);
      if (!done[i] && sim.ftSampleReady(side))
        done[i] = sensors[i]->addTareSample(sim.ftSample(side), sim.armState(side).q);
    }
    sim.step();
  }
  std::array<control::FtCalibrationResult, plant::kNumSides> out{};
  for (Side side : kSides) {
    const int i = static_cast<int>(side);
    if (!done[i])
      throw std::runtime_error(armPrefix(config, side) + ": the F/T tare did not finish in 10 s");
    out[i] = sensors[i]->tare().result();
  }
  return out;
}

std::array<FreeMotionWrench, plant::kNumSides> measureFreeMotionWrench(
    plant::StationSimulator& sim,
    const FtStationCalibration& calibration,
    int segments,
    double speed_rad_per_s,
    double settle_s,
    const std::array<control::FtCalibrationResult, plant::kNumSides>* tare) {
  const plant::StationSimulatorConfig& config = sim.config();
  std::array<FreeMotionWrench, plant::kNumSides> out{};
  std::vector<std::unique_ptr<JointImpedanceController>> controllers;
  std::array<std::vector<Vector7d>, plant::kNumSides> routes;
  std::array<int, plant::kNumSides> sensor_links{};
  std::array<std::size_t, plant::kNumSides> next{};
  for (Side side : kSides) {
    const int i = static_cast<int>(side);
    const std::vector<Vector7d>& poses = calibration.sensors[i].poses;
    const int n = static_cast<int>(poses.size());
    for (int k = n - 2; k >= 0 && k >= n - 1 - segments; --k)
      routes[i].push_back(poses[static_cast<std::size_t>(k)]);
    if (routes[i].empty())
      throw std::invalid_argument("measureFreeMotionWrench: the calibration has no poses");
    JointImpedanceParams params;
    params.max_joint_speed_rad_per_s = speed_rad_per_s;
    const plant::ArmModel model = stationArmModel(config, side);
    controllers.push_back(std::make_unique<JointImpedanceController>(model, params));
    sensor_links[i] = model.linkIndex(calibration.sensors[i].sensor_frame);
    controllers[i]->hold(sim.armState(side).q);
    next[i] = 0;
    out[i].min_raw_force_n = INFINITY;
  }
  const control::FtCalibration corrections[] = {
      control::FtCalibration(calibration.sensors[0].result),
      control::FtCalibration(calibration.sensors[1].result)};
  const control::FtCalibration tares[] = {
      control::FtCalibration(tare != nullptr ? (*tare)[0] : calibration.sensors[0].result),
      control::FtCalibration(tare != nullptr ? (*tare)[1] : calibration.sensors[1].result)};
  // The arms first hold still for settle_s: the new load in their gravity compensation is a
  // step in the joint torques, not free motion.
  const std::int64_t start_tick = sim.tick();
  const std::int64_t settle_ticks =
      static_cast<std::int64_t>(std::ceil(settle_s / kControlPeriodS));
  Vector7d tau = Vector7d::Zero();
  for (;;) {
    const bool settling = sim.tick() - start_tick < settle_ticks;
    bool done = true;
    for (Side side : kSides) {
      const int i = static_cast<int>(side);
      JointImpedanceController& controller = *controllers[i];
      const plant::ArmState& state = sim.armState(side);
      const bool was_moving = controller.moving();
      controller.update(state.q, state.qd, tau);
      sim.arm(side).setTorqueCommand(tau);
      if (was_moving && sim.ftSampleReady(side)) {
        const Eigen::Vector3d gravity_in_sensor =
            controller.model().linkPose(sensor_links[i]).linear().transpose() *
            controller.model().gravityInBase();
        Vector6d corrected;
        if (corrections[i].correct(sim.ftSample(side), gravity_in_sensor, corrected)) {
          FreeMotionWrench& w = out[i];
          w.max_corrected_force_n = std::max(w.max_corrected_force_n, corrected.head<3>().norm());
          w.rms_corrected_force_n += corrected.head<3>().squaredNorm();
          w.max_corrected_torque_nm =
              std::max(w.max_corrected_torque_nm, corrected.tail<3>().norm());
          const plant::FtSensorModel& sensor = sim.ftSensor(side);
          Vector6d noise_free = sensor.filteredTrueWrench();
          noise_free.head<3>() += sensor.parameters().bias_force_n;
          noise_free.tail<3>() += sensor.parameters().bias_torque_nm;
          w.max_noise_free_corrected_force_n =
              std::max(w.max_noise_free_corrected_force_n,
                       corrections[i].correct(noise_free, gravity_in_sensor).head<3>().norm());
          Vector6d tared;
          if (tare != nullptr && tares[i].correct(sim.ftSample(side), gravity_in_sensor, tared)) {
            w.tare.max_force_n = std::max(w.tare.max_force_n, tared.head<3>().norm());
            w.tare.rms_force_n += tared.head<3>().squaredNorm();
            w.tare.max_torque_nm = std::max(w.tare.max_torque_nm, tared.tail<3>().norm());
          }
          const double raw = sim.ftSample(side).head<3>().norm();
          w.min_raw_force_n = std::min(w.min_raw_force_n, raw);
          w.max_raw_force_n = std::max(w.max_raw_force_n, raw);
          w.max_joint_speed_rad_per_s =
              std::max(w.max_joint_speed_rad_per_s, state.qd.cwiseAbs().maxCoeff());
          ++w.samples;
        }
      }
      if (!settling && !controller.moving() && next[i] < routes[i].size())
        controller.moveTo(state.q, routes[i][next[i]++]);
      done = done && !settling && !controller.moving() && next[i] >= routes[i].size();
    }
    if (done)
      break;
    sim.step();
  }
  for (FreeMotionWrench& w : out) {
    w.rms_corrected_force_n = w.samples > 0 ? std::sqrt(w.rms_corrected_force_n / w.samples) : 0.0;
    w.tare.rms_force_n = w.samples > 0 ? std::sqrt(w.tare.rms_force_n / w.samples) : 0.0;
  }
  return out;
}

}  // namespace system
}  // namespace avatar_telemanip
