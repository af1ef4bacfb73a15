// Completion of the peg-in-hole task (the user study, Fig. 11), decided from the avatar world's
// state: the aluminium bar (150 mm long, its frame at its centre, its axis along its x) is in the
// printed part's hole (the part's frame at its base, the hole along its z, 28 mm deep, 24 mm
// across) when
//  - its axis is within kMaxTiltRad of the hole's,
//  - the axis passes within kMaxLateralM of the hole's centre line at the part's top face, and
//  - its lower end lies at least kMinDepthM below that face.
// The criterion is checked here on the avatar simulator of config/scenarios/peg_in_hole.yaml: the
// bar released upright in the hole drops to the bottom and counts as inserted; the scenario's
// start (the bar upright in its stand beside the part) and a bar held upright above the hole or
// beside it do not. The simulator's bar is four rows of spheres along its edges (a square
// section: it lies on a face and does not roll, checked below against the same bar as a
// cylinder) and the bore two rings of spheres: a bar released 3 deg from upright rights itself.
// Then the task itself in the whole system, in the three operator modes of the user study.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "avatar_telemanip/control/vr_controller.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/simulated_human.h"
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

TEST_F(PegInHoleWorld, ScenarioStartWithTheBarInItsStandBesideThePartIsNotInserted) {
  run(0.5);
  const PegInsertion s = state();
  const Eigen::Isometry3d bar = sim_->objectPoseInWorld(peg_);
  std::printf("FIGURE: start: bar %.1f deg from upright in its stand, %.3f m from the hole\n",
              std::acos(std::min(1.0, std::abs(bar.linear().col(0).z()))) * 180 / M_PI,
              s.lateral_m);
  EXPECT_FALSE(s.inserted());
  EXPECT_GT(s.lateral_m, 0.1);
  EXPECT_GT(std::abs(bar.linear().col(0).z()), std::cos(5.0 * M_PI / 180.0));  // stands
}

TEST_F(PegInHoleWorld, BarReleasedUprightInTheHoleDropsToTheBottomInserted) {
  // Released 2 mm above the table inside the hole: it drops onto the table within the ring. An
  // upright bar on its end in a bore with play is not in a stable equilibrium: it tips over
  // onto the bore's wall in the first 0.1-0.2 s (by 4-16 deg at 0.1 s, depending on the last
  // digits of the world's state) and rests leaning on it, as the bar released 3 deg from upright
  // below does (11 deg). Judged once it rests.
  sim_->setObjectPoseInWorld(peg_, upright(0.002, 0.0));
  run(1.0);
  const PegInsertion s = state();
  std::printf(
      "FIGURE: released in the hole, after 1 s: tilt %.2f deg, lateral %.4f m, depth %.4f m\n",
      s.tilt_rad * 180 / M_PI, s.lateral_m, s.depth_m);
  EXPECT_TRUE(s.inserted());
  // Down to the table: the bar's end (its end spheres reach the full half-length) on the top.
  EXPECT_NEAR(s.depth_m, kHoleDepthM, 0.003);
  EXPECT_LT(s.tilt_rad, 12.0 * M_PI / 180.0);  // at most leaning on the wall
}

/// Lays the bar on the table (axis along the world y, on a face, clear of the stand, the part
/// and the hands) and sends it across: 0.3 m/s in x, spinning about its axis as a rolling 20 mm
/// cylinder would (30 rad/s). Returns how far its centre went in the first 2 s and in the
/// second after them. (It tumbles onto a face within the first second and rocks on it for some
/// tenths of a second more, by how much depends on the last digits of the world's state.)
std::pair<double, double> sendRolling(plant::StationSimulator& sim, int peg) {
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  start.translation() = sim.poseWorldTorso() * Eigen::Vector3d(0.40, -0.05, -0.35 + 0.010);
  Vector6d v = Vector6d::Zero();
  v[0] = 0.3;
  v.tail<3>() = 30.0 * Eigen::Vector3d::UnitY();
  sim.setObjectPoseInWorld(peg, start, v);
  for (int k = 0; k < 2000; ++k)
    sim.step();
  const Eigen::Isometry3d after_2s = sim.objectPoseInWorld(peg);
  for (int k = 0; k < 1000; ++k)
    sim.step();
  const Eigen::Isometry3d after_3s = sim.objectPoseInWorld(peg);
  return {(after_2s.translation() - start.translation()).norm(),
          (after_3s.translation() - after_2s.translation()).norm()};
}

