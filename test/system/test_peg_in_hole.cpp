// Completion of the peg-in-hole task (the user study, Fig. 11), decided from the avatar world's
// state: the aluminium bar (150 mm long, its frame at its centre, its axis along its x) is in the
// printed part's hole (the part's frame at its base, the hole along its z, 28 mm deep, 24 mm
// across) when
//  - its axis is within kMaxTiltRad of the hole's,
//  - the axis passes within kMaxLateralM of the hole's centre line at the part's top face, and
//  - its lower end lies at least kMinDepthM below that face.
// The criterion is checked here on the avatar simulator of config/scenarios/peg_in_hole.yaml: the
// bar released upright in the hole drops to the bottom and counts as inserted; the scenario's
// start (bar lying beside the part) and a bar held upright above the hole or beside it do not.
// The task is judged while the hand still holds the bar (or at its release). The simulator's bar
// is four rows of spheres along its edges (a square section: it lies on a face and does not roll,
// checked below against the same bar as a cylinder) and the hole a ring of six spheres around
// its lower end: a bar released upright with a 2 deg tilt stands in the hole, one tilted by 5 deg
// or more leans on the ring's rounded rim (measured: 18.5 deg after 3 s) rather than at the
// few degrees a 28 mm deep hole allows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "avatar_telemanip/control/vr_controller.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/system/teleop_system.h"
#include "teleop_test_support.h"

namespace avatar_telemanip {
namespace system {
namespace {

constexpr double kPegHalfLengthM = 0.075;  // [m] the bar: 20 x 20 x 150 mm
constexpr double kHoleDepthM = 0.028;      // [m] the part's top face above its base
constexpr double kMaxTiltRad = 15.0 * M_PI / 180.0;
constexpr double kMaxLateralM = 0.006;  // [m] (hole radius 12 mm, bar 11 mm)
constexpr double kMinDepthM = 0.010;    // [m] below the top face

struct PegInsertion {
  double tilt_rad = M_PI;  // angle between the bar's axis and the hole's
  double lateral_m = 1e9;  // [m] of the axis from the hole's centre line at the top face
  double depth_m = -1e9;   // [m] of the lower end below the top face (negative: above it)
  bool inserted() const {
    return tilt_rad <= kMaxTiltRad && lateral_m <= kMaxLateralM && depth_m >= kMinDepthM;
  }
};

PegInsertion pegInsertion(const Eigen::Isometry3d& pose_world_peg,
                          const Eigen::Isometry3d& pose_world_part) {
  const Eigen::Isometry3d part_peg = pose_world_part.inverse() * pose_world_peg;
  Eigen::Vector3d axis = part_peg.linear().col(0);
  if (axis.z() > 0.0)
    axis = -axis;  // pointing down, toward the bar's lower end
  PegInsertion r;
  r.tilt_rad = std::acos(std::min(1.0, -axis.z()));
  const Eigen::Vector3d lower_end = part_peg.translation() + kPegHalfLengthM * axis;
  r.depth_m = kHoleDepthM - lower_end.z();
  if (std::abs(axis.z()) > 1e-6) {
    // Where the axis crosses the top face's plane.
    const double s = (kHoleDepthM - part_peg.translation().z()) / axis.z();
    const Eigen::Vector3d crossing = part_peg.translation() + s * axis;
    r.lateral_m = std::hypot(crossing.x(), crossing.y());
  }
  return r;
}

int objectIndex(const plant::StationSimulator& station, const std::string& name) {
  for (int i = 0; i < station.objectCount(); ++i)
    if (station.objectName(i) == name)
      return i;
  return -1;
}

class PegInHoleWorld : public ::testing::Test {
 protected:
  void SetUp() override {
    const plant::Scenario scenario = test::scenario("peg_in_hole");
    plant::StationSimulatorConfig config = plant::StationSimulatorConfig::load(
        plant::StationKind::kAvatar, test::kSource, test::kUrdf + "/avatar.urdf");
    config.applyScenario(scenario);
    sim_ = std::make_unique<plant::StationSimulator>(config);
    peg_ = objectIndex(*sim_, "peg");
    part_ = objectIndex(*sim_, "hole_part");
    ASSERT_GE(peg_, 0);
    ASSERT_GE(part_, 0);
  }
  PegInsertion state() const {
    return pegInsertion(sim_->objectPoseInWorld(peg_), sim_->objectPoseInWorld(part_));
  }
  /// The bar upright (its axis along the world z), its lower end `height_m` above the part's
  /// base, `offset_m` beside the hole's centre line (world x).
  Eigen::Isometry3d upright(double height_m, double offset_m) const {
    const Eigen::Isometry3d part = sim_->objectPoseInWorld(part_);
    Eigen::Isometry3d peg = Eigen::Isometry3d::Identity();
    peg.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    peg.translation() =
        part.translation() + Eigen::Vector3d(offset_m, 0.0, height_m + kPegHalfLengthM);
    return peg;
  }
  void run(double seconds) {
    const int ticks = static_cast<int>(std::lround(seconds / kControlPeriodS));
    for (int k = 0; k < ticks; ++k)
      sim_->step();
  }

