// The F/T calibration procedure on the simulated stations: it identifies what is mounted on all
// four sensors (the simulator is not told the load), the correction leaves a fraction of a
// newton in slow free motion, and bad input stops it with an error and no file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "avatar_telemanip/control/ft_calibration.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/system/ft_calibration_file.h"
#include "avatar_telemanip/system/ft_calibration_procedure.h"
#include "avatar_telemanip/system/ft_calibration_station.h"
#include "avatar_telemanip/system/joint_impedance_controller.h"

namespace avatar_telemanip {
namespace system {
namespace {

using plant::Side;
using plant::StationKind;

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;
constexpr Side kSides[] = {Side::kLeft, Side::kRight};

// The station before its calibration: the arms' gravity compensation assumes no load, the
// operator's hands are out of the glove adapters, the avatar's table is cleared.
plant::StationSimulatorConfig uncalibratedConfig(StationKind kind) {
  const std::string station = kind == StationKind::kAvatar ? "avatar" : "operator";
  plant::StationSimulatorConfig c =
      plant::StationSimulatorConfig::load(kind, kSource, kUrdf + "/" + station + ".urdf");
  c.arm_load_from_end_effector = false;
  for (auto& arm : c.arm) {
    arm.load_mass_kg = 0.0;
    arm.load_com_in_sensor_m.setZero();
  }
  c.human_attached = false;
  c.objects.clear();
  return c;
}

std::string freshDirectory(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("ftcal_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

int filesIn(const std::string& dir) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++n;
  }
  return n;
}

struct StationRun {
  std::unique_ptr<plant::StationSimulator> sim;
  std::array<control::FtCalibrationResult, plant::kNumSides> tare{};  // taken first
  FtStationCalibration calibration;
  std::array<FreeMotionWrench, plant::kNumSides> free_motion{};  // with the tare's beside it
  std::string output_dir;
};

std::unique_ptr<StationRun> calibrate(plant::StationSimulatorConfig config,
                                      const std::string& name) {
  auto r = std::make_unique<StationRun>();
  r->sim = std::make_unique<plant::StationSimulator>(config);
  r->output_dir = freshDirectory(name);
  r->tare = tareStation(*r->sim);
  r->calibration = calibrateStationToFiles(*r->sim, FtStationCalibrationOptions(), r->output_dir);
  r->free_motion = measureFreeMotionWrench(*r->sim, r->calibration, 2, 0.2, 0.5, &r->tare);
  return r;
}

// One calibration per station, shared by the tests that inspect it.
const StationRun& run(StationKind kind) {
  static std::unique_ptr<StationRun> runs[2];
  std::unique_ptr<StationRun>& r = runs[kind == StationKind::kAvatar ? 0 : 1];
  if (!r)
    r = calibrate(uncalibratedConfig(kind), kind == StationKind::kAvatar ? "avatar" : "operator");
  return *r;
}

void expectRecovered(StationKind kind) {
  const StationRun& r = run(kind);
  for (Side side : kSides) {
    const FtSensorCalibration& s = r.calibration.sensors[static_cast<int>(side)];
    const control::FtCalibrationResult& result = s.result;
    const double true_mass = r.sim->endEffectorMassKg(side);
    const Eigen::Vector3d true_com = r.sim->endEffectorComInSensor(side);
    const plant::FtSensorParameters& p = r.sim->ftSensor(side).parameters();
    const double mass_error = std::abs(result.mass_kg - true_mass) / true_mass;
    const double com_error_m = (result.com_in_sensor_m - true_com).norm();
    const double force_bias_error_n = (result.force_bias_n - p.bias_force_n).norm();
    const double torque_bias_error_nm = (result.torque_bias_nm - p.bias_torque_nm).norm();
    EXPECT_LT(mass_error, 0.02) << s.sensor_frame << ": " << result.mass_kg << " kg, true "
                                << true_mass << " kg";
    EXPECT_LT(com_error_m, 0.003) << s.sensor_frame << ": " << result.com_in_sensor_m.transpose()
                                  << ", true " << true_com.transpose();
    EXPECT_LT(force_bias_error_n, 0.05) << s.sensor_frame;
    EXPECT_LT(torque_bias_error_nm, 0.005) << s.sensor_frame;
    EXPECT_EQ(result.samples, 20);
    EXPECT_LT(result.condition_number, 5.0);
    std::printf(
        "FIGURE: %s mass %.4f kg (true %.4f kg, error %.3f %%), com error %.3f mm, "
        "force bias error %.4f N, torque bias error %.5f Nm, residual %.4f N / %.5f Nm, "
        "condition %.2f, %d orientations, %.1f s simulated\n",
        s.sensor_frame.c_str(), result.mass_kg, true_mass, 100.0 * mass_error, 1e3 * com_error_m,
        force_bias_error_n, torque_bias_error_nm, result.residual_force_rms_n,
        result.residual_torque_rms_nm, result.condition_number, result.orientations,
        r.calibration.duration_s);
  }
}

void expectCorrectedInFreeMotion(StationKind kind) {
  const StationRun& r = run(kind);
  for (Side side : kSides) {
    const FreeMotionWrench& w = r.free_motion[static_cast<int>(side)];
    const std::string& name = r.calibration.sensors[static_cast<int>(side)].sensor_frame;
    ASSERT_GT(w.samples, 1000) << name;
    EXPECT_GT(w.max_joint_speed_rad_per_s, 0.1) << name << ": the arm hardly moved";
    EXPECT_LT(w.max_corrected_force_n, 0.3) << name;
    // Without the sensor's noise what is left is the hand's inertia and the sensor's lag.
    EXPECT_LT(w.max_noise_free_corrected_force_n, 0.1) << name;
    EXPECT_GT(w.min_raw_force_n, 2.0) << name << ": uncorrected, the sensor reads newtons";
    std::printf(
        "FIGURE: %s slow free motion (peak %.2f rad/s, %d samples): corrected |f| max "
        "%.3f N rms %.3f N (noise-free max %.3f N), |t| max %.4f Nm; uncorrected |f| "
        "%.2f-%.2f N\n",
        name.c_str(), w.max_joint_speed_rad_per_s, w.samples, w.max_corrected_force_n,
        w.rms_corrected_force_n, w.max_noise_free_corrected_force_n, w.max_corrected_torque_nm,
        w.min_raw_force_n, w.max_raw_force_n);
  }
}

TEST(FtCalibrationProcedure, AvatarHandsMassWithin2PercentAndComWithin3mm) {
  expectRecovered(StationKind::kAvatar);
}

TEST(FtCalibrationProcedure, OperatorGloveAdaptersMassWithin2PercentAndComWithin3mm) {
  expectRecovered(StationKind::kOperator);
}

TEST(FtCalibrationProcedure, AvatarCorrectedWrenchInSlowFreeMotionStaysUnder0p3N) {
  expectCorrectedInFreeMotion(StationKind::kAvatar);
}

TEST(FtCalibrationProcedure, OperatorCorrectedWrenchInSlowFreeMotionStaysUnder0p3N) {
  expectCorrectedInFreeMotion(StationKind::kOperator);
}

// Where the URDF has the mounted load right (the simulation's own), the start-up tare corrects as
// well as the calibration; where the hand carries 0.15 kg the URDF does not (a cable loom 3 cm
// beside the hand), the tare takes it for bias at the start pose and leaves its weight's turn in
// the reading as the hand turns, while the calibration finds the load.
TEST(FtCalibrationProcedure, WithAnUnmodelledLoadOnlyTheCalibrationCorrectsInFreeMotion) {
  for (Side side : kSides) {
    const FreeMotionWrench& w = run(StationKind::kAvatar).free_motion[static_cast<int>(side)];
    EXPECT_LT(w.tare.max_force_n, 0.4) << "tare, URDF load right";
  }
  plant::StationSimulatorConfig config = uncalibratedConfig(StationKind::kAvatar);
  for (auto& load : config.unmodelled_load) {
    load.mass_kg = 0.15;
    load.com_in_sensor_m = Eigen::Vector3d(0.03, 0.0, 0.04);
  }
  const std::unique_ptr<StationRun> r = calibrate(config, "avatar_unmodelled");
  for (Side side : kSides) {
    const int i = static_cast<int>(side);
    const FreeMotionWrench& w = r->free_motion[i];
    const double true_mass = r->sim->endEffectorMassKg(side);
    EXPECT_NEAR(true_mass - r->tare[i].mass_kg, 0.15, 1e-9) << "the tare's URDF load";
    EXPECT_LT(std::abs(r->calibration.sensors[i].result.mass_kg - true_mass) / true_mass, 0.02);
    ASSERT_GT(w.samples, 1000);
    EXPECT_LT(w.max_corrected_force_n, 0.3) << "calibrated";
    EXPECT_GT(w.tare.rms_force_n, 1.0) << "tared";
    std::printf("FIGURE: avatar/%s/ft_sensor with 0.15 kg unmodelled, slow free motion: "
                "calibrated |f| max %.3f N rms %.3f N; tared |f| max %.3f N rms %.3f N\n",
                plant::toString(side), w.max_corrected_force_n, w.rms_corrected_force_n,
                w.tare.max_force_n, w.tare.rms_force_n);
  }
}

TEST(FtCalibrationProcedure, PosesKeepClearOfTheTableAndTheJointLimits) {
  const StationRun& r = run(StationKind::kAvatar);
  EXPECT_EQ(r.calibration.max_contact_force_n, 0.0);
  for (Side side : kSides) {
    const plant::ArmModel model = stationArmModel(r.sim->config(), side);
    const FtCalibrationWorkspace workspace =
        stationCalibrationWorkspace(*r.sim, side, FtStationCalibrationOptions().table_clearance_m);
    double lowest_clearance = 1e9;
    for (const Vector7d& q : r.calibration.sensors[static_cast<int>(side)].poses) {
      lowest_clearance = std::min(lowest_clearance, workspaceClearance(model, workspace, q));
      for (int j = 0; j < kArmDof; ++j) {
        EXPECT_GE(q[j], model.lowerLimits()[j] + 0.2);
        EXPECT_LE(q[j], model.upperLimits()[j] - 0.2);
      }
    }
    EXPECT_GE(lowest_clearance, 0.0);
    std::printf(
        "FIGURE: avatar/%s poses: smallest workspace clearance %.3f m, largest contact "
        "force during the procedure %.3g N\n",
        plant::toString(side), lowest_clearance, r.calibration.max_contact_force_n);
  }
}

TEST(FtCalibrationProcedure, WrittenFilesLoadBackAndTheArmsUseTheIdentifiedLoad) {
  const StationRun& r = run(StationKind::kAvatar);
  ASSERT_EQ(r.calibration.files.size(), 2u);
  for (Side side : kSides) {
    const FtSensorCalibration& s = r.calibration.sensors[static_cast<int>(side)];
    std::string frame;
    const control::FtCalibrationResult loaded =
        loadFtCalibrationFile(r.calibration.files[static_cast<int>(side)], frame);
    EXPECT_EQ(frame, s.sensor_frame);
    EXPECT_NEAR(loaded.mass_kg, s.result.mass_kg, 1e-8);
    EXPECT_LT((loaded.com_in_sensor_m - s.result.com_in_sensor_m).norm(), 1e-8);
    EXPECT_LT((loaded.force_bias_n - s.result.force_bias_n).norm(), 1e-8);
    EXPECT_LT((loaded.torque_bias_nm - s.result.torque_bias_nm).norm(), 1e-8);
    EXPECT_NEAR(loaded.condition_number, s.result.condition_number, 1e-6);
    const plant::ArmInterfaceParameters& arm = r.sim->arm(side).parameters();
    EXPECT_DOUBLE_EQ(arm.load_mass_kg, s.result.mass_kg);
    EXPECT_EQ(arm.load_com_in_sensor_m, s.result.com_in_sensor_m);
  }
}

TEST(FtCalibrationProcedure, FewerThanThreeOrientationsAreRefusedBeforeMovingAndWriteNoFile) {
  plant::StationSimulator sim(uncalibratedConfig(StationKind::kOperator));
  FtStationCalibrationOptions options;
  for (Side side : kSides) {
    const Vector7d home = sim.armState(side).q;
    Vector7d tilted = home;
    tilted[5] += 0.5;
    for (int k = 0; k < 10; ++k) {
      options.poses[static_cast<int>(side)].push_back(home);
      options.poses[static_cast<int>(side)].push_back(tilted);
    }
  }
  const std::string dir = freshDirectory("two_orientations");
  const std::int64_t tick = sim.tick();
  try {
    calibrateStationToFiles(sim, options, dir);
    ADD_FAILURE() << "two orientations were accepted";
  } catch (const control::FtCalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("only 2 distinct sensor orientations"), std::string::npos) << what;
    EXPECT_NE(what.find("operator/left"), std::string::npos) << what;
    std::printf("FIGURE: two orientations: \"%s\"\n", what.c_str());
  }
  EXPECT_EQ(sim.tick(), tick) << "the arm moved";
  EXPECT_EQ(filesIn(dir), 0);
}

TEST(FtCalibrationProcedure, NonFinitePoseInThePoseFileIsRefusedWithItsPlace) {
  const std::string dir = freshDirectory("pose_file");
  const std::string path = dir + "/poses.yaml";
  {
    std::ofstream f(path);
    f << "left:\n  - [0, 0.3, 0, -2.0, 0, 2.0, 0]\n  - [0, .nan, 0, -2.0, 0, 2.0, 0]\n";
  }
  try {
    loadFtCalibrationPoses(path);
    ADD_FAILURE() << "a NaN pose was accepted";
  } catch (const control::FtCalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("left pose 1"), std::string::npos) << e.what();
  }
}

TEST(FtCalibrationProcedure, NanSampleStopsTheProcedureWithAnErrorNamingIt) {
  plant::StationSimulator sim(uncalibratedConfig(StationKind::kOperator));
  const Side side = Side::kRight;
  const plant::ArmModel model = stationArmModel(sim.config(), side);
  const Vector7d home = sim.armState(side).q;
  std::vector<Vector7d> poses;
  for (double dq6 : {-0.4, 0.0, 0.4}) {
    for (double dq7 : {-0.6, 0.6}) {
      Vector7d q = home;
      q[5] += dq6;
      q[6] += dq7;
      poses.push_back(q);
    }
  }
  FtCalibrationProcedure procedure(model, "operator/right/ft_sensor", poses,
                                   FtCalibrationProcedureParams());
  Vector7d tau;
  int samples = 0;
  int ticks = 0;
  for (; ticks < 20000 && !procedure.finished(); ++ticks) {
    Vector6d sample = sim.ftSample(side);
    const bool ready = sim.ftSampleReady(side);
    if (ready && procedure.poseIndex() == 2 && ++samples == 30)
      sample[2] = std::numeric_limits<double>::quiet_NaN();  // a dropped frame read as NaN
    procedure.update(sim.armState(side).q, sim.armState(side).qd, ready, sample, tau);
    ASSERT_TRUE(tau.allFinite());
    sim.arm(side).setTorqueCommand(tau);
    sim.arm(Side::kLeft).setTorqueCommand(Vector7d::Zero());
    sim.step();
  }
  ASSERT_EQ(procedure.phase(), FtCalibrationPhase::kFailed) << toString(procedure.phase());
  EXPECT_EQ(procedure.poseIndex(), 2);
  EXPECT_EQ(procedure.samples().size(), 2u);
  const std::string what = procedure.error();
  EXPECT_NE(what.find("non-finite sample"), std::string::npos) << what;
  EXPECT_THROW(procedure.solve(), control::FtCalibrationError);
  std::printf("FIGURE: NaN sample: \"%s\"\n", what.c_str());
}

TEST(FtCalibrationProcedure, SensorThatNeverSettlesTimesOutWithItsSpreadAndWritesNoFile) {
  plant::StationSimulatorConfig config = uncalibratedConfig(StationKind::kOperator);
  config.ft[static_cast<int>(Side::kLeft)].noise_force_std_n = 2.0;  // a loose connector
  plant::StationSimulator sim(config);
  FtStationCalibrationOptions options;
  options.procedure.stillness.timeout_samples = 1000;  // 2 s at 500 Hz
  const std::string dir = freshDirectory("never_settles");
  try {
    calibrateStationToFiles(sim, options, dir);
    ADD_FAILURE() << "a noisy sensor was calibrated";
  } catch (const control::FtCalibrationError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("operator/left"), std::string::npos) << what;
    EXPECT_NE(what.find("did not settle"), std::string::npos) << what;
    EXPECT_EQ(what.find("operator/right"), std::string::npos) << what;
    std::printf("FIGURE: never settles: \"%s\"\n", what.c_str());
  }
  EXPECT_EQ(filesIn(dir), 0);
}