TEST_F(PegInHoleWorld, BarSentRollingAcrossTheTableComesToRestOnAFace) {
  const auto [travel_m, drift_m] = sendRolling(*sim_, peg_);
  const Eigen::Isometry3d start =
      Eigen::Translation3d(sim_->poseWorldTorso() * Eigen::Vector3d(0.40, -0.05, -0.34)) *
      Eigen::Isometry3d::Identity();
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
      "FIGURE: bar sent rolling at 0.3 m/s: travel %.4f m in 2 s, then %.5f m in the next 1 s "
      "(as a cylinder: %.4f m, then %.4f m); centre %.4f m above where it lay, axis z %.4f\n",
      travel_m, drift_m, cylinder_travel_m, cylinder_drift_m,
      end.translation().z() - start.translation().z(), end.linear().col(0).z());
  EXPECT_GT(cylinder_drift_m, 0.1);  // the reference keeps rolling
  EXPECT_LT(travel_m, 0.15);         // it tumbles over a face or two (measured 0.049 m)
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

// ------------------------------------------------------------------------------------------
// Objects pressed together or dropped onto each other in the 1 ms fixed step (the avatar's
// integrator): the bar dropped flat or tilted from 4 cm onto the part, at several offsets from
// the hole, comes to rest without the step diverging, the part still lying on the table. With
// the hands' rubber-like dissipation (1 s/m) on the bar and the part instead of their own
// (0.1 s/m), most of these drops diverged within 10-100 ticks (NaN).
TEST_F(PegInHoleWorld, BarDroppedOntoThePartComesToRestWithoutTheStepDiverging) {
  int drops = 0;
  for (double offset_m : {0.0, 0.01, 0.02, 0.03, 0.04}) {
    for (double tilt_rad : {0.0, 0.3}) {
      SetUp();
      // Away from both hands' start poses (the bar's 150 mm would reach into them).
      Eigen::Isometry3d part = sim_->objectPoseInWorld(part_);
      part.translation() += sim_->poseWorldTorso().linear() * Eigen::Vector3d(0.12, -0.16, 0.0);
      sim_->setObjectPoseInWorld(part_, part);
      Eigen::Isometry3d bar = Eigen::Isometry3d::Identity();
      bar.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
      bar.translation() =
          part.translation() +
          Eigen::Vector3d(0.0, offset_m, kHoleDepthM + 0.040 + 0.075 * std::sin(tilt_rad) + 0.010);
      sim_->setObjectPoseInWorld(peg_, bar);
      ASSERT_NO_THROW(run(1.5)) << "offset " << offset_m << " m, tilt " << tilt_rad << " rad";
      const Eigen::Isometry3d part_after = sim_->objectPoseInWorld(part_);
      const Eigen::Isometry3d bar_after = sim_->objectPoseInWorld(peg_);
      EXPECT_TRUE(bar_after.matrix().allFinite());
      EXPECT_NEAR(part_after.translation().z(), part.translation().z(), 0.002)
          << "offset " << offset_m << " m, tilt " << tilt_rad << " rad";
      EXPECT_GT(part_after.linear()(2, 2), std::cos(0.05));  // still flat on the table
      EXPECT_LT((part_after.translation() - part.translation()).norm(), 0.10);
      ++drops;
    }
  }
  std::printf("FIGURE: %d drops of the bar onto the part: every one at rest, the part flat\n",
              drops);
}

