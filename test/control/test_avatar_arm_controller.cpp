// The avatar arm controller's states on the test plant: start, command loss and holding, the
// 3 s fade toward the latest command, goal jumps, the null-space posture, the feedback, and an
// update() that allocates nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include <Eigen/Dense>

#include "avatar_telemanip/control/pose_interpolation.h"
#include "test_avatar_arm_controller_harness.h"

// Counts the program's allocations, so a test can prove that update() allocates nothing.
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace avatar_telemanip {
namespace avatar_test {
namespace {

using control::AvatarArmState;

constexpr int kFadeTicks = 3000;    // 3 s at 1 kHz
constexpr int kTimeoutTicks = 100;  // 100 ms

SinePath movingPath() {
  SinePath path;
  path.amplitude_m = Eigen::Vector3d(0.05, 0.10, 0.08);
  path.frequency_hz = Eigen::Vector3d(0.5, 0.3, 0.4);
  path.amplitude_rad = Eigen::Vector3d(0.1, 0.2, 0.1);
  path.rotation_frequency_hz = Eigen::Vector3d(0.3, 0.2, 0.4);
  return path;
}

/// A resting command offset from the home pose.
CommandPath restingAt(const Eigen::Isometry3d& home,
                      const Eigen::Vector3d& offset_m,
                      double angle_rad = 0.0) {
  TorsoPose pose;
  pose.position_m = home.translation() + offset_m;
  pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ())) *
                     Eigen::Quaterniond(home.linear());
  return [pose](double) { return pose; };
}

// ---------------------------------------------------------------- PoseInterpolation
TEST(PoseInterpolation, BlendsPositionLinearlyAndOrientationBySlerp) {
  const Eigen::Vector3d p0(0.1, 0.2, 0.3), p1(0.5, -0.2, 0.1);
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, -0.5).normalized();
  const Eigen::Quaterniond q1 = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, axis)) * q0;
  for (const double s : {0.0, 0.25, 0.5, 1.0}) {
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
    control::PoseInterpolation::blend(p0, q0, p1, q1, s, p, q);
    EXPECT_LT((p - (p0 + s * (p1 - p0))).norm(), 1e-15);
    // The rotation from q0 grows linearly in angle about the fixed axis: slerp.
    const Eigen::AngleAxisd from_start(q * q0.conjugate());
    EXPECT_NEAR(from_start.angle(), s * 1.2, 1e-12);
    if (s > 0.0) {
      EXPECT_LT((from_start.axis() - axis).norm(), 1e-9);
    }
  }
  // The shorter arc even when the target quaternion has the opposite sign.
  Eigen::Quaterniond q1_negated = q1;
  q1_negated.coeffs() = -q1.coeffs();
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
  control::PoseInterpolation::blend(p0, q0, p1, q1_negated, 0.5, p, q);
  EXPECT_NEAR(Eigen::AngleAxisd(q * q0.conjugate()).angle(), 0.6, 1e-12);
}