TEST(JointImpedanceController, RefusesGoalsInsideTheLimitMarginAndMovesBelowItsSpeedLimit) {
  plant::StationSimulator sim(uncalibratedConfig(StationKind::kOperator));
  const Side side = Side::kRight;
  const plant::ArmModel model = stationArmModel(sim.config(), side);
  JointImpedanceParams params;
  JointImpedanceController controller(model, params);
  const Vector7d home = sim.armState(side).q;
  Vector7d at_limit = home;
  at_limit[5] = model.upperLimits()[5] - 0.5 * params.joint_limit_margin_rad;
  EXPECT_FALSE(controller.moveTo(home, at_limit));
  Vector7d nan_goal = home;
  nan_goal[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(controller.moveTo(home, nan_goal));
  Vector7d goal = home;
  goal[4] -= 0.6;
  goal[6] += 0.8;
  ASSERT_TRUE(controller.moveTo(home, goal));
  EXPECT_NEAR(controller.moveDurationS(), 1.875 * 0.8 / params.max_joint_speed_rad_per_s, 1e-12);
  double peak_speed = 0.0;
  double largest_torque_step = 0.0;
  Vector7d tau = Vector7d::Zero(), previous = Vector7d::Zero();
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(controller.update(sim.armState(side).q, sim.armState(side).qd, tau),
              JointControlStatus::kOk);
    largest_torque_step = std::max(largest_torque_step, (tau - previous).cwiseAbs().maxCoeff());
    previous = tau;
    sim.arm(side).setTorqueCommand(tau);
    sim.arm(Side::kLeft).setTorqueCommand(Vector7d::Zero());
    sim.step();
    peak_speed = std::max(peak_speed, sim.armState(side).qd.cwiseAbs().maxCoeff());
  }
  const double error_rad = (sim.armState(side).q - goal).cwiseAbs().maxCoeff();
  EXPECT_LT(peak_speed, 1.1 * params.max_joint_speed_rad_per_s);
  EXPECT_LE(largest_torque_step, params.torque_rate_limit_nm_per_s * params.period_s + 1e-12);
  EXPECT_LT(error_rad, 0.05);
  EXPECT_EQ(controller.update(nan_goal, Vector7d::Zero(), tau),
            JointControlStatus::kNonFiniteState);
  std::printf(
      "FIGURE: joint impedance move of 0.8 rad: peak joint speed %.3f rad/s (limit %.1f), "
      "largest torque step %.3f Nm per tick, final error %.4f rad\n",
      peak_speed, params.max_joint_speed_rad_per_s, largest_torque_step, error_rad);
}

