// F/T calibration by least squares (Kubus et al.), and the stillness detector.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "avatar_telemanip/control/ft_calibration.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kG = 9.81;  // [m/s^2]
constexpr double kDeg = M_PI / 180.0;

struct Load {
  Eigen::Vector3d force_bias_n{3.2, -1.5, 7.8};
  Eigen::Vector3d torque_bias_nm{0.12, -0.31, 0.05};
  double mass_kg = 1.35;  // an SVH with its adapter
  Eigen::Vector3d com_in_sensor_m{0.004, -0.012, 0.085};

  Vector6d wrench(const Eigen::Vector3d& g) const {
    Vector6d w;
    w.head<3>() = force_bias_n + mass_kg * g;
    w.tail<3>() = torque_bias_nm + com_in_sensor_m.cross(mass_kg * g);
    return w;
  }
};

Eigen::Quaterniond randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

// Gravity in the sensor frame for a sensor orientation (world z up).
Eigen::Vector3d gravityInSensor(const Eigen::Quaterniond& world_sensor) {
  return world_sensor.conjugate() * Eigen::Vector3d(0.0, 0.0, -kG);
}

// A pose as the procedure records it: the mean of 100 raw samples with 0.1 N / 0.005 Nm noise,
// and the gravity vector from a kinematic model that is off by up to `tilt_error_rad`.
FtSample recordPose(const Load& load,
                    const Eigen::Vector3d& true_g,
                    std::mt19937_64& rng,
                    double tilt_error_rad = 0.05 * kDeg) {
  std::normal_distribution<double> force_noise(0.0, 0.1), torque_noise(0.0, 0.005);
  Vector6d mean = Vector6d::Zero();
  const int kSamples = 100;
  for (int k = 0; k < kSamples; ++k) {
    Vector6d w = load.wrench(true_g);
    for (int i = 0; i < 3; ++i)
      w[i] += force_noise(rng);
    for (int i = 3; i < 6; ++i)
      w[i] += torque_noise(rng);
    mean += w / kSamples;
  }
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  FtSample s;
  s.gravity_in_sensor = Eigen::AngleAxisd(tilt_error_rad, axis) * true_g;
  s.wrench_in_sensor = mean;
  return s;
}

std::vector<FtSample> randomPoses(const Load& load, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<FtSample> samples;
  for (int i = 0; i < count; ++i)
    samples.push_back(recordPose(load, gravityInSensor(randomRotation(rng)), rng));
  return samples;
}

std::string solveError(const std::vector<FtSample>& samples,
                       const FtCalibrationOptions& options = FtCalibrationOptions()) {
  try {
    FtCalibration::solve(samples, options);
  } catch (const FtCalibrationError& e) {
    return e.what();
  }
  return "";
}

TEST(FtCalibration, RecoversBiasMassAndCentreOfMassFromTwentyNoisyPoses) {
  const Load load;
  double worst_force_bias = 0, worst_torque_bias = 0, worst_mass = 0, worst_com = 0;
  double worst_condition = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const FtCalibrationResult r = FtCalibration::solve(randomPoses(load, 20, seed));
    EXPECT_EQ(r.samples, 20);
    EXPECT_GE(r.orientations, 10);  // random poses: some lie within 10 deg of another
    worst_force_bias =
        std::max(worst_force_bias, (r.force_bias_n - load.force_bias_n).cwiseAbs().maxCoeff());
    worst_torque_bias =
        std::max(worst_torque_bias, (r.torque_bias_nm - load.torque_bias_nm).cwiseAbs().maxCoeff());
    worst_mass = std::max(worst_mass, std::abs(r.mass_kg - load.mass_kg) / load.mass_kg);
    worst_com = std::max(worst_com, (r.com_in_sensor_m - load.com_in_sensor_m).norm());
    worst_condition = std::max(worst_condition, r.condition_number);
    EXPECT_LT(r.residual_force_rms_n, 0.05);
    EXPECT_LT(r.residual_torque_rms_nm, 0.005);
  }
  EXPECT_LT(worst_force_bias, 0.05);    // [N]
  EXPECT_LT(worst_torque_bias, 0.005);  // [Nm]
  EXPECT_LT(worst_mass, 0.01);
  EXPECT_LT(worst_com, 0.002);  // [m]
  EXPECT_LT(worst_condition, 10.0);
  std::printf(
      "[ figures  ] worst of 20 sets: force bias %.4f N, torque bias %.5f Nm, mass %.3f %%, com "
      "%.3f mm, condition %.2f\n",
      worst_force_bias, worst_torque_bias, 100 * worst_mass, 1000 * worst_com, worst_condition);
}