TEST(PoseInterpolation, ProgressIntegratesSoARetunedDurationChangesOnlyItsRate) {
  control::PoseInterpolation fade;
  EXPECT_TRUE(fade.finished());
  fade.start(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
  EXPECT_DOUBLE_EQ(fade.progress(), 0.0);
  int ticks = 0;
  while (!fade.finished() && ticks < 10000) {
    // 3 s for the first 1 s, then 1.5 s: s(1 s) = 1/3, then 2/3 left at 1/1.5 per s = 1 s.
    fade.advance(0.001, ticks < 1000 ? 3.0 : 1.5);
    ++ticks;
    if (ticks == 1000) {
      EXPECT_NEAR(fade.progress(), 1.0 / 3.0, 1e-9);
    }
  }
  EXPECT_NEAR(ticks, 2000, 1);
  EXPECT_DOUBLE_EQ(fade.progress(), 1.0);
}

// ---------------------------------------------------------------- the controller
TEST(AvatarArmController, StartsHoldingTheHandWhereItIsWithoutATorqueStep) {
  Loop loop;
  const Eigen::Isometry3d start = loop.handInTorso();
  for (int i = 0; i < 2000; ++i) {
    const control::AvatarArmOutput& out = loop.tick(false);
    ASSERT_EQ(out.state, AvatarArmState::kHolding);
    ASSERT_EQ(out.status, control::AvatarArmStatus::kOk);
  }
  EXPECT_LT((loop.handInTorso().translation() - start.translation()).norm(), 1e-4);
  EXPECT_LT(loop.maxStepNm(), 0.1);
  EXPECT_EQ(loop.controller().diagnostics().torque_rate_limited_ticks, 0u);
}

// The acceptance sequence for a command loss: the stream stops while the operator moves; the
// arm holds 100 ms + 1 tick after the last command, the hand then moves less than 2 mm; the
// stream resumes 2 s later far from the held pose, and the fade to it lasts 3 s +- 1 tick. The
// law itself never steps: the 1 Nm per tick limiter does not have to cut at loss or resumption.
TEST(AvatarArmController, CommandLossHoldsWithin100msAndResumptionFadesIn3sWithoutATorqueStep) {
  Loop loop;
  loop.setPath(movingPath().around(loop.homeInTorso()));
  while (loop.time() < 5.0)
    loop.tick();
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  const std::uint64_t limited_before = loop.controller().diagnostics().torque_rate_limited_ticks;
  const double hand_speed = loop.plant().handTwist().head<3>().norm();
  loop.resetMaxStep();

  // Loss.
  int ticks_to_hold = 0;
  while (loop.controller().state() != AvatarArmState::kHolding && ticks_to_hold < 1000) {
    loop.tick(false);
    ++ticks_to_hold;
  }
  const Eigen::Vector3d held = loop.handInTorso().translation();
  // The goal carried on along the last command's twist and braked (extrapolation_coast_s + 3
  // extrapolation_time_constant_s = 50 ms at the hand's speed, about 15 mm here).
  const double past_last_command_m = loop.translationError();
  double moved_after_hold_m = 0.0;
  for (int i = 0; i < 2000; ++i) {
    loop.tick(false);
    ASSERT_EQ(loop.controller().state(), AvatarArmState::kHolding);
    moved_after_hold_m =
        std::max(moved_after_hold_m, (loop.handInTorso().translation() - held).norm());
  }
  const double loss_step = loop.maxStepNm();

  // Resumption: the operator is elsewhere by now.
  loop.resetMaxStep();
  const double distance_m = (loop.homeInTorso().translation() - held).norm();
  loop.tick();
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFadingIn);
  int fade_ticks = 0;
  while (loop.controller().state() == AvatarArmState::kFadingIn && fade_ticks < 10000) {
    loop.tick();
    ++fade_ticks;
  }
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  for (int i = 0; i < 500; ++i)
    loop.tick();
  const double resume_step = loop.maxStepNm();
  const std::uint64_t limited =
      loop.controller().diagnostics().torque_rate_limited_ticks - limited_before;

  std::printf(
      "[ figures  ] hand speed at loss %.2f m/s; held after %d ticks; moved %.3f mm after; "
      "max torque step at loss %.3f Nm/tick, at resumption %.3f Nm/tick (%.0f mm away); fade "
      "%d ticks; rate-limited ticks %llu\n",
      hand_speed, ticks_to_hold, 1e3 * moved_after_hold_m, loss_step, resume_step, 1e3 * distance_m,
      fade_ticks, static_cast<unsigned long long>(limited));
  std::printf(
      "FIGURE: command loss at %.2f m/s: holding after %d ticks (goal <= %d), hand moved %.3f mm "
      "after (goal < 2 mm); max torque step at loss %.3f, at resumption %.3f Nm/tick (goal < 1); "
      "fade %d ticks (goal %d +- 1); held %.1f mm from the last command\n",
      hand_speed, ticks_to_hold, kTimeoutTicks + 1, 1e3 * moved_after_hold_m, loss_step,
      resume_step, fade_ticks, kFadeTicks, 1e3 * past_last_command_m);
  EXPECT_GT(hand_speed, 0.05);  // the operator was moving
  EXPECT_GE(ticks_to_hold, kTimeoutTicks);
  EXPECT_LE(ticks_to_hold, kTimeoutTicks + 1);
  EXPECT_LT(moved_after_hold_m, 0.002);
  EXPECT_LT(past_last_command_m, 0.06 * hand_speed + 0.003);
  EXPECT_LT(loss_step, 1.0);
  EXPECT_LT(resume_step, 1.0);
  EXPECT_EQ(limited, 0u);
  EXPECT_NEAR(fade_ticks, kFadeTicks, 1);
  EXPECT_EQ(loop.controller().diagnostics().command_timeouts, 1u);
}

