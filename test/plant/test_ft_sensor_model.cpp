// The wrist F/T sensor model alone and mounted in the station simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "avatar_telemanip/plant/ft_sensor_model.h"
#include "avatar_telemanip/plant/station_simulator.h"

namespace avatar_telemanip {
namespace plant {
namespace {

const std::string kSource = AVATAR_TELEMANIP_SOURCE_DIR;
const std::string kUrdf = AVATAR_TELEMANIP_URDF_DIR;

TEST(FtSensorModel, PublishesEveryOtherTickAt500Hz) {
  FtSensorModel sensor;
  int published = 0;
  for (int k = 0; k < 1000; ++k) {
    const bool fresh = sensor.update(Vector6d::Zero());
    EXPECT_EQ(fresh, k % 2 == 0) << k;
    published += fresh ? 1 : 0;
  }
  EXPECT_EQ(published, 500);
  EXPECT_EQ(sensor.sampleCount(), 500u);
}

TEST(FtSensorModel, LowPassIsThreeDecibelsDownAt15Hz) {
  FtSensorParameters p;
  p.noise_force_std_n = 0.0;
  p.noise_torque_std_nm = 0.0;
  FtSensorModel sensor(p);
  double peak_15 = 0.0, peak_2 = 0.0, peak_60 = 0.0;
  auto run = [&](double hz, double& peak) {
    sensor.reset();
    for (int k = 0; k < 4000; ++k) {
      Vector6d w = Vector6d::Zero();
      w[2] = std::sin(2.0 * M_PI * hz * k * 1e-3);
      sensor.update(w);
      if (k > 2000)
        peak = std::max(peak, std::abs(sensor.filteredTrueWrench()[2]));
    }
  };
  run(15.0, peak_15);
  run(2.0, peak_2);
  run(60.0, peak_60);
  EXPECT_NEAR(peak_15, 1.0 / std::sqrt(2.0), 0.02);  // cut-off
  EXPECT_NEAR(peak_2, 1.0, 0.01);                    // pass band
  EXPECT_LT(peak_60, 0.08);                          // 2nd order: -24 dB two octaves up
}

TEST(FtSensorModel, BiasAndSeededNoiseAreDeterministic) {
  FtSensorParameters p;
  p.seed = 42;
  FtSensorModel a(p), b(p);
  p.seed = 43;
  FtSensorModel c(p);
  Vector6d wrench;
  wrench << 1.0, -2.0, 9.81, 0.1, 0.0, -0.05;
  double sum_sq = 0.0, sum = 0.0;
  int n = 0;
  bool c_differs = false;
  for (int k = 0; k < 20000; ++k) {
    a.update(wrench);
    b.update(wrench);
    c.update(wrench);
    ASSERT_EQ(a.sample(), b.sample()) << k;  // bit for bit
    c_differs = c_differs || a.sample() != c.sample();
    if (k % 2 == 0) {
      const double e = a.sample()[0] - wrench[0] - a.parameters().bias_force_n[0];
      sum += e;
      sum_sq += e * e;
      ++n;
    }
  }
  EXPECT_TRUE(c_differs);
  const double mean = sum / n;
  const double stddev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.005);                                 // [N] the bias is exact
  EXPECT_NEAR(stddev, a.parameters().noise_force_std_n, 0.005);  // [N]
}

TEST(FtSensorModel, ParameterValidationNamesTheParameter) {
  FtSensorParameters p;
  p.sample_rate_hz = 300.0;  // not a divisor of 1 kHz
  try {
    FtSensorModel sensor(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample_rate_hz"), std::string::npos) << e.what();
  }
  FtSensorParameters q;
  q.cutoff_hz = 600.0;
  EXPECT_THROW(FtSensorModel{q}, std::invalid_argument);
}

/// Mean of the published samples over `ticks` ticks of zero torque command.
Vector6d meanSample(StationSimulator& sim, Side side, int ticks) {
  Vector6d sum = Vector6d::Zero();
  int n = 0;
  for (int k = 0; k < ticks; ++k) {
    sim.arm(Side::kLeft).setTorqueCommand(Vector7d::Zero());
    sim.arm(Side::kRight).setTorqueCommand(Vector7d::Zero());
    sim.step();
    if (sim.ftSampleReady(side)) {
      sum += sim.ftSample(side);
      ++n;
    }
  }
  return sum / n;
}

TEST(FtSensorModel, StaticSensorReadsTheMountedWeightWithinOnePercent) {
  for (StationKind kind : {StationKind::kAvatar, StationKind::kOperator}) {
    const bool avatar = kind == StationKind::kAvatar;
    StationSimulatorConfig config = StationSimulatorConfig::load(
        kind, kSource, kUrdf + (avatar ? "/avatar.urdf" : "/operator.urdf"));
    config.objects.clear();
    StationSimulator sim(config);
    for (Side side : {Side::kLeft, Side::kRight}) {
      const Vector6d mean = meanSample(sim, side, 400);
      const FtSensorParameters& p = sim.ftSensor(side).parameters();
      const Eigen::Vector3d force = mean.head<3>() - p.bias_force_n;
      // Gravity on the end-effector, in the sensor frame.
      const Eigen::Matrix3d r_world_sensor =
          (sim.poseWorldBase(side) * sim.poseBaseSensor(side)).linear();
      const Eigen::Vector3d weight =
          r_world_sensor.transpose() * Eigen::Vector3d(0, 0, -9.81 * sim.endEffectorMassKg(side));
      EXPECT_LT((force - weight).norm(), 0.01 * weight.norm())
          << (avatar ? "avatar " : "operator ") << toString(side) << ": read " << force.transpose()
          << " N, weight " << weight.transpose() << " N";
      // The moment of the weight about the sensor origin.
      const Eigen::Vector3d moment = mean.tail<3>() - p.bias_torque_nm;
      const Eigen::Vector3d expected = sim.endEffectorComInSensor(side).cross(weight);
      EXPECT_LT((moment - expected).norm(), 0.01 * weight.norm() * 0.1 + 0.002)
          << toString(side) << " moment " << moment.transpose() << " vs " << expected.transpose();
    }
  }
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