// A fixed object (the partner's hand) is welded where the world was built: moving it is refused,
// naming it. A world of the default objects takes the optional ones added by name (as the
// hour-long run adds those of the scenarios it cycles); an unknown or duplicate name is refused.
// The bar's stand is free (the run parks it out of the arms' reach in the other tasks) and stays
// where it stands while the scenario's bar rests in it.
TEST_F(PegInHoleWorld, OptionalObjectsAreAddedByNameAndAFixedOneRefusesToMove) {
  const int stand = objectIndex(*sim_, "bar_stand");
  ASSERT_GE(stand, 0);
  const Eigen::Isometry3d stand_start = sim_->objectPoseInWorld(stand);
  run(1.0);
  EXPECT_LT((sim_->objectPoseInWorld(stand).translation() - stand_start.translation()).norm(),
            1e-3);

  plant::StationSimulatorConfig config = plant::StationSimulatorConfig::load(
      plant::StationKind::kAvatar, test::kSource, test::kUrdf + "/avatar.urdf");
  const std::size_t defaults = config.objects.size();
  const plant::Scenario peg_in_hole = test::scenario("peg_in_hole");
  const plant::ScenarioObject* placed = peg_in_hole.object("bar_stand");
  ASSERT_NE(placed, nullptr);
  config.addObjects({*placed});
  ASSERT_EQ(config.objects.size(), defaults + 1);
  EXPECT_FALSE(config.objects.back().fixed);
  EXPECT_THROW(config.addObjects({*placed}), std::invalid_argument);  // already there
  plant::ScenarioObject unknown = *placed;
  unknown.name = "no_such_object";
  EXPECT_THROW(config.addObjects({unknown}), std::invalid_argument);
  const plant::Scenario handshake = test::scenario("handshake");
  const plant::ScenarioObject* partner = handshake.object("partner_hand");
  ASSERT_NE(partner, nullptr);
  config.addObjects({*partner});
  EXPECT_TRUE(config.objects.back().fixed);
  plant::StationSimulator world(config);
  EXPECT_GE(objectIndex(world, "bar_stand"), 0);
  const int hand = objectIndex(world, "partner_hand");
  ASSERT_GE(hand, 0);
  const Eigen::Isometry3d where = world.objectPoseInWorld(hand);
  Eigen::Isometry3d moved = where;
  moved.translation().x() += 0.1;
  try {
    world.setObjectPoseInWorld(hand, moved);
    ADD_FAILURE() << "a fixed object was moved";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'partner_hand' is fixed"), std::string::npos) << e.what();
  }
  EXPECT_LT((world.objectPoseInWorld(hand).translation() - where.translation()).norm(), 1e-12);
  Eigen::Isometry3d stand_moved = world.objectPoseInWorld(objectIndex(world, "bar_stand"));
  stand_moved.translation().x() += 0.1;
  EXPECT_NO_THROW(world.setObjectPoseInWorld(objectIndex(world, "bar_stand"), stand_moved));
}

// A bar released a few degrees from upright in the hole stays in it, leaning on its wall: the
// bore is 24 mm wide over its depth (two rings of spheres), not only at mid-height (a single
// ring of six 14 mm spheres let the same bar fall over its lip to 31 deg, tipping the part).
TEST_F(PegInHoleWorld, BarReleasedThreeDegreesFromUprightStaysInTheHoleLeaningOnItsWall) {
  Eigen::Isometry3d bar = upright(0.0005, 0.0);
  bar.linear() =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix() *
      bar.linear();
  sim_->setObjectPoseInWorld(peg_, bar);
  run(3.0);
  const PegInsertion s = state();
  std::printf("FIGURE: released 3 deg from upright: after 3 s tilt %.2f deg, lateral %.4f m\n",
              s.tilt_rad * 180 / M_PI, s.lateral_m);
  EXPECT_TRUE(s.inserted());
  // A 20 mm bar in a 24 mm bore 28 mm deep touches the rim and the opposite wall at about 8 deg;
  // the soft walls and round spheres allow a few more.
  EXPECT_LT(s.tilt_rad, 13.0 * M_PI / 180.0);
}

// ------------------------------------------------------------------------------------------
// The task in the whole system (config/scenarios/peg_in_hole.yaml, synchronized), in the user
// study's three operator modes: 1 force feedback on, 2 force feedback off, 3 VR controllers
// (TeleopSystem::setVrController, what the VrController nodelet does over ROS: the controller
// held at the script's intended pose with the trigger held throughout, its button pressed when
// the script's grip closes and again when it opens; the closed set pose is the script's grip).
// Completed: the left hand grasped the part, the right hand grasped the bar, the bar was inserted
// (pegInsertion) while the right hand held it, and it is still inserted at the end of the task,
// after the hand let go and went home.
class PegInHoleTask : public ::testing::TestWithParam<int> {
 protected:
  static constexpr double kLeadInS = 4.0;  // tare, fade-in (as teleop_sim)

  struct Result {
    bool grasped_bar = false;     // by the right hand, at some tick
    bool grasped_part = false;    // by the left hand, at some tick
    double inserted_at_s = -1.0;  // first tick inserted while the right hand holds the bar
    PegInsertion held;            // the state at that tick
    PegInsertion end;             // at the end of the task
    int avatar_stops = 0;         // safety stops of both avatar arms
  };