TEST(FtCalibrationProcedure, CalibrationFileWithAMissingOrNonFiniteKeyIsRefused) {
  const std::string dir = freshDirectory("bad_file");
  const std::string good =
      "sensor_frame: avatar/left/ft_sensor\nforce_bias_n: [1, 2, 3]\ntorque_bias_nm: [0.1, 0.2, "
      "0.3]\nmass_kg: 1.0\ncom_in_sensor_m: [0, 0, 0.1]\nresidual_force_rms_n: 0.01\n"
      "residual_torque_rms_nm: 0.001\ncondition_number: 2.5\nsamples: 20\norientations: 20\n";
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  EXPECT_NEAR(loadFtCalibrationFile(write("good.yaml", good)).com_in_sensor_m.z(), 0.1, 1e-12);
  auto refusal = [&](const std::string& name, const std::string& text) {
    try {
      loadFtCalibrationFile(write(name, text));
    } catch (const control::FtCalibrationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::string missing = good;
  missing.erase(missing.find("mass_kg"), std::string("mass_kg: 1.0\n").size());
  EXPECT_NE(refusal("missing.yaml", missing).find("'mass_kg'"), std::string::npos);
  std::string nan = good;
  nan.replace(nan.find("[0, 0, 0.1]"), 11, "[0, .nan, 0.1]");
  EXPECT_NE(refusal("nan.yaml", nan).find("com_in_sensor_m"), std::string::npos);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