// While fading, the goal of every tick is the blend between the held pose and the command of
// that same tick (the latest), at the fade's progress.
TEST(AvatarArmController, FadeInterpolatesTowardTheLatestCommandEachTick) {
  Loop loop;
  loop.setPath(movingPath().around(loop.homeInTorso()));
  const Eigen::Isometry3d base_torso = loop.arm().pose_torso_base.inverse();
  const control::AvatarArmOutput& first = loop.tick();
  ASSERT_EQ(first.state, AvatarArmState::kFadingIn);
  const Eigen::Vector3d start_position = first.goal_position_in_base_m;
  const Eigen::Quaterniond start_orientation = first.goal_orientation_in_base;
  double worst_position_m = 0.0;
  double worst_angle_rad = 0.0;
  double previous_s = 0.0;
  int ticks = 0;
  CommandPath path = movingPath().around(loop.homeInTorso());
  while (loop.controller().state() == AvatarArmState::kFadingIn) {
    const double t = loop.time();
    const control::AvatarArmOutput& out = loop.tick();
    ++ticks;
    const TorsoPose command = path(t);
    const Eigen::Vector3d command_in_base = base_torso * command.position_m;
    const Eigen::Quaterniond command_q_in_base =
        Eigen::Quaterniond(base_torso.linear()) * command.orientation;
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
    control::PoseInterpolation::blend(start_position, start_orientation, command_in_base,
                                      command_q_in_base, out.fade_progress, p, q);
    worst_position_m = std::max(worst_position_m, (out.goal_position_in_base_m - p).norm());
    worst_angle_rad = std::max(
        worst_angle_rad, Eigen::AngleAxisd(out.goal_orientation_in_base * q.conjugate()).angle());
    EXPECT_GE(out.fade_progress, previous_s);
    previous_s = out.fade_progress;
  }
  EXPECT_LT(worst_position_m, 1e-12);
  EXPECT_LT(worst_angle_rad, 1e-9);
  EXPECT_NEAR(ticks, kFadeTicks, 1);
}

// A jump of the command above 5 cm (or 0.3 rad) while following starts a new fade from the
// goal of the last tick: no step in the goal, no torque step. Below the threshold it follows.
TEST(AvatarArmController, AGoalJumpAboveTheThresholdReentersTheFade) {
  Loop loop;
  const Eigen::Isometry3d home = loop.homeInTorso();
  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, 0.0, 0.0)));
  while (loop.time() < 4.0)
    loop.tick();
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  const Eigen::Vector3d goal_before = loop.controller().output().goal_position_in_base_m;

  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, 0.06, 0.0)));  // 6 cm jump
  loop.resetMaxStep();
  const control::AvatarArmOutput& out = loop.tick();
  EXPECT_EQ(out.state, AvatarArmState::kFadingIn);
  EXPECT_LT((out.goal_position_in_base_m - goal_before).norm(), 1e-12);
  EXPECT_EQ(loop.controller().diagnostics().goal_jumps, 1u);
  int ticks = 1;
  while (loop.controller().state() == AvatarArmState::kFadingIn && ticks < 10000) {
    loop.tick();
    ++ticks;
  }
  EXPECT_NEAR(ticks, kFadeTicks + 1, 1);
  EXPECT_LT(loop.maxStepNm(), 0.2);
  for (int i = 0; i < 1000; ++i)
    loop.tick();
  EXPECT_LT(loop.translationError(), 0.001);

  // A jump during a fade restarts it from the goal of that moment.
  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, -0.04, 0.0)));
  loop.tick();
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFadingIn);
  for (int i = 0; i < 1500; ++i)
    loop.tick();
  const Eigen::Vector3d mid_fade_goal = loop.controller().output().goal_position_in_base_m;
  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, 0.06, 0.0)));  // 10 cm back
  const control::AvatarArmOutput& restarted = loop.tick();
  EXPECT_EQ(restarted.state, AvatarArmState::kFadingIn);
  EXPECT_DOUBLE_EQ(restarted.fade_progress, 0.0);
  EXPECT_LT((restarted.goal_position_in_base_m - mid_fade_goal).norm(), 1e-12);
  EXPECT_EQ(loop.controller().diagnostics().goal_jumps, 3u);
  while (loop.controller().state() == AvatarArmState::kFadingIn)
    loop.tick();

  // 0.35 rad is a jump too; 4 cm is not.
  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, 0.06, 0.0), 0.35));
  loop.tick();
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kFadingIn);
  EXPECT_EQ(loop.controller().diagnostics().goal_jumps, 4u);
  while (loop.controller().state() == AvatarArmState::kFadingIn)
    loop.tick();
  loop.setPath(restingAt(home, Eigen::Vector3d(0.02, 0.02, 0.0), 0.35));
  loop.tick();
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  EXPECT_EQ(loop.controller().diagnostics().goal_jumps, 4u);
}