  static Result run(int mode) {
    const plant::Scenario scenario = test::scenario("peg_in_hole");
    TeleopSystem s(test::baseConfig(), &scenario);
    s.setScenario(&scenario, kLeadInS);
    if (mode == 2)
      for (Side side : {Side::kLeft, Side::kRight})
        s.operatorArm(side).setForceFeedbackEnabled(false);
    std::array<std::unique_ptr<control::VrController>, kNumSides> vr;
    std::array<bool, kNumSides> vr_closed{false, false};
    if (mode == 3) {
      for (Side side : {Side::kLeft, Side::kRight}) {
        // The closed set pose: the script's grip of that hand (each finger's largest closure).
        plant::FingerArray grip{};
        for (double t = 0.0; t <= scenario.durationS(); t += 0.1) {
          const plant::IntendedHand h = scenario.sample(side, t);
          for (int f = 0; f < plant::kNumFingers; ++f)
            grip[f] = std::max(grip[f], h.finger_closure[f]);
        }
        plant::SimulatedHuman glove;
        glove.setFingerClosure(side, grip);
        control::VrControllerParameters p;
        p.closed_glove_rad = glove.gloveReadings(side);
        const plant::IntendedHand start = scenario.sample(side, 0.0);
        const Eigen::Quaterniond q(start.pose_torso_hand.linear());
        const int i = static_cast<int>(side);
        vr[i] = std::make_unique<control::VrController>(p, start.pose_torso_hand.translation(), q);
        vr[i]->pressTrigger(start.pose_torso_hand.translation(), q);
        s.setVrController(side, vr[i].get());
      }
    }
    const plant::StationSimulator& a = s.avatarStation();
    const int peg = objectIndex(a, "peg"), part = objectIndex(a, "hole_part");
    Result r;
    std::array<plant::ArmMode, kNumSides> last_mode{a.armState(Side::kLeft).mode,
                                                    a.armState(Side::kRight).mode};
    const auto ticks =
        static_cast<std::int64_t>(std::lround((kLeadInS + scenario.durationS()) / kControlPeriodS));
    for (std::int64_t k = 0; k < ticks; ++k) {
      if (mode == 3) {
        const double t = std::max(0.0, s.timeS() - kLeadInS);
        for (Side side : {Side::kLeft, Side::kRight}) {
          const int i = static_cast<int>(side);
          const plant::IntendedHand h = scenario.sample(side, t);
          vr[i]->moveController(h.pose_torso_hand.translation(),
                                Eigen::Quaterniond(h.pose_torso_hand.linear()));
          const double closure =
              *std::max_element(h.finger_closure.begin(), h.finger_closure.end());
          if ((closure > 0.5) != vr_closed[i]) {
            vr[i]->toggleHand();
            vr_closed[i] = !vr_closed[i];
          }
        }
      }
      s.step();
      const PegInsertion now = pegInsertion(a.objectPoseInWorld(peg), a.objectPoseInWorld(part));
      const bool held = a.objectGraspedBy(peg) == static_cast<int>(Side::kRight);
      r.grasped_bar = r.grasped_bar || held;
      r.grasped_part = r.grasped_part || a.objectGraspedBy(part) == static_cast<int>(Side::kLeft);
      if (held && now.inserted() && r.inserted_at_s < 0.0) {
        r.inserted_at_s = s.timeS() - kLeadInS;
        r.held = now;
      }
      for (Side side : {Side::kLeft, Side::kRight}) {
        const plant::ArmMode m = a.armState(side).mode;
        if (m == plant::ArmMode::kReflex && last_mode[static_cast<int>(side)] != m)
          ++r.avatar_stops;
        last_mode[static_cast<int>(side)] = m;
      }
    }
    r.end = pegInsertion(a.objectPoseInWorld(peg), a.objectPoseInWorld(part));
    return r;
  }
};

TEST_P(PegInHoleTask, BothObjectsAreGraspedAndTheBarEndsInTheHole) {
  const int mode = GetParam();
  const Result r = run(mode);
  std::printf(
      "FIGURE: peg-in-hole, operator mode %d: part grasped %d, bar grasped %d; inserted while "
      "held at %.2f s (tilt %.1f deg, lateral %.4f m, depth %.4f m); at the end tilt %.1f deg, "
      "lateral %.4f m, depth %.4f m; avatar stops %d\n",
      mode, r.grasped_part, r.grasped_bar, r.inserted_at_s, r.held.tilt_rad * 180 / M_PI,
      r.held.lateral_m, r.held.depth_m, r.end.tilt_rad * 180 / M_PI, r.end.lateral_m, r.end.depth_m,
      r.avatar_stops);
  EXPECT_TRUE(r.grasped_part);
  EXPECT_TRUE(r.grasped_bar);
  EXPECT_GT(r.inserted_at_s, 0.0);
  EXPECT_TRUE(r.end.inserted());
  EXPECT_EQ(r.avatar_stops, 0);
}

std::string modeName(const ::testing::TestParamInfo<int>& info) {
  switch (info.param) {
    case 1:
      return "ForceFeedbackOn";
    case 2:
      return "ForceFeedbackOff";
    default:
      return "VrController";
  }
}

INSTANTIATE_TEST_SUITE_P(OperatorModes, PegInHoleTask, ::testing::Values(1, 2, 3), modeName);

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
