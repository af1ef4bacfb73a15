// VrController (operator mode 3): the clutch maps the controller's relative motion onto the hand
// command only while the trigger is held, re-anchors on each press, limits the command's speed,
// and the button toggles the glove-like readings between the set open and closed poses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "allocation_counter.h"
#include "avatar_telemanip/control/vr_controller.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kDt = 0.001;  // [s]

const Eigen::Vector3d kHandStart(0.40, -0.20, -0.30);
const Eigen::Quaterniond kHandDown(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));

VrController makeController(const VrControllerParameters& p = {}) {
  return VrController(p, kHandStart, kHandDown);
}

void run(VrController& vr, double seconds) {
  const int ticks = static_cast<int>(std::lround(seconds / kDt));
  for (int k = 0; k < ticks; ++k)
    vr.update(kDt);
}

TEST(VrController, ReleasedTriggerLeavesTheHandWhereItIs) {
  VrController vr = makeController();
  // The controller wanders 0.3 m and turns 90 deg without the trigger.
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p(0.1 + 0.001 * k, 0.3, 0.2);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.005 * k, Eigen::Vector3d::UnitZ()));
    EXPECT_EQ(vr.moveController(p, q), VrInputStatus::kAccepted);
    vr.update(kDt);
  }
  run(vr, 1.0);
  EXPECT_FALSE(vr.engaged());
  EXPECT_LT((vr.positionTorsoHandM() - kHandStart).norm(), 1e-12);
  EXPECT_LT(vr.orientationTorsoHand().angularDistance(kHandDown), 1e-12);
}

TEST(VrController, HeldTriggerMapsTheControllersRelativeMotionOntoTheHand) {
  VrController vr = makeController();
  // The controller is far from the hand: only its motion after the press counts.
  const Eigen::Vector3d c0(1.0, 0.5, 0.2);
  const Eigen::Quaterniond r0(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  ASSERT_EQ(vr.pressTrigger(c0, r0), VrInputStatus::kAccepted);
  const Eigen::Vector3d move(0.05, 0.10, -0.02);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  ASSERT_EQ(vr.moveController(c0 + move, turn * r0), VrInputStatus::kAccepted);
  run(vr, 1.0);
  EXPECT_LT((vr.positionTorsoHandM() - (kHandStart + move)).norm(), 1e-9);
  // The hand turns by the controller's turn, about the torso's axes.
  EXPECT_LT(vr.orientationTorsoHand().angularDistance(turn * kHandDown), 1e-9);
}

TEST(VrController, ReclutchingAccumulatesTheOffsetBetweenControllerAndHand) {
  VrController vr = makeController();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d c(0.3, 0.0, 0.0);
  // Stroke 1: +0.1 m in x while held.
  vr.pressTrigger(c, q);
  vr.moveController(c + Eigen::Vector3d(0.1, 0, 0), q);
  vr.releaseTrigger();
  // The controller goes back without the trigger (the hand stays).
  vr.moveController(c, q);
  // Stroke 2: again +0.1 m in x.
  vr.pressTrigger(c, q);
  vr.moveController(c + Eigen::Vector3d(0.1, 0, 0), q);
  vr.releaseTrigger();
  run(vr, 1.0);
  // Two strokes of 0.1 m with the controller back at its start between: the hand moved 0.2 m.
  EXPECT_NEAR(vr.positionTorsoHandM().x() - kHandStart.x(), 0.2, 1e-9);
  EXPECT_NEAR(vr.positionTorsoHandM().y(), kHandStart.y(), 1e-12);
}

TEST(VrController, CommandMovesAtBoundedSpeedTowardAJumpedTarget) {
  VrControllerParameters p;
  p.max_linear_velocity_m_per_s = 0.25;
  p.max_angular_velocity_rad_per_s = 1.0;
  VrController vr = makeController(p);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  vr.pressTrigger(Eigen::Vector3d::Zero(), q);
  // A marker drag delivered as one 0.1 m jump and a 0.5 rad turn.
  vr.moveController(Eigen::Vector3d(0.0, 0.1, 0.0),
                    Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())));
  double largest_step_m = 0.0, largest_velocity_change = 0.0;
  Eigen::Vector3d last = vr.positionTorsoHandM(), last_velocity = Eigen::Vector3d::Zero();
  int ticks_to_reach = -1;
  for (int k = 1; k <= 1000; ++k) {
    vr.update(kDt);
    const Eigen::Vector3d velocity = (vr.positionTorsoHandM() - last) / kDt;
    largest_step_m = std::max(largest_step_m, (vr.positionTorsoHandM() - last).norm());
    if (ticks_to_reach < 0)
      largest_velocity_change = std::max(largest_velocity_change, (velocity - last_velocity).norm());
    last = vr.positionTorsoHandM();
    last_velocity = velocity;
    if (ticks_to_reach < 0 && (last - vr.targetPositionTorsoHandM()).norm() < 1e-12)
      ticks_to_reach = k;
  }
  EXPECT_LE(largest_step_m, 0.25 * kDt + 1e-12);
  // Up to 0.25 m/s at 2 m/s^2 (0.125 s, 15.6 mm), on at 0.25 m/s, and braking as it started:
  // 0.1 m in 0.525 s, the velocity changing by at most 2 m/s^2 * 1 ms per tick.
  EXPECT_NEAR(ticks_to_reach, 525, 5);
  EXPECT_LE(largest_velocity_change, p.max_linear_acceleration_m_per_s2 * kDt + 1e-9);
  EXPECT_LT(vr.orientationTorsoHand().angularDistance(vr.targetOrientationTorsoHand()), 1e-9);
}