TEST(FtCalibration, ThreeOrientationsWithoutNoiseAreSolvedExactly) {
  const Load load;
  std::vector<FtSample> samples;
  for (const Eigen::Vector3d& dir :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0)}) {
    FtSample s;
    s.gravity_in_sensor = kG * dir;
    s.wrench_in_sensor = load.wrench(s.gravity_in_sensor);
    samples.push_back(s);
  }
  const FtCalibrationResult r = FtCalibration::solve(samples);
  EXPECT_LT((r.force_bias_n - load.force_bias_n).norm(), 1e-9);
  EXPECT_LT((r.torque_bias_nm - load.torque_bias_nm).norm(), 1e-9);
  EXPECT_NEAR(r.mass_kg, load.mass_kg, 1e-9);
  EXPECT_LT((r.com_in_sensor_m - load.com_in_sensor_m).norm(), 1e-9);
  EXPECT_LT(r.residual_force_rms_n, 1e-9);
}

TEST(FtCalibration, CorrectLeavesOnlyTheExternalWrench) {
  const Load load;
  const FtCalibration calibration(FtCalibration::solve(randomPoses(load, 20, 7)));
  std::mt19937_64 rng(99);
  double worst_force = 0.0, worst_torque = 0.0, raw_force = 0.0;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d g = gravityInSensor(randomRotation(rng));
    Vector6d external;
    external << 1.0, -2.0, 0.5, 0.05, 0.02, -0.1;
    const Vector6d raw = load.wrench(g) + external;
    Vector6d corrected;
    ASSERT_TRUE(calibration.correct(raw, g, corrected));
    EXPECT_EQ(corrected, calibration.correct(raw, g));
    worst_force = std::max(worst_force, (corrected - external).head<3>().norm());
    worst_torque = std::max(worst_torque, (corrected - external).tail<3>().norm());
    raw_force = std::max(raw_force, (raw - external).head<3>().norm());
  }
  EXPECT_LT(worst_force, 0.1);    // [N], against 10-20 N of bias and weight uncorrected
  EXPECT_LT(worst_torque, 0.01);  // [Nm]
  EXPECT_GT(raw_force, 10.0);
  Vector6d out = Vector6d::Constant(7.0);
  Vector6d nan_wrench = Vector6d::Zero();
  nan_wrench[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(calibration.correct(nan_wrench, Eigen::Vector3d(0, 0, -kG), out));
  EXPECT_EQ(out, Vector6d::Constant(7.0));
}

TEST(FtCalibration, OneOrTwoOrientationsAreRefused) {
  const Load load;
  std::mt19937_64 rng(3);
  std::vector<FtSample> samples;
  // 20 samples, but only two orientations (each repeated, with small kinematic noise).
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d g = (i % 2) ? Eigen::Vector3d(0, 0, -kG) : Eigen::Vector3d(kG, 0, 0);
    samples.push_back(recordPose(load, g, rng, 0.5 * kDeg));
  }
  const std::string two = solveError(samples);
  EXPECT_NE(two.find("only 2 distinct orientations"), std::string::npos) << two;
  EXPECT_NE(two.find("at least 3 needed"), std::string::npos) << two;
  samples.resize(1);
  FtCalibrationOptions one_sample;
  one_sample.min_samples = 1;
  EXPECT_NE(solveError(samples, one_sample).find("only 1 distinct orientation"), std::string::npos);
}

TEST(FtCalibration, OrientationsCloserThanTheThresholdCountAsOne) {
  const Load load;
  std::mt19937_64 rng(5);
  std::vector<FtSample> samples;
  // Three tilts within 4 deg of each other: one orientation at the default 10 deg.
  for (const double tilt : {0.0, 2.0, 4.0}) {
    const Eigen::Vector3d g =
        Eigen::AngleAxisd(tilt * kDeg, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -kG);
    samples.push_back(recordPose(load, g, rng, 0.0));
  }
  EXPECT_EQ(FtCalibration::countOrientations(samples, 10 * kDeg), 1);
  EXPECT_EQ(FtCalibration::countOrientations(samples, 1 * kDeg), 3);
  EXPECT_NE(solveError(samples).find("only 1 distinct orientation"), std::string::npos);
  // Allowed by a finer threshold, the set is refused for its conditioning (about 2 for well
  // spread poses); accepted with a looser limit, the condition number reports how bad it is.
  FtCalibrationOptions fine;
  fine.min_orientation_angle_rad = 1 * kDeg;
  const std::string refused = solveError(samples, fine);
  EXPECT_NE(refused.find("condition number"), std::string::npos) << refused;
  fine.max_condition_number = 1e5;
  const FtCalibrationResult r = FtCalibration::solve(samples, fine);
  EXPECT_GT(r.condition_number, 1e3);
  std::printf("[ figures  ] condition number of three poses within 4 deg: %.0f\n",
              r.condition_number);
}

