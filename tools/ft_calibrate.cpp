// ft_calibrate: the F/T sensor calibration (paper section 4.3) of both sensors of a station, in
// simulation. The simulator is not told the mounted load (its arms start with no load in their
// gravity compensation); the procedure moves each arm through 20 poses, identifies bias, mass
// and centre of mass of what is mounted on each sensor, hands the load to the arm, and writes
// one calibration file per sensor. On the operator station the operator's hands are out of the
// glove adapters (the adapters alone are calibrated); on the avatar station the table is
// cleared of objects.
//
// Prints a table of the simulated truth against the identified values, the residuals and the
// wrench left after correction in slow free motion (raw readings beside it), and what the
// stations' start-up tare (taken first, at the start pose) leaves in the same motion.
//
// Usage: ft_calibrate --station avatar|operator --source-dir DIR --urdf-dir DIR
//        [--output-dir DIR] [--poses FILE] [--write-poses FILE] [--free-motion-speed RAD_PER_S]
//        [--unmodelled-load KG[,X,Y,Z]]
// --unmodelled-load: each simulated hand also carries a mass the URDF does not have (at X, Y, Z
// [m] of the sensor frame; default 0.03, 0, 0.04), as a real one carries cables and screws.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/system/command_line.h"
#include "avatar_telemanip/system/ft_calibration_file.h"
#include "avatar_telemanip/system/ft_calibration_station.h"

namespace at = avatar_telemanip;
using at::plant::Side;