// Start with the elbow turned 0.4 rad along the arm's self-motion: the posture term brings it
// back toward the home (elbow-out) configuration while the hand stays where it is held.
TEST(AvatarArmController, NullSpaceTermReturnsTheElbowToHomeWithoutMovingTheHand) {
  Loop loop;
  AvatarArm arm = loadAvatarArm("left");
  arm.model->setState(arm.home_rad, Vector7d::Zero(), false);
  Jacobian6x7 j;
  arm.model->zeroJacobian(j);
  const Eigen::JacobiSVD<Jacobian6x7> svd(j, Eigen::ComputeFullV);
  const Vector7d self_motion = svd.matrixV().col(6);
  // Follow the self-motion curve in small steps, so the hand stays put to first order each.
  Vector7d q = arm.home_rad;
  for (int i = 0; i < 40; ++i) {
    arm.model->setState(q, Vector7d::Zero(), false);
    arm.model->zeroJacobian(j);
    const Eigen::JacobiSVD<Jacobian6x7> step_svd(j, Eigen::ComputeFullV);
    Vector7d direction = step_svd.matrixV().col(6);
    if (direction.dot(self_motion) < 0.0)
      direction = -direction;
    q += 0.01 * direction;
  }
  const double initial_offset = (q - arm.home_rad).norm();
  AvatarTestPlant& plant = loop.plant();
  plant = AvatarTestPlant(*arm.model, q);
  const Eigen::Vector3d start = loop.handInTorso().translation();
  double moved = 0.0;
  for (int i = 0; i < 8000; ++i) {
    loop.tick(false);
    moved = std::max(moved, (loop.handInTorso().translation() - start).norm());
  }
  const double final_offset = (loop.plant().q() - arm.home_rad).norm();
  std::printf("[ figures  ] self-motion offset %.3f rad -> %.3f rad in 8 s; hand moved %.3f mm\n",
              initial_offset, final_offset, 1e3 * moved);
  EXPECT_LT(final_offset, 0.5 * initial_offset);
  EXPECT_LT(moved, 0.001);
}