TEST(FtCalibration, NanSamplesTooFewSamplesWrongUnitsAndWrongGravitySignAreRefused) {
  const Load load;
  std::vector<FtSample> samples = randomPoses(load, 20, 11);
  std::vector<FtSample> with_nan = samples;
  with_nan[6].wrench_in_sensor[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(solveError(with_nan).find("sample 6 has a non-finite wrench"), std::string::npos);
  with_nan = samples;
  with_nan[2].gravity_in_sensor.y() = std::numeric_limits<double>::infinity();
  EXPECT_NE(solveError(with_nan).find("sample 2 has a non-finite gravity"), std::string::npos);

  const std::vector<FtSample> two(samples.begin(), samples.begin() + 2);
  EXPECT_NE(solveError(two).find("too few samples: 2 given, at least 3"), std::string::npos);
  EXPECT_NE(solveError({}).find("too few samples"), std::string::npos);

  std::vector<FtSample> unit_vectors = samples;
  for (FtSample& s : unit_vectors)
    s.gravity_in_sensor.normalize();
  EXPECT_NE(solveError(unit_vectors).find("|gravity| = 1"), std::string::npos);

  std::vector<FtSample> accelerometer = samples;  // specific force (-g) instead of g
  for (FtSample& s : accelerometer)
    s.gravity_in_sensor = -s.gravity_in_sensor;
  EXPECT_NE(solveError(accelerometer).find("negative"), std::string::npos);

  FtCalibrationOptions bad;
  bad.min_orientations = 2;
  EXPECT_THROW(FtCalibration::solve(samples, bad), std::invalid_argument);
}

TEST(StillnessDetector, SettlesAfterADecayingVibrationAndAveragesTheWindow) {
  StillnessDetector detector{StillnessDetectorParams()};
  std::mt19937_64 rng(1);
  std::normal_distribution<double> force_noise(0.0, 0.1), torque_noise(0.0, 0.005);
  Vector6d level;
  level << 2.0, -3.0, 12.0, 0.2, -0.1, 0.05;
  int settled_at = -1;
  for (int k = 0; k < 5000 && settled_at < 0; ++k) {
    // The arm stops: a 4 Hz vibration of 3 N decaying with 0.3 s, sampled at 500 Hz.
    const double t = k * 0.002;
    Vector6d w = level;
    w[2] += 3.0 * std::exp(-t / 0.3) * std::sin(2 * M_PI * 4.0 * t);
    w[4] += 0.15 * std::exp(-t / 0.3) * std::sin(2 * M_PI * 4.0 * t);
    for (int i = 0; i < 3; ++i)
      w[i] += force_noise(rng);
    for (int i = 3; i < 6; ++i)
      w[i] += torque_noise(rng);
    if (detector.update(w) == StillnessState::kStill)
      settled_at = k;
  }
  ASSERT_GT(settled_at, 300);   // not while it still shakes (3 N e^-2 = 0.4 N at 0.6 s)
  ASSERT_LT(settled_at, 1500);  // but within 3 s
  EXPECT_LT((detector.mean() - level).head<3>().cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT(detector.stddev().head<3>().maxCoeff(), 0.2);
  EXPECT_NO_THROW(detector.throwIfTimedOut());
  std::printf("[ figures  ] still after %.2f s\n", settled_at * 0.002);
}

TEST(StillnessDetector, NeverSettlingTimesOutWithAClearError) {
  StillnessDetectorParams p;
  p.timeout_samples = 1000;
  StillnessDetector detector(p);
  int timed_out_at = -1;
  for (int k = 0; k < 2000; ++k) {
    Vector6d w = Vector6d::Zero();
    w[0] = 0.5 * std::sin(2 * M_PI * 7.0 * k * 0.002);  // a sustained 0.35 N-std vibration
    if (detector.update(w) == StillnessState::kTimedOut && timed_out_at < 0)
      timed_out_at = k + 1;
  }
  EXPECT_EQ(timed_out_at, 1000);
  EXPECT_TRUE(detector.timedOut());
  try {
    detector.throwIfTimedOut();
    FAIL() << "no exception";
  } catch (const FtCalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("did not settle within 1000 samples"), std::string::npos)
        << e.what();
  }
  detector.reset();
  EXPECT_EQ(detector.state(), StillnessState::kSettling);
  EXPECT_EQ(detector.samplesSeen(), 0u);
}

TEST(StillnessDetector, NonFiniteSampleRestartsTheWindow) {
  StillnessDetector detector{StillnessDetectorParams()};
  for (int k = 0; k < 100; ++k)
    detector.update(Vector6d::Constant(1.0));
  EXPECT_TRUE(detector.still());
  Vector6d bad = Vector6d::Constant(1.0);
  bad[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(detector.update(bad), StillnessState::kSettling);
  for (int k = 0; k < 99; ++k)
    detector.update(Vector6d::Constant(1.0));
  EXPECT_FALSE(detector.still());  // 99 samples since the NaN: the window is not full yet
  detector.update(Vector6d::Constant(1.0));
  EXPECT_TRUE(detector.still());
  StillnessDetectorParams p;
  p.window_samples = 1;
  EXPECT_THROW(StillnessDetector{p}, std::invalid_argument);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