// An rviz marker dragged at 30 Hz: the target jumps every 33 ms (0.15 m/s on average). With the
// acceleration bound the command glides along at about the drag's speed, instead of dashing
// after each jump at full speed and stopping: its velocity changes by at most a_max dt per
// tick, and it stays within a few millimetres of the drag.
TEST(VrController, AMarkerDraggedAt30HzGivesASmoothCommand) {
  VrControllerParameters p;
  VrController vr = makeController(p);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  vr.pressTrigger(Eigen::Vector3d::Zero(), q);
  Eigen::Vector3d last = vr.positionTorsoHandM(), last_velocity = Eigen::Vector3d::Zero();
  double largest_velocity_change = 0.0, fastest = 0.0, largest_lag_m = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    if (k % 33 == 0)
      vr.moveController(Eigen::Vector3d(0.15 * k * kDt, 0.0, 0.0), q);
    vr.update(kDt);
    const Eigen::Vector3d velocity = (vr.positionTorsoHandM() - last) / kDt;
    largest_velocity_change = std::max(largest_velocity_change, (velocity - last_velocity).norm());
    fastest = std::max(fastest, velocity.norm());
    if (k > 500)  // past the start
      largest_lag_m =
          std::max(largest_lag_m, (vr.targetPositionTorsoHandM() - vr.positionTorsoHandM()).norm());
    last = vr.positionTorsoHandM();
    last_velocity = velocity;
  }
  std::printf("FIGURE: 30 Hz drag at 0.15 m/s: fastest command %.3f m/s (bound %.2f), largest "
              "velocity change %.4f m/s per tick, largest lag %.4f m\n",
              fastest, p.max_linear_velocity_m_per_s, largest_velocity_change, largest_lag_m);
  EXPECT_LE(largest_velocity_change, p.max_linear_acceleration_m_per_s2 * kDt + 1e-9);
  EXPECT_LT(fastest, 0.30);  // not the 0.5 m/s dashes of a speed bound alone
  EXPECT_LT(largest_lag_m, 0.015);
}

TEST(VrController, ToggleClosesAndOpensTheHandInTheTransitionTime) {
  VrControllerParameters p;
  p.hand_transition_s = 0.5;
  VrController vr = makeController(p);
  EXPECT_LT((vr.gloveRad() - p.open_glove_rad).norm(), 1e-12);
  vr.toggleHand();
  EXPECT_TRUE(vr.handClosed());
  run(vr, 0.25);
  EXPECT_NEAR(vr.closure(), 0.5, 1e-9);  // half way after half the transition
  run(vr, 0.25);
  EXPECT_NEAR(vr.closure(), 1.0, 1e-9);
  EXPECT_LT((vr.gloveRad() - p.closed_glove_rad).norm(), 1e-9);
  // The index MCP flexion of the closed pose.
  EXPECT_NEAR(vr.gloveRad()[gloveIndex(1, 1)], 1.16, 1e-9);
  vr.toggleHand();
  run(vr, 0.5);
  EXPECT_NEAR(vr.closure(), 0.0, 1e-9);
  EXPECT_LT((vr.gloveRad() - p.open_glove_rad).norm(), 1e-9);
  // The hand pose is not touched by the toggles.
  EXPECT_LT((vr.positionTorsoHandM() - kHandStart).norm(), 1e-12);
}