// The wrist F/T sensor's raw wrench, with bias and the mounted hand's weight, comes back with
// both removed and carried into the hand frame; the robot's estimate passes through.
TEST(AvatarArmController, FeedbackCarriesTheCorrectedSensorWrenchInTheHandFrame) {
  Loop loop;
  control::FtCalibrationResult calibration;
  calibration.force_bias_n = Eigen::Vector3d(1.5, -2.0, 3.0);
  calibration.torque_bias_nm = Eigen::Vector3d(0.1, 0.05, -0.2);
  calibration.mass_kg = 1.3;
  calibration.com_in_sensor_m = Eigen::Vector3d(0.0, 0.01, 0.06);
  loop.controller().setForceTorqueCalibration(calibration);
  loop.setPath(restingAt(loop.homeInTorso(), Eigen::Vector3d::Zero()));
  for (int i = 0; i < 100; ++i)
    loop.tick();

  const Eigen::Isometry3d hand_sensor = loop.arm().pose_hand_sensor;
  const Eigen::Matrix3d base_sensor = loop.plant().handPose().linear() * hand_sensor.linear();
  const Eigen::Vector3d gravity_in_sensor =
      base_sensor.transpose() * loop.plant().model().gravityInBase();
  Vector6d contact_in_sensor;
  contact_in_sensor << 4.0, -1.0, 2.0, 0.3, -0.2, 0.1;
  control::ForceTorqueSample sample;
  sample.stamp_ns = loop.plant().stampNs();
  sample.wrench_in_sensor = calibration.expectedWrench(gravity_in_sensor) + contact_in_sensor;
  loop.controller().submitForceTorque(sample);
  plant::RobotState state = loop.plant().state();
  state.external_wrench_in_hand << 1.0, 2.0, 3.0, 0.1, 0.2, 0.3;
  loop.plant().step(loop.controller().update(state).tau_nm);

  const control::AvatarArmFeedback& fb = loop.controller().feedback();
  Vector6d expected;
  expected.head<3>() = hand_sensor.linear() * contact_in_sensor.head<3>();
  expected.tail<3>() = hand_sensor.linear() * contact_in_sensor.tail<3>() +
                       hand_sensor.translation().cross(expected.head<3>());
  EXPECT_TRUE(fb.sensor_wrench_valid);
  EXPECT_EQ(fb.sensor_stamp_ns, sample.stamp_ns);
  EXPECT_LT((fb.sensor_wrench_in_hand - expected).norm(), 1e-9);
  EXPECT_LT((fb.external_wrench_in_hand - state.external_wrench_in_hand).norm(), 1e-15);
  EXPECT_LT((fb.q_rad - state.q_rad).norm(), 1e-15);
  EXPECT_EQ(fb.state, AvatarArmState::kFadingIn);
  EXPECT_TRUE(fb.has_applied_command);
  EXPECT_EQ(fb.last_command_sequence, loop.sequence());
  EXPECT_LT((fb.hand_position_in_torso_m - loop.handInTorso().translation()).norm(), 1e-12);

  // A non-finite sample is refused: the last good wrench stays.
  sample.wrench_in_sensor[2] = std::nan("");
  loop.controller().submitForceTorque(sample);
  loop.tick(false);
  EXPECT_EQ(loop.controller().diagnostics().sensor_samples_rejected, 1u);
  EXPECT_LT((loop.controller().feedback().sensor_wrench_in_hand - expected).norm(), 1e-9);
}

TEST(AvatarArmController, UpdateAllocatesNothing) {
  Loop loop;
  loop.setPath(movingPath().around(loop.homeInTorso()));
  for (int i = 0; i < 100; ++i)
    loop.tick();
  // Prepared outside the measured window: the commands and samples the threads would hand over.
  control::AvatarArmController& controller = loop.controller();
  const Eigen::Isometry3d home = loop.homeInTorso();
  control::ForceTorqueSample sample;
  control::AvatarArmDiagnostics snapshot;
  const std::uint64_t before = g_allocations.load();
  for (int i = 0; i < 2000; ++i) {
    const std::int64_t now = loop.plant().stampNs();
    control::PoseCommand c = makeCommand(home.translation(), Eigen::Quaterniond(home.linear()), now,
                                         loop.sequence() + 1 + static_cast<std::uint64_t>(i));
    controller.submitCommand(c);
    sample.stamp_ns = now;
    controller.submitForceTorque(sample);
    const control::AvatarArmOutput& out = controller.update(loop.plant().state());
    controller.readDiagnostics(snapshot);
    loop.plant().step(out.tau_nm);
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
}

}  // namespace
}  // namespace avatar_test
}  // namespace avatar_telemanip
