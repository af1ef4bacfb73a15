// The avatar arm controller under safety stops, bad robot states and retuning.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "test_avatar_arm_controller_harness.h"

namespace avatar_telemanip {
namespace avatar_test {
namespace {

using control::AvatarArmState;
using control::SafetyStopKind;
using plant::ReflexReason;

constexpr int kFadeTicks = 3000;

CommandPath restingAt(const Eigen::Isometry3d& home, const Eigen::Vector3d& offset_m) {
  TorsoPose pose;
  pose.position_m = home.translation() + offset_m;
  pose.orientation = Eigen::Quaterniond(home.linear());
  return [pose](double) { return pose; };
}

// A high five: the operator's hand meets a person's, 150 N at the avatar's hand; the test robot
// stops with a force reflex on that tick (its Cartesian force threshold, as the Panda's, is
// lower). The controller reports the stop, outputs zero torque, asks for recovery after 1 s,
// asks again 1 s later while the robot stays stopped, and after the recovery fades in (3 s) and
// follows again.
TEST(AvatarArmSafety, HighFiveReflexStopsReportsRecoversFadesAndFollows) {
  Loop loop;
  const Eigen::Isometry3d home = loop.homeInTorso();
  loop.setPath(restingAt(home, Eigen::Vector3d(0.03, 0.0, 0.0)));
  while (loop.time() < 4.0)
    loop.tick();
  ASSERT_EQ(loop.controller().state(), AvatarArmState::kFollowing);

  // Impact.
  Vector6d impact = Vector6d::Zero();
  impact.head<3>() = Eigen::Vector3d(-150.0, 0.0, 0.0);
  loop.setExternalWrench(impact);
  loop.tick();
  loop.plant().setReflex(ReflexReason::kCartesianForce);
  loop.setExternalWrench(Vector6d::Zero());
  loop.resetMaxStep();

  // Stopped: zero torque, counted by kind, one recovery request per second.
  int ticks = 0;
  int first_request = -1;
  int second_request = -1;
  int zero_after = -1;
  while (ticks < 2500) {
    const control::AvatarArmOutput& out = loop.tick();
    ++ticks;
    ASSERT_EQ(out.state, AvatarArmState::kStopped);
    if (zero_after < 0 && out.tau_nm.isZero())
      zero_after = ticks;
    if (out.request_recover) {
      if (first_request < 0) {
        first_request = ticks;
      } else if (second_request < 0) {
        second_request = ticks;
      } else {
        ADD_FAILURE() << "a third request within 2.5 s";
      }
    }
  }
  const control::AvatarArmFeedback& fb = loop.controller().feedback();
  EXPECT_EQ(fb.state, AvatarArmState::kStopped);
  EXPECT_EQ(fb.safety_stops.count(SafetyStopKind::kForce), 1u);
  EXPECT_EQ(fb.safety_stops.total(), 1u);
  EXPECT_EQ(fb.last_stop_reason, ReflexReason::kCartesianForce);
  EXPECT_GT(zero_after, 0);
  EXPECT_TRUE(loop.controller().output().tau_nm.isZero());
  // The stop is seen on tick 1; reflex_wait_s = 1 s later the first request, recover_retry_s =
  // 1 s after that the second.
  EXPECT_EQ(first_request, 1001);
  EXPECT_EQ(second_request, 2001);
  EXPECT_EQ(loop.controller().diagnostics().recover_requests, 2u);

  // Recovered: fade in from where the arm stopped, then follow.
  loop.plant().recover();
  loop.resetMaxStep();
  const control::AvatarArmOutput& first = loop.tick();
  EXPECT_EQ(first.state, AvatarArmState::kFadingIn);
  int fade_ticks = 0;
  while (loop.controller().state() == AvatarArmState::kFadingIn && fade_ticks < 10000) {
    loop.tick();
    ++fade_ticks;
  }
  EXPECT_NEAR(fade_ticks, kFadeTicks, 1);
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  for (int i = 0; i < 1000; ++i)
    loop.tick();
  std::printf(
      "[ figures  ] zero torque %d ticks after the stop; requests at %d and %d ticks; "
      "fade %d ticks; error after %.3f mm; max step after recovery %.3f Nm/tick\n",
      zero_after, first_request, second_request, fade_ticks, 1e3 * loop.translationError(),
      loop.maxStepNm());
  std::printf(
      "FIGURE: high-five reflex (150 N): stopped with zero torque after %d tick(s), force stops "
      "%llu, recovery requested at %d ms, fade %d ticks, then following with error %.3f mm, "
      "max torque step after recovery %.3f Nm/tick\n",
      zero_after, static_cast<unsigned long long>(fb.safety_stops.count(SafetyStopKind::kForce)),
      first_request, fade_ticks, 1e3 * loop.translationError(), loop.maxStepNm());
  EXPECT_LT(loop.translationError(), 0.001);
  EXPECT_LT(loop.maxStepNm(), 1.0);
}

// Repeated contact (a person the arm keeps meeting): after max_contact_stops (3) force or torque
// stops within a minute the arm is not recovered automatically but stays stopped until a
// person's explicit recover (releaseRecovery, the nodelet's ~resume); velocity stops do not
// count toward the cap.
TEST(AvatarArmSafety, AfterThreeContactStopsWithinAMinuteTheArmStaysStoppedUntilReleased) {
  Loop loop;
  const Eigen::Isometry3d home = loop.homeInTorso();
  loop.setPath(restingAt(home, Eigen::Vector3d(0.03, 0.0, 0.0)));
  while (loop.time() < 4.0)
    loop.tick();
  // One stop of `reason`; the number of recover requests in `ticks` ticks, then the robot
  // recovers and the arm fades back in.
  auto stop = [&](ReflexReason reason, int ticks) {
    loop.plant().setReflex(reason);
    int requests = 0;
    for (int k = 0; k < ticks; ++k)
      requests += loop.tick().request_recover ? 1 : 0;
    return requests;
  };
  auto recoverAndFollow = [&] {
    loop.plant().recover();
    for (int k = 0; k < 3500; ++k)
      loop.tick();
    ASSERT_EQ(loop.controller().state(), AvatarArmState::kFollowing);
  };
  EXPECT_EQ(stop(ReflexReason::kJointVelocity, 1500), 1);  // not a contact stop
  recoverAndFollow();
  EXPECT_EQ(stop(ReflexReason::kCartesianForce, 1500), 1);
  recoverAndFollow();
  EXPECT_EQ(stop(ReflexReason::kJointTorque, 1500), 1);
  recoverAndFollow();
  // The third contact stop within the minute: no request for 10 s.
  EXPECT_EQ(stop(ReflexReason::kCartesianTorque, 10000), 0);
  EXPECT_TRUE(loop.controller().diagnostics().recovery_capped);
  EXPECT_EQ(loop.controller().state(), AvatarArmState::kStopped);
  EXPECT_TRUE(loop.controller().output().tau_nm.isZero());
  // Released: the request follows on the next tick, and contact stops count anew.
  loop.controller().releaseRecovery();
  EXPECT_TRUE(loop.tick().request_recover);
  EXPECT_FALSE(loop.controller().diagnostics().recovery_capped);
  recoverAndFollow();
  EXPECT_EQ(stop(ReflexReason::kCartesianForce, 1500), 1);
  std::printf(
      "FIGURE: repeated contact: stops 1 and 2 recovered after 1 s, the third (within a minute) "
      "held for 10 s without a request until released; velocity stops not counted\n");
}

TEST(AvatarArmSafety, StopsAreCountedByKindAsInTable3) {
  Loop loop;
  const ReflexReason reasons[] = {ReflexReason::kJointTorque, ReflexReason::kJointVelocity,
                                  ReflexReason::kJointTorque, ReflexReason::kCommunication,
                                  ReflexReason::kJointPosition};
  for (const ReflexReason reason : reasons) {
    for (int i = 0; i < 50; ++i)
      loop.tick(false);
    loop.plant().setReflex(reason);
    for (int i = 0; i < 50; ++i)
      loop.tick(false);
    loop.plant().recover();
  }
  const control::SafetyStopCounters& c = loop.controller().feedback().safety_stops;
  const control::SafetyStopCounters& reported = loop.controller().diagnostics().safety_stops;
  std::printf(
      "FIGURE: safety stops counted by kind (Table 3), 5 injected (2 torque, 1 velocity, "
      "1 communication, 1 joint position):");
  for (int k = 0; k < control::kSafetyStopKindCount; ++k) {
    const auto kind = static_cast<SafetyStopKind>(k);
    std::printf(" %s %llu", control::toString(kind),
                static_cast<unsigned long long>(c.count(kind)));
  }
  std::printf("; total %llu in feedback, %llu in diagnostics\n",
              static_cast<unsigned long long>(c.total()),
              static_cast<unsigned long long>(reported.total()));
  EXPECT_EQ(c.count(SafetyStopKind::kTorque), 2u);
  EXPECT_EQ(c.count(SafetyStopKind::kVelocity), 1u);
  EXPECT_EQ(c.count(SafetyStopKind::kForce), 0u);
  EXPECT_EQ(c.count(SafetyStopKind::kCommunication), 1u);
  EXPECT_EQ(c.count(SafetyStopKind::kOther), 1u);
  EXPECT_EQ(c.total(), 5u);
  EXPECT_EQ(loop.controller().feedback().last_stop_reason, ReflexReason::kJointPosition);
  for (int k = 0; k < control::kSafetyStopKindCount; ++k) {
    const auto kind = static_cast<SafetyStopKind>(k);
    EXPECT_EQ(reported.count(kind), c.count(kind)) << control::toString(kind);
  }
}

// A bad robot state in the middle of a reflex stop: refused, and the stop goes on: it is not
// counted again and its wait for recovery does not restart (the first request still comes
// reflex_wait_s after the stop began).
TEST(AvatarArmSafety, ABadStateDuringAReflexStopNeitherCountsItAgainNorDelaysRecovery) {
  Loop loop;
  for (int i = 0; i < 100; ++i)
    loop.tick(false);
  loop.plant().setReflex(ReflexReason::kJointTorque);
  control::AvatarArmController& controller = loop.controller();
  int first_request_tick = -1;
  for (int i = 0; i < 1500 && first_request_tick < 0; ++i) {
    if (i == 500) {
      plant::RobotState bad = loop.plant().state();
      bad.q_rad[2] = std::numeric_limits<double>::quiet_NaN();
      EXPECT_EQ(controller.update(bad).status, control::AvatarArmStatus::kInvalidRobotState);
    }
    if (loop.tick(false).request_recover)
      first_request_tick = i;
  }
  std::printf(
      "FIGURE: NaN state 500 ms into a torque-reflex stop: %llu stop(s) counted, first "
      "recover request %d ms after the stop\n",
      static_cast<unsigned long long>(controller.feedback().safety_stops.total()),
      first_request_tick);
  EXPECT_EQ(controller.feedback().safety_stops.total(), 1u);
  EXPECT_NEAR(first_request_tick, 1000, 2);
}

// A robot state with a NaN, or one not newer than the last: the output holds the last torque,
// decaying linearly to zero over fault_decay_time_s (0.5 s), is counted and never non-finite;
// afterwards the arm holds where it is and fades in again.
TEST(AvatarArmSafety, BadRobotStatesHoldTheTorqueDecayingAndAreCounted) {
  Loop loop;
  const Eigen::Isometry3d home = loop.homeInTorso();
  loop.setPath(restingAt(home, Eigen::Vector3d(0.0, 0.0, 0.0)));
  while (loop.time() < 4.0)
    loop.tick();
  // Push on the hand so the output is far from zero.
  Vector6d push = Vector6d::Zero();
  push[0] = 20.0;
  loop.setExternalWrench(push);
  for (int i = 0; i < 1000; ++i)
    loop.tick();
  control::AvatarArmController& controller = loop.controller();
  const Vector7d tau_before = controller.output().tau_nm;
  ASSERT_GT(tau_before.cwiseAbs().maxCoeff(), 2.0);

  plant::RobotState bad = loop.plant().state();
  bad.q_rad[3] = std::numeric_limits<double>::quiet_NaN();
  double worst_ratio_error = 0.0;
  for (int i = 1; i <= 250; ++i) {
    bad.stamp_ns += 1000000;
    const control::AvatarArmOutput& out = controller.update(bad);
    ASSERT_EQ(out.status, control::AvatarArmStatus::kInvalidRobotState);
    ASSERT_TRUE(out.tau_nm.allFinite());
    const double expected_factor = 1.0 - i * 0.001 / 0.5;
    worst_ratio_error = std::max(worst_ratio_error,
                                 (out.tau_nm - expected_factor * tau_before).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_ratio_error, 1e-9);
  EXPECT_EQ(controller.diagnostics().invalid_robot_states, 250u);

  // A repeated stamp is refused too.
  plant::RobotState good = loop.plant().state();
  good.stamp_ns = bad.stamp_ns + 1000000;
  controller.update(good);
  EXPECT_EQ(controller.update(good).status, control::AvatarArmStatus::kInvalidRobotState);
  EXPECT_EQ(controller.diagnostics().invalid_robot_states, 251u);

  // Valid again: hold where the arm is, then fade to the command.
  loop.setExternalWrench(Vector6d::Zero());
  plant::RobotState next = loop.plant().state();
  next.stamp_ns = good.stamp_ns + 1000000;
  loop.submit(makeCommand(home.translation(), Eigen::Quaterniond(home.linear()), next.stamp_ns,
                          loop.sequence() + 1));
  loop.setSequence(loop.sequence() + 1);
  const control::AvatarArmOutput& out = controller.update(next);
  EXPECT_EQ(out.status, control::AvatarArmStatus::kOk);
  EXPECT_EQ(out.state, AvatarArmState::kFadingIn);
}

// dynamic_reconfigure halves the stiffness mid-run while an external force holds the hand off
// its goal: the gain in use approaches the new value with the 0.5 s time constant (63 % after
// 0.5 s, 95 % after 1.5 s), the hand yields smoothly from F / 2000 toward F / 1000, and no tick
// changes the torque by more than 0.05 Nm. Set as a step (time constant 0), the same change
// needs the 1 Nm limiter.
TEST(AvatarArmSafety, RetuningStiffnessMidRunIsFilteredWithoutATorqueStep) {
  const auto run = [](double time_constant_s, double* max_step, double* k_at_half_s,
                      double* k_at_1500ms, double* displacement_before, double* displacement_after,
                      std::uint64_t* limited) {
    Loop loop("left", [time_constant_s](control::AvatarArmParameters& p) {
      p.tuning_time_constant_s = time_constant_s;
    });
    const Eigen::Isometry3d home = loop.homeInTorso();
    loop.setPath(restingAt(home, Eigen::Vector3d::Zero()));
    Vector6d push = Vector6d::Zero();
    push.head<3>() = loop.arm().pose_torso_base.linear().transpose() * Eigen::Vector3d(0, 0, -10);
    loop.setExternalWrench(push);  // 10 N down, as a weight held in the hand
    while (loop.time() < 6.0)
      loop.tick();
    *displacement_before = loop.translationError();
    const std::uint64_t limited_before = loop.controller().diagnostics().torque_rate_limited_ticks;
    control::AvatarArmTuning tuning = loop.controller().parameters().tuning;
    tuning.translational_stiffness_n_per_m = 1000.0;
    loop.controller().setTuning(tuning);
    loop.resetMaxStep();
    for (int i = 1; i <= 4000; ++i) {
      loop.tick();
      if (i == 500)
        *k_at_half_s = loop.controller().gains().translational_stiffness_n_per_m;
      if (i == 1500)
        *k_at_1500ms = loop.controller().gains().translational_stiffness_n_per_m;
    }
    *max_step = loop.maxStepNm();
    *displacement_after = loop.translationError();
    *limited = loop.controller().diagnostics().torque_rate_limited_ticks - limited_before;
    EXPECT_EQ(loop.controller().diagnostics().tunings_applied, 1u);
  };
  double step, k_half, k_1500, before, after;
  std::uint64_t limited;
  run(0.5, &step, &k_half, &k_1500, &before, &after, &limited);
  std::printf(
      "[ figures  ] filtered: k(0.5 s) %.0f N/m, k(1.5 s) %.0f N/m, displacement %.2f -> "
      "%.2f mm, max step %.4f Nm/tick, limited ticks %llu\n",
      k_half, k_1500, 1e3 * before, 1e3 * after, step, static_cast<unsigned long long>(limited));
  std::printf(
      "FIGURE: retuning 2000 -> 1000 N/m mid-run: k(0.5 s) %.0f N/m (goal %.0f), k(1.5 s) %.0f "
      "N/m, max torque step %.4f Nm/tick (goal < 0.05), rate-limited ticks %llu\n",
      k_half, 2000.0 - 0.632 * 1000.0, k_1500, step, static_cast<unsigned long long>(limited));
  EXPECT_NEAR(k_half, 2000.0 - 0.632 * 1000.0, 5.0);
  EXPECT_LT(k_1500 - 1000.0, 0.05 * 1000.0);
  EXPECT_NEAR(before, 10.0 / 2000.0, 0.0015);
  EXPECT_NEAR(after, 10.0 / 1000.0, 0.0025);
  EXPECT_LT(step, 0.05);
  EXPECT_EQ(limited, 0u);

  double step_unfiltered;
  run(0.0, &step_unfiltered, &k_half, &k_1500, &before, &after, &limited);
  std::printf("[ figures  ] as a step: max step %.4f Nm/tick, limited ticks %llu\n",
              step_unfiltered, static_cast<unsigned long long>(limited));
  EXPECT_GT(step_unfiltered, 10.0 * step);
}

TEST(AvatarArmSafety, AnOutOfRangeTuningIsRefusedNamingTheParameter) {
  Loop loop;
  control::AvatarArmTuning tuning;
  tuning.translational_stiffness_n_per_m = 1e5;
  try {
    loop.controller().setTuning(tuning);
    FAIL() << "took an out-of-range stiffness";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("translational_stiffness_n_per_m"), std::string::npos);
  }
  tuning = control::AvatarArmTuning();
  tuning.fade_time_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(loop.controller().setTuning(tuning), std::invalid_argument);
  for (int i = 0; i < 100; ++i)
    loop.tick(false);
  EXPECT_EQ(loop.controller().diagnostics().tunings_applied, 0u);
  EXPECT_DOUBLE_EQ(loop.controller().gains().translational_stiffness_n_per_m,
                   control::AvatarArmTuning().translational_stiffness_n_per_m);
}

TEST(AvatarArmSafety, BadParametersAreRefusedNamingTheParameter) {
  const AvatarArm arm = loadAvatarArm("left");
  const auto refused = [&arm](const std::function<void(control::AvatarArmParameters&)>& bad,
                              const std::string& name) {
    control::AvatarArmParameters p = parametersFor(arm);
    bad(p);
    try {
      control::AvatarArmController controller(*arm.model, p);
      ADD_FAILURE() << "accepted a bad " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  refused([](auto& p) { p.max_torque_step_nm = 0.0; }, "max_torque_step_nm");
  // Above the robot contract's 1000 Nm/s (1 Nm per 1 ms tick).
  refused([](auto& p) { p.max_torque_step_nm = 1.5; }, "max_torque_step_nm");
  refused([](auto& p) { p.max_contact_stops = 17; }, "max_contact_stops");
  refused([](auto& p) { p.tuning.command_timeout_s = 5.0; }, "command_timeout_s");
  refused([](auto& p) { p.tuning.damping_ratio = 0.0; }, "damping_ratio");
  refused([](auto& p) { p.velocity_feedforward = 1.5; }, "velocity_feedforward");
  refused([](auto& p) { p.nullspace_posture_rad[3] = 0.5; }, "nullspace_posture_rad");
  refused([](auto& p) { p.pose_torso_base.linear() *= 2.0; }, "pose_torso_base");
  refused([](auto& p) { p.command.expected_frame = ""; }, "expected_frame");
}

TEST(AvatarArmSafety, TheOutputNeverExceedsTheEffortLimitsNorStepsMoreThan1Nm) {
  // A goal far away and a huge stiffness: the law asks for far more than the arm may give.
  Loop loop("left", [](control::AvatarArmParameters& p) {
    p.tuning.translational_stiffness_n_per_m = 6000.0;
    p.tuning.fade_time_s = 0.5;
  });
  loop.setPath(restingAt(loop.homeInTorso(), Eigen::Vector3d(0.0, 0.3, 0.0)));
  const Eigen::VectorXd& limits = loop.plant().model().effortLimits();
  double worst_ratio = 0.0;
  Vector7d previous = Vector7d::Zero();
  double worst_step = 0.0;
  for (int i = 0; i < 1500; ++i) {
    const control::AvatarArmOutput& out = loop.tick();
    for (int j = 0; j < 7; ++j)
      worst_ratio = std::max(worst_ratio, std::abs(out.tau_nm[j]) / limits[j]);
    worst_step = std::max(worst_step, (out.tau_nm - previous).cwiseAbs().maxCoeff());
    previous = out.tau_nm;
  }
  EXPECT_LE(worst_ratio, 1.0);
  EXPECT_LE(worst_step, 1.0 + 1e-12);
}

}  // namespace
}  // namespace avatar_test
}  // namespace avatar_telemanip