TEST(VrController, SnapshotWithPressDragAndReleaseBetweenTwoTicksMovesTheWholeDrag) {
  VrController vr = makeController();
  VrControllerInput in;
  in.position_at_press_m = Eigen::Vector3d(0.2, 0.2, 0.2);
  in.position_m = Eigen::Vector3d(0.2, 0.25, 0.17);  // the drag's end
  in.presses = 1;
  in.trigger_held = false;  // already released
  in.toggles = 3;           // an odd number: the hand closes
  EXPECT_EQ(vr.apply(in), VrInputStatus::kAccepted);
  EXPECT_FALSE(vr.engaged());
  EXPECT_TRUE(vr.handClosed());
  run(vr, 1.0);
  EXPECT_LT((vr.positionTorsoHandM() - (kHandStart + Eigen::Vector3d(0, 0.05, -0.03))).norm(),
            1e-9);
  // The same snapshot again changes nothing (no new press, no new toggle).
  in.position_m = Eigen::Vector3d(0.5, 0.5, 0.5);
  vr.apply(in);
  run(vr, 1.0);
  EXPECT_LT((vr.positionTorsoHandM() - (kHandStart + Eigen::Vector3d(0, 0.05, -0.03))).norm(),
            1e-9);
  EXPECT_TRUE(vr.handClosed());
  // Two more toggles cancel.
  in.toggles = 5;
  vr.apply(in);
  EXPECT_TRUE(vr.handClosed());
}

TEST(VrController, NonFiniteOrNonUnitPosesAreRefusedAndCounted) {
  VrController vr = makeController();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  EXPECT_EQ(vr.pressTrigger(Eigen::Vector3d(nan, 0, 0), q), VrInputStatus::kNonFinite);
  EXPECT_FALSE(vr.engaged());
  ASSERT_EQ(vr.pressTrigger(Eigen::Vector3d::Zero(), q), VrInputStatus::kAccepted);
  EXPECT_EQ(vr.moveController(Eigen::Vector3d(0.1, 0, 0), Eigen::Quaterniond(1.1, 0, 0, 0)),
            VrInputStatus::kQuaternionNotUnit);
  EXPECT_EQ(vr.moveController(Eigen::Vector3d(0.1, 0, 0), Eigen::Quaterniond(nan, 0, 0, 0)),
            VrInputStatus::kNonFinite);
  vr.update(std::numeric_limits<double>::infinity());
  run(vr, 0.5);
  EXPECT_EQ(vr.rejectedInputs(), 3u);
  EXPECT_TRUE(vr.positionTorsoHandM().allFinite());
  EXPECT_LT((vr.positionTorsoHandM() - kHandStart).norm(), 1e-12);
  // A slightly off quaternion is normalised and accepted.
  EXPECT_EQ(vr.moveController(Eigen::Vector3d(0, 0, 0), Eigen::Quaterniond(1.0005, 0, 0, 0)),
            VrInputStatus::kAccepted);
  EXPECT_NEAR(vr.targetOrientationTorsoHand().norm(), 1.0, 1e-12);
}

TEST(VrController, TargetIsClampedToTheWorkspace) {
  VrControllerParameters p;
  p.workspace_max_m = Eigen::Vector3d(0.6, 0.9, 0.6);
  VrController vr = makeController(p);
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  vr.pressTrigger(Eigen::Vector3d::Zero(), q);
  vr.moveController(Eigen::Vector3d(5.0, 0, 0), q);
  EXPECT_DOUBLE_EQ(vr.targetPositionTorsoHandM().x(), 0.6);
}

TEST(VrController, InvalidParametersAreNamed) {
  auto expectNamed = [](const VrControllerParameters& p, const std::string& name) {
    try {
      p.validate();
      FAIL() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  VrControllerParameters p;
  p.translation_scale = 0.0;
  expectNamed(p, "translation_scale");
  p = {};
  p.max_linear_velocity_m_per_s = std::numeric_limits<double>::quiet_NaN();
  expectNamed(p, "max_linear_velocity_m_per_s");
  p = {};
  p.workspace_min_m.z() = 1.0;
  expectNamed(p, "workspace_min_m.z");
  p = {};
  p.closed_glove_rad[7] = 4.0;
  expectNamed(p, "closed_glove_rad[7]");
  EXPECT_THROW(VrController(VrControllerParameters{}, kHandStart, Eigen::Quaterniond(2, 0, 0, 0)),
               std::invalid_argument);
}

TEST(VrController, UpdateAndInputsAllocateNothing) {
  VrController vr = makeController();
  VrControllerInput in;
  in.trigger_held = true;
  const test::AllocationCounter counter;
  for (int k = 0; k < 2000; ++k) {
    in.presses = 1 + k / 500;
    in.toggles = k / 700;
    in.position_m = Eigen::Vector3d(0.0001 * k, 0.0, 0.0);
    vr.apply(in);
    vr.update(kDt);
  }
  EXPECT_EQ(counter.count(), 0);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