  std::unique_ptr<plant::StationSimulator> sim_;
  int peg_ = -1;
  int part_ = -1;
};

TEST_F(PegInHoleWorld, ScenarioStartWithTheBarBesideThePartIsNotInserted) {
  run(0.2);
  const PegInsertion s = state();
  std::printf("FIGURE: start: tilt %.1f deg, depth %.3f m\n", s.tilt_rad * 180 / M_PI, s.depth_m);
  EXPECT_FALSE(s.inserted());
  EXPECT_GT(s.tilt_rad, M_PI / 2 - 0.1);  // lying
}

TEST_F(PegInHoleWorld, BarReleasedUprightInTheHoleDropsToTheBottomInserted) {
  // Released 2 mm above the table inside the hole: it drops onto the table within the ring.
  sim_->setObjectPoseInWorld(peg_, upright(0.002, 0.0));
  run(0.1);
  const PegInsertion s = state();
  std::printf(
      "FIGURE: released in the hole, after 0.1 s: tilt %.2f deg, lateral %.4f m, depth %.4f m\n",
      s.tilt_rad * 180 / M_PI, s.lateral_m, s.depth_m);
  EXPECT_TRUE(s.inserted());
  // Down to the table: the bar's end (its end spheres reach the full half-length) on the top.
  EXPECT_NEAR(s.depth_m, kHoleDepthM, 0.003);
  EXPECT_LT(s.tilt_rad, 5.0 * M_PI / 180.0);
}

/// Sends the bar across the table as it lies in the scenario (axis along the world y): 0.3 m/s
/// in x, spinning about its axis as a rolling 20 mm cylinder would (30 rad/s). Returns how far
/// its centre went in the first second and in the second after it.
std::pair<double, double> sendRolling(plant::StationSimulator& sim, int peg) {
  const Eigen::Isometry3d start = sim.objectPoseInWorld(peg);
  Vector6d v = Vector6d::Zero();
  v[0] = 0.3;
  v.tail<3>() = 30.0 * Eigen::Vector3d::UnitY();
  sim.setObjectPoseInWorld(peg, start, v);
  for (int k = 0; k < 1000; ++k)
    sim.step();
  const Eigen::Isometry3d after_1s = sim.objectPoseInWorld(peg);
  for (int k = 0; k < 1000; ++k)
    sim.step();
  const Eigen::Isometry3d after_2s = sim.objectPoseInWorld(peg);
  return {(after_1s.translation() - start.translation()).norm(),
          (after_2s.translation() - after_1s.translation()).norm()};
}

TEST_F(PegInHoleWorld, BarSentRollingAcrossTheTableComesToRestOnAFace) {
  const Eigen::Isometry3d start = sim_->objectPoseInWorld(peg_);
  ASSERT_NEAR(std::abs(start.linear().col(0).y()), 1.0, 1e-6);
  const auto [travel_m, drift_m] = sendRolling(*sim_, peg_);
  const Eigen::Isometry3d end = sim_->objectPoseInWorld(peg_);
  // The reference in the same world: the bar as a cylinder (three spheres on its axis).
  const plant::Scenario scenario = test::scenario("peg_in_hole");
  plant::StationSimulatorConfig config = plant::StationSimulatorConfig::load(
      plant::StationKind::kAvatar, test::kSource, test::kUrdf + "/avatar.urdf");
  config.applyScenario(scenario);
  for (plant::WorldObject& o : config.objects)
    if (o.name == "peg")
      o.spheres = {{Eigen::Vector3d(-0.065, 0, 0), 0.01},
                   {Eigen::Vector3d(0, 0, 0), 0.01},
                   {Eigen::Vector3d(0.065, 0, 0), 0.01}};
  plant::StationSimulator cylinder_world(config);
  const auto [cylinder_travel_m, cylinder_drift_m] =
      sendRolling(cylinder_world, objectIndex(cylinder_world, "peg"));
  std::printf(
      "FIGURE: bar sent rolling at 0.3 m/s: travel %.4f m in 1 s, then %.5f m in the next 1 s "
      "(as a cylinder: %.4f m, then %.4f m); centre %.4f m above where it lay, axis z %.4f\n",
      travel_m, drift_m, cylinder_travel_m, cylinder_drift_m,
      end.translation().z() - start.translation().z(), end.linear().col(0).z());
  EXPECT_GT(cylinder_drift_m, 0.1);  // the reference keeps rolling
  EXPECT_LT(travel_m, 0.15);          // it tumbles over a few faces (measured 0.088 m)
  EXPECT_LT(drift_m, 0.0005);
  EXPECT_NEAR(end.translation().z(), start.translation().z(), 0.002);  // lies on a face
  EXPECT_LT(std::abs(end.linear().col(0).z()), 0.02);
}

TEST_F(PegInHoleWorld, ANonFiniteObjectVelocityIsRefusedAndLeavesTheObjectWhereItWas) {
  const Eigen::Isometry3d start = sim_->objectPoseInWorld(peg_);
  Vector6d v = Vector6d::Zero();
  v[4] = std::numeric_limits<double>::quiet_NaN();
  Eigen::Isometry3d moved = start;
  moved.translation().x() += 0.05;
  try {
    sim_->setObjectPoseInWorld(peg_, moved, v);
    ADD_FAILURE() << "a NaN velocity was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  }
  EXPECT_LT((sim_->objectPoseInWorld(peg_).translation() - start.translation()).norm(), 1e-12);
}

TEST_F(PegInHoleWorld, BarHeldAboveTheHoleOrBesideItIsNotInserted) {
  // Judged at the pose (no stepping): 5 mm above the top face, on the centre line.
  const Eigen::Isometry3d part = sim_->objectPoseInWorld(part_);
  const PegInsertion above = pegInsertion(upright(kHoleDepthM + 0.005, 0.0), part);
  EXPECT_NEAR(above.depth_m, -0.005, 1e-9);
  EXPECT_NEAR(above.lateral_m, 0.0, 1e-9);
  EXPECT_FALSE(above.inserted());
  // Deep enough, but 2 cm beside the hole (the bar would stand in the wall).
  const PegInsertion beside = pegInsertion(upright(0.0, 0.02), part);
  EXPECT_NEAR(beside.lateral_m, 0.02, 1e-9);
  EXPECT_FALSE(beside.inserted());
  // Just inside the limits: 11 mm deep, 5 mm off the centre line.
  EXPECT_TRUE(pegInsertion(upright(kHoleDepthM - 0.011, 0.005), part).inserted());
}

// Operator mode 3 in the whole system (TeleopSystem::setVrController, what the VrController
// nodelet does over ROS): the avatar's right hand follows the controller's strokes while the
// trigger is held, stays while it is released and the controller moves back, and the toggle
// closes the SVH.
class VrModeWholeSystem : public ::testing::Test {
 protected:
  static constexpr double kLeadInS = 3.5;  // tare 0.2 s + fade 3 s + margin
  const Eigen::Quaterniond kPalmDown{Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())};

  Eigen::Vector3d avatarHand(const TeleopSystem& s) const {
    const plant::StationSimulator& a = s.avatarStation();
    return (a.poseWorldTorso().inverse() * a.poseWorldBase(Side::kRight) *
            a.poseBaseHand(Side::kRight))
        .translation();
  }
  double meanChannelRad(const TeleopSystem& s) const {
    double sum = 0.0;
    const auto& channels = s.avatarStation().fingerChannels(Side::kRight);
    for (const auto& c : channels)
      sum += c.position_rad;
    return sum / static_cast<double>(channels.size());
  }
  void run(TeleopSystem& s, double seconds) {
    const int ticks = static_cast<int>(std::lround(seconds / kControlPeriodS));
    for (int k = 0; k < ticks; ++k)
      s.step();
  }
  /// A held stroke: the controller moves by `move_m` over `seconds`, one pose per tick.
  void stroke(TeleopSystem& s,
              control::VrController& vr,
              Eigen::Vector3d& controller_m,
              const Eigen::Vector3d& move_m,
              double seconds,
              bool held) {
    if (held)
      vr.pressTrigger(controller_m, kPalmDown);
    const int ticks = static_cast<int>(std::lround(seconds / kControlPeriodS));
    const Eigen::Vector3d start = controller_m;
    for (int k = 1; k <= ticks; ++k) {
      controller_m = start + (static_cast<double>(k) / ticks) * move_m;
      vr.moveController(controller_m, kPalmDown);
      s.step();
    }
    vr.releaseTrigger();
  }
};

TEST_F(VrModeWholeSystem, AvatarHandFollowsHeldStrokesOnlyAndTheToggleClosesTheHand) {
  const plant::Scenario scenario = test::scenario("peg_in_hole");
  TeleopSystem s(test::baseConfig(), &scenario);
  const Eigen::Vector3d home_right(0.40, -0.20, -0.30), home_left(0.40, 0.20, -0.30);
  control::VrController right({}, home_right, kPalmDown), left({}, home_left, kPalmDown);
  s.setVrController(Side::kRight, &right);
  s.setVrController(Side::kLeft, &left);
  run(s, kLeadInS);
  ASSERT_TRUE(s.running());
  const double start_error_m = (avatarHand(s) - home_right).norm();

  // The controller held somewhere else entirely: only its motion counts.
  Eigen::Vector3d controller(0.2, -0.5, 0.1);
  stroke(s, right, controller, Eigen::Vector3d(0.05, 0.10, 0.0), 1.0, true);
  run(s, 1.0);
  const Eigen::Vector3d after_stroke = avatarHand(s);
  const Eigen::Vector3d expected1 = home_right + Eigen::Vector3d(0.05, 0.10, 0.0);
  // Released: the controller goes back; the hand stays.
  stroke(s, right, controller, Eigen::Vector3d(-0.05, -0.10, 0.0), 0.5, false);
  run(s, 0.3);
  const double drift_released_m = (avatarHand(s) - after_stroke).norm();
  // Re-clutched: up 4 cm from where the hand is.
  stroke(s, right, controller, Eigen::Vector3d(0.0, 0.0, 0.04), 0.5, true);
  run(s, 1.0);
  const Eigen::Vector3d expected2 = expected1 + Eigen::Vector3d(0.0, 0.0, 0.04);
  const double error2_m = (avatarHand(s) - expected2).norm();
  // The button: the SVH closes.
  const double open_rad = meanChannelRad(s);
  right.toggleHand();
  run(s, 1.0);
  const double closed_rad = meanChannelRad(s);
  std::printf(
      "FIGURE: mode 3: start %.4f m, stroke 1 %.4f m, drift while released %.4f m, stroke 2 "
      "%.4f m; SVH mean channel %.3f -> %.3f rad\n",
      start_error_m, (after_stroke - expected1).norm(), drift_released_m, error2_m, open_rad,
      closed_rad);
  EXPECT_LT(start_error_m, 0.005);
  EXPECT_LT((after_stroke - expected1).norm(), 0.005);
  EXPECT_LT(drift_released_m, 0.002);
  EXPECT_LT(error2_m, 0.005);
  EXPECT_GT(closed_rad - open_rad, 0.3);
  EXPECT_EQ(s.avatarStation().armState(Side::kRight).mode, plant::ArmMode::kMoving);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