namespace {

struct Options {
  std::string station;
  std::string source_dir;
  std::string urdf_dir;
  std::string output_dir = "output/ft_calibration";
  std::string poses_file;
  std::string write_poses_file;
  double free_motion_speed_rad_per_s = 0.2;
  at::plant::StationSimulatorConfig::UnmodelledLoad unmodelled_load;  // on both hands
};

[[noreturn]] void usage(const std::string& message) {
  std::cerr << "ft_calibrate: " << message << "\n"
            << "usage: ft_calibrate --station avatar|operator --source-dir DIR --urdf-dir DIR\n"
               "       [--output-dir DIR] [--poses FILE] [--write-poses FILE]\n"
               "       [--free-motion-speed RAD_PER_S]  (peak joint speed of the check, 0.2)\n"
               "       [--unmodelled-load KG[,X,Y,Z]]  (on each hand, not in the URDF)\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  at::system::ArgumentWalker args(argc, argv);
  try {
    while (args.next()) {
      if (args.is("--station"))
        o.station = args.value();
      else if (args.is("--source-dir"))
        o.source_dir = args.value();
      else if (args.is("--urdf-dir"))
        o.urdf_dir = args.value();
      else if (args.is("--output-dir"))
        o.output_dir = args.value();
      else if (args.is("--poses"))
        o.poses_file = args.value();
      else if (args.is("--write-poses"))
        o.write_poses_file = args.value();
      else if (args.is("--unmodelled-load"))
        o.unmodelled_load = at::system::parseUnmodelledLoadArgument(args.arg(), args.value());
      else if (args.is("--free-motion-speed"))
        o.free_motion_speed_rad_per_s = args.number(0.01, 2.0);
      else if (args.is("--help") || args.is("-h"))
        usage("help");
      else
        args.unknown();
    }
  } catch (const at::system::UsageError& e) {
    usage(e.what());
  }
  if (o.station != "avatar" && o.station != "operator")
    usage("--station must be avatar or operator");
  if (o.source_dir.empty() || o.urdf_dir.empty())
    usage("--source-dir and --urdf-dir are required");
  return o;
}

std::string vec(const Eigen::Vector3d& v, double scale, int decimals) {
  char text[96];
  std::snprintf(text, sizeof(text), "(%.*f, %.*f, %.*f)", decimals, v.x() * scale, decimals,
                v.y() * scale, decimals, v.z() * scale);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const at::plant::StationKind kind =
        o.station == "avatar" ? at::plant::StationKind::kAvatar : at::plant::StationKind::kOperator;
    at::plant::StationSimulatorConfig config = at::plant::StationSimulatorConfig::load(
        kind, o.source_dir, o.urdf_dir + "/" + o.station + ".urdf");
    config.arm_load_from_end_effector = false;  // the load is what the calibration finds
    for (auto& arm : config.arm) {
      arm.load_mass_kg = 0.0;
      arm.load_com_in_sensor_m.setZero();
    }
    config.unmodelled_load = {o.unmodelled_load, o.unmodelled_load};
    config.human_attached = false;  // operator: the hands are out of the glove adapters
    config.objects.clear();         // avatar: the table is cleared
    at::plant::StationSimulator sim(config);

    // The start-up tare the arm stations take without a calibration file, at the start pose.
    const auto tare = at::system::tareStation(sim);
    at::system::FtStationCalibrationOptions options;
    if (!o.poses_file.empty())
      options.poses = at::system::loadFtCalibrationPoses(o.poses_file);
    const at::system::FtStationCalibration calibration =
        at::system::calibrateStationToFiles(sim, options, o.output_dir);
    if (!o.write_poses_file.empty()) {
      at::system::writeFtCalibrationPoses(
          o.write_poses_file, {calibration.sensors[0].poses, calibration.sensors[1].poses});
    }
    const auto free_motion =
        at::system::measureFreeMotionWrench(sim, calibration, 3, o.free_motion_speed_rad_per_s,
                                            0.5, &tare);

    std::printf(
        "# F/T calibration, %s station (simulated, %.1f s, largest contact force %.3f N)\n\n",
        o.station.c_str(), calibration.duration_s, calibration.max_contact_force_n);
    std::printf("| sensor | quantity | simulated | identified | error |\n|---|---|---|---|---|\n");
    for (Side side : {Side::kLeft, Side::kRight}) {
      const int i = static_cast<int>(side);
      const at::control::FtCalibrationResult& r = calibration.sensors[i].result;
      const at::plant::FtSensorParameters& p = sim.ftSensor(side).parameters();
      const std::string name = calibration.sensors[i].sensor_frame;
      const double mass = sim.endEffectorMassKg(side);
      const Eigen::Vector3d com = sim.endEffectorComInSensor(side);
      std::printf("| %s | mass [kg] | %.4f | %.4f | %.3f %% |\n", name.c_str(), mass, r.mass_kg,
                  100.0 * (r.mass_kg - mass) / mass);
      std::printf("| %s | com [mm] | %s | %s | %.3f mm |\n", name.c_str(), vec(com, 1e3, 2).c_str(),
                  vec(r.com_in_sensor_m, 1e3, 2).c_str(), 1e3 * (r.com_in_sensor_m - com).norm());
      std::printf("| %s | force bias [N] | %s | %s | %.4f N |\n", name.c_str(),
                  vec(p.bias_force_n, 1.0, 3).c_str(), vec(r.force_bias_n, 1.0, 3).c_str(),
                  (r.force_bias_n - p.bias_force_n).norm());
      std::printf("| %s | torque bias [Nm] | %s | %s | %.5f Nm |\n", name.c_str(),
                  vec(p.bias_torque_nm, 1.0, 4).c_str(), vec(r.torque_bias_nm, 1.0, 4).c_str(),
                  (r.torque_bias_nm - p.bias_torque_nm).norm());
      std::printf(
          "| %s | residual rms | | %.4f N, %.5f Nm | cond %.2f, %d poses, %d orientations |\n",
          name.c_str(), r.residual_force_rms_n, r.residual_torque_rms_nm, r.condition_number,
          r.samples, r.orientations);
      const at::system::FreeMotionWrench& w = free_motion[i];
      std::printf(
          "| %s | slow free motion (peak %.2f rad/s, %d samples) | raw force %.2f-%.2f N | "
          "corrected force max %.3f N (rms %.3f N, noise-free %.3f N), torque max %.4f Nm | |\n",
          name.c_str(), w.max_joint_speed_rad_per_s, w.samples, w.min_raw_force_n,
          w.max_raw_force_n, w.max_corrected_force_n, w.rms_corrected_force_n,
          w.max_noise_free_corrected_force_n, w.max_corrected_torque_nm);
      std::printf(
          "| %s | the same motion, tare instead (bias at the start pose, URDF load %.4f kg) | | "
          "corrected force max %.3f N (rms %.3f N), torque max %.4f Nm | |\n",
          name.c_str(), tare[i].mass_kg, w.tare.max_force_n, w.tare.rms_force_n,
          w.tare.max_torque_nm);
    }
    std::printf("\nrobot load (ArmInterface::setLoad):");
    for (const auto& sensor : calibration.sensors)
      std::printf(" %s %.4f kg at %s mm (flange);", sensor.side.c_str(), sensor.result.mass_kg,
                  vec(sensor.com_in_flange_m, 1e3, 2).c_str());
    std::printf("\nwritten:");
    for (const std::string& file : calibration.files)
      std::printf(" %s", file.c_str());
    std::printf("\n");
  } catch (const std::exception& e) {
    std::cerr << "ft_calibrate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
