// OperatorArmController: modes, faults and bounds with scripted inputs (no plant): feedback
// timeout fade, force feedback off, refused feedback, non-finite inputs, bounds, tuning, pose.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <random>

#include "avatar_telemanip/control/operator_arm_controller.h"
#include "test_operator_arm_controller_plant.h"

namespace avatar_telemanip {
namespace control {
namespace {

const Vector7d kHome = (Vector7d() << 0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0).finished();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class OperatorArmControllerFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    operator_ = std::make_unique<plant::ArmModel>(plant::ArmModel::fromFile(
        test::urdfPath("operator.urdf"), "operator/left/link0", "operator/left/hand"));
    const plant::ArmModel operator_torso = plant::ArmModel::fromFile(
        test::urdfPath("operator.urdf"), "operator/torso", "operator/left/hand");
    pose_torso_operator_base_ = test::fixedPose(operator_torso, "operator/left/link0");
    avatar_ = std::make_unique<plant::ArmModel>(plant::ArmModel::fromFile(
        test::urdfPath("avatar.urdf"), "avatar/left/link0", "avatar/left/hand"));
    const plant::ArmModel avatar_torso = plant::ArmModel::fromFile(
        test::urdfPath("avatar.urdf"), "avatar/torso", "avatar/left/hand");
    pose_torso_avatar_base_ = test::fixedPose(avatar_torso, "avatar/left/link0");
    params_.null_space_q_rad = kHome;
  }

  std::unique_ptr<OperatorArmController> makeController(const OperatorArmControllerParams& p) {
    return std::make_unique<OperatorArmController>(*operator_, pose_torso_operator_base_, *avatar_,
                                                   pose_torso_avatar_base_, kHome, p);
  }

  /// The controller refuses `p` with a message naming `name`.
  void expectRefusedNaming(const OperatorArmControllerParams& p, const std::string& name) {
    try {
      makeController(p);
      ADD_FAILURE() << name << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }

  OperatorRobotState stateAt(std::int64_t tick, const Vector7d& q) {
    OperatorRobotState s;
    s.stamp_ns = tick * 1000000;
    s.q_rad = q;
    s.mode = plant::ArmMode::kMoving;
    return s;
  }

  AvatarFeedback feedback(std::uint64_t sequence, double force_z_n) {
    AvatarFeedback f;
    f.frame_id = FixedName("hand");
    f.sequence = sequence;
    f.stamp_ns = static_cast<std::int64_t>(sequence) * 1000000;
    f.sensor_wrench_in_hand.z() = force_z_n;
    f.panda_wrench_in_hand.z() = force_z_n;
    f.q_rad = kHome;
    return f;
  }

  std::unique_ptr<plant::ArmModel> operator_;
  std::unique_ptr<plant::ArmModel> avatar_;
  Eigen::Isometry3d pose_torso_operator_base_;
  Eigen::Isometry3d pose_torso_avatar_base_;
  OperatorArmControllerParams params_;
};

// A reflex stop of the operator arm: zero torque while braked, a recover request after
// reflex_wait_s and again every recover_retry_s while it lasts, none once the arm moves again.
TEST_F(OperatorArmControllerFaults, ReflexStopAsksForRecoveryAfterTheWaitAndRepeats) {
  OperatorArmControllerParams p = params_;
  p.reflex_wait_s = 1.0;
  p.recover_retry_s = 0.5;
  auto controller = makeController(p);
  std::vector<std::int64_t> requests;
  std::int64_t tick = 0;
  for (; tick < 500; ++tick)
    ASSERT_FALSE(controller->update(stateAt(tick, kHome)).request_recover);
  const std::int64_t stop_tick = tick;
  for (; tick < stop_tick + 2200; ++tick) {
    OperatorRobotState s = stateAt(tick, kHome);
    s.mode = plant::ArmMode::kReflex;
    const OperatorArmOutput& out = controller->update(s);
    EXPECT_EQ(out.tau_nm.cwiseAbs().maxCoeff(), 0.0) << tick;
    if (out.request_recover)
      requests.push_back(tick - stop_tick);
  }
  for (int k = 0; k < 3000; ++k, ++tick)
    EXPECT_FALSE(controller->update(stateAt(tick, kHome)).request_recover) << tick;
  ASSERT_EQ(requests.size(), 3u);
  EXPECT_EQ(requests[0], 1000);
  EXPECT_EQ(requests[1], 1500);
  EXPECT_EQ(requests[2], 2000);
  EXPECT_EQ(controller->output().telemetry.reflex_stops, 1u);
  EXPECT_EQ(controller->output().telemetry.recover_requests, 3u);
  std::cout << "FIGURE: operator reflex stop: recover requested " << requests[0]
            << " ms after the stop, then every " << requests[1] - requests[0] << " ms" << std::endl;
  p.reflex_wait_s = 0.0;
  EXPECT_THROW(makeController(p), std::invalid_argument);
}

// After a reflex stop the person's push (a constant 20 N along the hand's x) moves the arm again
// only as the command fades back in over resume_time_s: tau_cmd starts near zero, is at half
// halfway and whole at the end.
TEST_F(OperatorArmControllerFaults, CommandFadesBackInAfterAReflexStop) {
  OperatorArmControllerParams p = params_;
  p.resume_time_s = 0.5;
  auto controller = makeController(p);
  auto pushed = [&](std::int64_t tick, plant::ArmMode mode) {
    OperatorRobotState s = stateAt(tick, kHome);
    s.ft_wrench_in_hand.x() = 20.0;
    s.mode = mode;
    return controller->update(s).telemetry.tau_cmd_nm.norm();
  };
  std::int64_t tick = 0;
  double before = 0.0;
  for (; tick < 200; ++tick)
    before = pushed(tick, plant::ArmMode::kMoving);
  ASSERT_GT(before, 1.0);
  for (int k = 0; k < 100; ++k, ++tick)
    EXPECT_EQ(pushed(tick, plant::ArmMode::kReflex), 0.0) << tick;
  const double first = pushed(tick++, plant::ArmMode::kMoving);
  double half = 0.0, whole = 0.0;
  for (int k = 1; k < 600; ++k, ++tick) {
    const double v = pushed(tick, plant::ArmMode::kMoving);
    if (k == 249)
      half = v;
    if (k == 499)
      whole = v;
  }
  EXPECT_LT(first, 0.01 * before);
  EXPECT_NEAR(half / before, 0.5, 0.02);
  EXPECT_NEAR(whole / before, 1.0, 0.01);
  std::cout << "FIGURE: after a reflex stop tau_cmd is " << first / before << " of the push's "
            << before << " Nm on the first tick, " << half / before << " after 250 ms, "
            << whole / before << " after 500 ms" << std::endl;
  p.resume_time_s = 0.0;
  EXPECT_THROW(makeController(p), std::invalid_argument);
}

// The velocity part of the avatar prediction counts only while the avatar follows (or fades in):
// its share rises over avatar_velocity_share_rise_s while it does, falls over
// avatar_velocity_share_fall_s when it reports a stop or holds, and when its feedback goes stale.
TEST_F(OperatorArmControllerFaults, AvatarVelocityShareFollowsTheAvatarsState) {
  OperatorArmControllerParams p = params_;
  p.avatar_velocity_share_rise_s = 0.5;
  p.avatar_velocity_share_fall_s = 0.05;
  auto controller = makeController(p);
  std::int64_t tick = 0;
  auto step = [&](bool send, AvatarArmState state) {
    if (send) {
      AvatarFeedback f = feedback(static_cast<std::uint64_t>(tick + 1), 0.0);
      f.state = state;
      controller->submitFeedback(f);
    }
    const double share = controller->update(stateAt(tick, kHome)).telemetry.avatar_velocity_share;
    ++tick;
    return share;
  };
  for (int k = 0; k < 100; ++k)  // holding (the start): no velocity part
    EXPECT_EQ(step(true, AvatarArmState::kHolding), 0.0);
  double quarter = 0.0, whole = 0.0;
  for (int k = 1; k <= 600; ++k) {
    const double share =
        step(true, k < 300 ? AvatarArmState::kFadingIn : AvatarArmState::kFollowing);
    if (k == 125)
      quarter = share;
    if (k == 500)
      whole = share;
  }
  EXPECT_NEAR(quarter, 0.25, 1e-9);
  EXPECT_NEAR(whole, 1.0, 1e-9);
  double stopped_half = 0.0, stopped = 0.0;
  for (int k = 1; k <= 60; ++k) {
    const double share = step(true, AvatarArmState::kStopped);
    if (k == 25)
      stopped_half = share;
    stopped = share;
  }
  EXPECT_NEAR(stopped_half, 0.5, 1e-9);
  EXPECT_EQ(stopped, 0.0);
  for (int k = 0; k < 600; ++k)
    step(true, AvatarArmState::kFollowing);
  // Feedback stops: the share holds until the 100 ms timeout, then falls within 50 ms.
  double at_timeout = 0.0, after = 1.0;
  for (int k = 1; k <= 200; ++k) {
    const double share = step(false, AvatarArmState::kFollowing);
    if (k == 90)
      at_timeout = share;
    if (k == 160)
      after = share;
  }
  EXPECT_EQ(at_timeout, 1.0);
  EXPECT_EQ(after, 0.0);
  p.avatar_velocity_share_fall_s = 0.0;
  EXPECT_THROW(makeController(p), std::invalid_argument);
}

// The predicted avatar's alpha also fades tau_cmd: the same inputs with the fade on and off give
// tau_cmd scaled by the smallest predicted alpha, which falls below 1 when the operator moves the
// hand fast enough for the predicted avatar to near its velocity limits.
TEST_F(OperatorArmControllerFaults, PredictedAvatarAlphaFadesTheCommand) {
  OperatorArmControllerParams with = params_;
  OperatorArmControllerParams without = params_;
  without.avatar_alpha_scales_command = false;
  auto a = makeController(with);
  auto b = makeController(without);
  double smallest = 1.0;
  for (std::int64_t tick = 0; tick < 1500; ++tick) {
    // The operator arm swings joint 1 at up to 2 rad/s (0.5 rad, 0.64 Hz) and pushes along x.
    const double t = static_cast<double>(tick) * 1e-3;
    Vector7d q = kHome;
    q[0] = 0.5 * std::sin(4.0 * t);
    OperatorRobotState s = stateAt(tick, q);
    s.qd_rad_per_s[0] = 2.0 * std::cos(4.0 * t);
    s.ft_wrench_in_hand.x() = 10.0;
    for (auto* c : {a.get(), b.get()}) {
      AvatarFeedback f = feedback(static_cast<std::uint64_t>(tick + 1), 0.0);
      f.state = AvatarArmState::kFollowing;
      c->submitFeedback(f);
    }
    const OperatorArmTelemetry ta = a->update(s).telemetry;
    const OperatorArmTelemetry tb = b->update(s).telemetry;
    ASSERT_EQ(tb.alpha_avatar_command, 1.0);
    EXPECT_NEAR(ta.alpha_avatar_command, ta.alpha_avatar.minCoeff(), 1e-15);
    EXPECT_LT((ta.tau_cmd_nm - ta.alpha_avatar_command * tb.tau_cmd_nm).norm(), 1e-9) << tick;
    smallest = std::min(smallest, ta.alpha_avatar_command);
  }
  std::cout << "FIGURE: smallest predicted avatar alpha on tau_cmd " << smallest << std::endl;
  EXPECT_LT(smallest, 0.5);
}

// Feedback stops for 1 s: after the 100 ms timeout the feedback fades out over 0.5 s, smoothly;
// the operator's limit avoidance stays; when feedback returns it fades back in.
TEST_F(OperatorArmControllerFaults, FeedbackTimeoutFadesOutAndBackInWhileLimitAvoidanceStays) {
  auto controller = makeController(params_);
  Vector7d q = kHome;
  q[0] = operator_->upperLimits()[0] - 0.06;  // joint 1 in its limit zone: tau_lo != 0
  std::uint64_t sequence = 0;
  double max_step_nm = 0.0;
  Vector7d tau_f_previous = Vector7d::Zero();
  double fade_at_timeout = -1.0, t_faded_out = -1.0, t_faded_in = -1.0;
  Vector7d tau_lo_with_feedback = Vector7d::Zero();
  for (int k = 0; k < 3000; ++k) {
    const double t = k * kControlPeriodS;
    const bool link_up = t < 1.0 || t >= 2.0;
    if (link_up)
      controller->submitFeedback(feedback(++sequence, 12.0));
    const OperatorArmOutput& out = controller->update(stateAt(k, q));
    const OperatorArmTelemetry& tm = out.telemetry;
    ASSERT_TRUE(out.tau_nm.allFinite());
    if (k > 0)
      max_step_nm = std::max(max_step_nm, (tm.tau_f_nm - tau_f_previous).cwiseAbs().maxCoeff());
    tau_f_previous = tm.tau_f_nm;
    if (k == 999) {
      EXPECT_EQ(tm.feedback_fade, 1.0);
      EXPECT_GT(tm.tau_f_nm.norm(), 1.0);
      tau_lo_with_feedback = tm.tau_lo_nm;
      ASSERT_GT(tau_lo_with_feedback.norm(), 0.1);
    }
    // Within the timeout nothing changes.
    if (t > 1.0 && t < 1.099) {
      EXPECT_EQ(tm.feedback_fade, 1.0) << "t = " << t;
    }
    if (std::abs(t - 1.1) < 1e-9)
      fade_at_timeout = tm.feedback_fade;
    if (t > 1.0 && t_faded_out < 0.0 && tm.feedback_fade == 0.0)
      t_faded_out = t;
    if (t > 1.0 && t < 2.0) {
      EXPECT_LT((tm.tau_lo_nm - tau_lo_with_feedback).norm(), 1e-12);  // limit avoidance stays
    }
    if (t >= 2.0 && t_faded_in < 0.0 && tm.feedback_fade == 1.0)
      t_faded_in = t;
    if (k == 1999) {
      EXPECT_FALSE(tm.feedback_fresh);
      EXPECT_EQ(tm.tau_f_nm.norm(), 0.0);
    }
  }
  const OperatorArmTelemetry& tm = controller->output().telemetry;
  std::printf(
      "[ figure ] feedback lost at 1.000 s: fade 0 at %.3f s; back at 2.000 s: fade 1 at "
      "%.3f s; largest tau_f step %.4f Nm/tick\n",
      t_faded_out, t_faded_in, max_step_nm);
  EXPECT_GT(fade_at_timeout, 0.99);
  EXPECT_NEAR(t_faded_out, 1.0 + params_.feedback_timeout_s + params_.feedback_fade_time_s, 0.003);
  EXPECT_NEAR(t_faded_in, 2.0 + params_.feedback_fade_time_s, 0.003);
  EXPECT_LT(max_step_nm, 0.1);  // a smooth fade, no step
  EXPECT_EQ(tm.feedback_timeouts, 1u);
  EXPECT_EQ(tm.feedback_fade, 1.0);
}

// User-study mode 2: force feedback off. tau_f fades to zero; on again, it returns.
TEST_F(OperatorArmControllerFaults, ForceFeedbackOffRemovesTauF) {
  auto controller = makeController(params_);
  for (int k = 0; k < 2000; ++k) {
    if (k == 600)
      controller->setForceFeedbackEnabled(false);
    if (k == 1400)
      controller->setForceFeedbackEnabled(true);
    controller->submitFeedback(feedback(k + 1, 8.0));
    const OperatorArmOutput& out = controller->update(stateAt(k, kHome));
    if (k == 599) {
      EXPECT_GT(out.telemetry.tau_f_nm.norm(), 0.5);
    }
    if (k == 1200) {
      EXPECT_EQ(out.telemetry.tau_f_nm.norm(), 0.0);
      EXPECT_FALSE(out.telemetry.force_feedback_enabled);
    }
    if (k == 1999) {
      EXPECT_EQ(out.telemetry.feedback_fade, 1.0);
    }
  }
}

TEST_F(OperatorArmControllerFaults, BadFeedbackIsRefusedAndCountedByReason) {
  auto controller = makeController(params_);
  int k = 0;
  auto tick = [&]() { return controller->update(stateAt(k++, kHome)).telemetry; };
  controller->submitFeedback(feedback(10, 5.0));
  EXPECT_EQ(tick().feedback_accepted, 1u);

  AvatarFeedback f = feedback(11, 5.0);
  f.frame_id = FixedName("avatar/left/link0");
  controller->submitFeedback(f);
  EXPECT_EQ(tick().last_feedback_status, FeedbackStatus::kWrongFrame);

  f = feedback(12, 5.0);
  f.joint_count = 6;
  controller->submitFeedback(f);
  EXPECT_EQ(tick().last_feedback_status, FeedbackStatus::kWrongJointCount);

  f = feedback(13, 5.0);
  f.sensor_wrench_in_hand[4] = kNan;
  controller->submitFeedback(f);
  EXPECT_EQ(tick().last_feedback_status, FeedbackStatus::kNonFinite);

  f = feedback(9, 5.0);  // older than the accepted one
  controller->submitFeedback(f);
  EXPECT_EQ(tick().last_feedback_status, FeedbackStatus::kOutOfOrder);

  f = feedback(14, 5.0);
  f.q_rad[3] = 0.5;  // beyond the elbow's upper limit
  controller->submitFeedback(f);
  EXPECT_EQ(tick().last_feedback_status, FeedbackStatus::kJointsOutOfRange);

  f = feedback(15, 5000.0);
  controller->submitFeedback(f);
  const OperatorArmTelemetry tm = tick();
  EXPECT_EQ(tm.last_feedback_status, FeedbackStatus::kWrenchTooLarge);
  EXPECT_EQ(tm.feedback_rejected, 6u);
  EXPECT_EQ(tm.feedback_accepted, 1u);
  EXPECT_TRUE(controller->output().tau_nm.allFinite());
  EXPECT_STREQ(toString(FeedbackStatus::kWrongFrame), "wrong frame");
}

// A bad robot state holds the last safe torque, decaying linearly to zero over
// fault_decay_time_s; the pose is not sent; the state is counted.
TEST_F(OperatorArmControllerFaults, BadStateHoldsTheLastTorqueDecayingToZero) {
  auto controller = makeController(params_);
  Vector7d q = kHome;
  q[0] = operator_->upperLimits()[0] - 0.05;  // limit avoidance gives a steady torque
  std::int64_t k = 0;
  for (; k < 300; ++k)
    controller->update(stateAt(k, q));
  const Vector7d steady = controller->output().tau_nm;
  ASSERT_GT(steady.norm(), 1.0);
  const int decay_ticks = static_cast<int>(std::lround(params_.fault_decay_time_s / 0.001));
  for (int i = 1; i <= decay_ticks + 20; ++i, ++k) {
    OperatorRobotState s = stateAt(k, q);
    s.q_rad[2] = (i % 3 == 0) ? kInf : kNan;
    const OperatorArmOutput& out = controller->update(s);
    ASSERT_EQ(out.status, OperatorControllerStatus::kBadState);
    ASSERT_FALSE(out.pose_command_valid);
    const double share = std::max(0.0, 1.0 - static_cast<double>(i) / decay_ticks);
    ASSERT_LT((out.tau_nm - share * steady).norm(), 1e-9) << "tick " << i;
  }
  EXPECT_EQ(controller->output().tau_nm.norm(), 0.0);
  EXPECT_EQ(controller->output().telemetry.bad_states,
            static_cast<std::uint64_t>(decay_ticks + 20));
  // Recovery: valid states again; the torque rises at the rate limit.
  const OperatorArmOutput& out = controller->update(stateAt(k++, q));
  EXPECT_EQ(out.status, OperatorControllerStatus::kOk);
  EXPECT_LE(out.tau_nm.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
}

// Random states and feedback with NaN, inf and absurd values never give a non-finite torque,
// and the output always respects the effort limits and the 1000 Nm/s rate.
TEST_F(OperatorArmControllerFaults, NonFiniteOrAbsurdInputsNeverGiveNonFiniteTorque) {
  auto controller = makeController(params_);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 9);
  const double bad_values[] = {kNan, kInf, -kInf, 1e300, -1e300};
  const Vector7d effort = Vector7d(operator_->effortLimits());
  Vector7d previous = Vector7d::Zero();
  int finite_outputs = 0;
  for (int k = 0; k < 4000; ++k) {
    OperatorRobotState s = stateAt(k, kHome);
    for (int i = 0; i < 7; ++i) {
      s.q_rad[i] += 0.3 * unit(rng);
      s.qd_rad_per_s[i] = 0.5 * unit(rng);
    }
    for (int i = 0; i < 6; ++i)
      s.ft_wrench_in_hand[i] = 30.0 * unit(rng);
    if (pick(rng) == 0)
      s.q_rad[pick(rng) % 7] = bad_values[pick(rng) % 5];
    if (pick(rng) == 0)
      s.qd_rad_per_s[pick(rng) % 7] = bad_values[pick(rng) % 5];
    if (pick(rng) == 0)
      s.ft_wrench_in_hand[pick(rng) % 6] = bad_values[pick(rng) % 5];
    if (pick(rng) == 0)
      s.stamp_ns -= 5000000;  // out of order
    AvatarFeedback f = feedback(k + 1, 20.0 * unit(rng));
    if (pick(rng) == 0)
      f.q_rad[pick(rng) % 7] = bad_values[pick(rng) % 5];
    if (pick(rng) == 0)
      f.panda_wrench_in_hand[pick(rng) % 6] = bad_values[pick(rng) % 5];
    if (pick(rng) == 0)
      f.sensor_wrench_in_hand[pick(rng) % 6] = bad_values[pick(rng) % 5];
    if (pick(rng) < 8)
      controller->submitFeedback(f);
    const OperatorArmOutput& out = controller->update(s);
    ASSERT_TRUE(out.tau_nm.allFinite()) << "tick " << k;
    ASSERT_TRUE((out.tau_nm.cwiseAbs().array() <= effort.array() + 1e-12).all());
    ASSERT_LE((out.tau_nm - previous).cwiseAbs().maxCoeff(), 1.0 + 1e-9);
    if (out.pose_command_valid) {
      ASSERT_TRUE(out.pose_command.position_torso_hand_m.allFinite());
      ASSERT_TRUE(out.pose_command.orientation_torso_hand.coeffs().allFinite());
    }
    ASSERT_TRUE(out.telemetry.tau_sum_nm.allFinite() ||
                out.status != OperatorControllerStatus::kOk);
    finite_outputs += out.status == OperatorControllerStatus::kOk ? 1 : 0;
    previous = out.tau_nm;
  }
  const OperatorArmTelemetry& tm = controller->output().telemetry;
  std::printf("[ figure ] fuzz: %d ok ticks, %llu refused states, %llu refused feedback\n",
              finite_outputs, static_cast<unsigned long long>(tm.bad_states),
              static_cast<unsigned long long>(tm.feedback_rejected));
  EXPECT_GT(tm.bad_states, 100u);
  EXPECT_GT(tm.feedback_rejected, 100u);
  EXPECT_GT(finite_outputs, 1000);
}

// A huge operator wrench: the torque respects the effort limits and rises at 1000 Nm/s.
TEST_F(OperatorArmControllerFaults, OutputIsBoundedByEffortLimitsAndRate) {
  auto controller = makeController(params_);
  const Vector7d effort = Vector7d(operator_->effortLimits());
  Vector7d previous = Vector7d::Zero();
  double max_step = 0.0;
  for (int k = 0; k < 200; ++k) {
    OperatorRobotState s = stateAt(k, kHome);
    s.ft_wrench_in_hand << 500.0, -400.0, 800.0, 60.0, -60.0, 60.0;
    const OperatorArmOutput& out = controller->update(s);
    max_step = std::max(max_step, (out.tau_nm - previous).cwiseAbs().maxCoeff());
    EXPECT_TRUE((out.tau_nm.cwiseAbs().array() <= effort.array() + 1e-12).all());
    previous = out.tau_nm;
  }
  EXPECT_NEAR(max_step, 1.0, 1e-9);  // the rate limit is reached, never exceeded
}

TEST_F(OperatorArmControllerFaults, RobotInReflexGetsZeroTorqueAndRestartsFromZero) {
  auto controller = makeController(params_);
  Vector7d q = kHome;
  q[0] = operator_->upperLimits()[0] - 0.05;
  std::int64_t k = 0;
  for (; k < 100; ++k)
    controller->update(stateAt(k, q));
  ASSERT_GT(controller->output().tau_nm.norm(), 1.0);
  OperatorRobotState s = stateAt(k++, q);
  s.mode = plant::ArmMode::kReflex;
  EXPECT_EQ(controller->update(s).status, OperatorControllerStatus::kRobotNotMoving);
  EXPECT_EQ(controller->output().tau_nm.norm(), 0.0);
  EXPECT_LE(controller->update(stateAt(k++, q)).tau_nm.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
}

// The pose for the avatar: the hand frame in the operator torso, stamped, numbered.
TEST_F(OperatorArmControllerFaults, PoseCommandIsTheHandInTheTorsoFrameStampedAndNumbered) {
  auto controller = makeController(params_);
  const plant::ArmModel chain = plant::ArmModel::fromFile(test::urdfPath("operator.urdf"),
                                                          "operator/torso", "operator/left/hand");
  std::unique_ptr<plant::ArmModel> torso_model = chain.clone();
  Vector7d q = kHome;
  q[1] = 0.3;
  q[4] = -0.4;
  torso_model->setState(Eigen::VectorXd(q), Eigen::VectorXd::Zero(7), false);
  const Eigen::Isometry3d expected = torso_model->tipPose();
  for (int k = 0; k < 3; ++k) {
    const OperatorArmOutput& out = controller->update(stateAt(100 + k, q));
    ASSERT_TRUE(out.pose_command_valid);
    EXPECT_EQ(out.pose_command.sequence, static_cast<std::uint64_t>(k + 1));
    EXPECT_EQ(out.pose_command.stamp_ns, (100 + k) * 1000000);
    EXPECT_STREQ(out.pose_command.frame_id.c_str(), "torso");
    EXPECT_LT((out.pose_command.position_torso_hand_m - expected.translation()).norm(), 1e-9);
    EXPECT_LT(out.pose_command.orientation_torso_hand.angularDistance(
                  Eigen::Quaterniond(expected.linear())),
              1e-9);
  }
}

// A new feedback gain is applied through a first-order filter, never as a step; an
// out-of-range tuning is refused with the field's name and changes nothing.
TEST_F(OperatorArmControllerFaults, TuningIsAppliedSmoothlyAndBadTuningIsRefused) {
  auto controller = makeController(params_);
  std::int64_t k = 0;
  for (; k < 800; ++k) {
    controller->submitFeedback(feedback(k + 1, 10.0));
    controller->update(stateAt(k, kHome));
  }
  const double before = controller->output().telemetry.tau_f_nm.norm();
  ASSERT_GT(before, 0.5);
  OperatorArmTuning tuning = params_.initialTuning();
  tuning.feedback_gain = 2.0;
  controller->submitTuning(tuning);
  double largest_step = 0.0, previous = before;
  double after_one_tick = 0.0;
  const int settle = static_cast<int>(5.0 * params_.tuning_time_constant_s / 0.001);
  for (int i = 0; i < settle; ++i, ++k) {
    controller->submitFeedback(feedback(k + 1, 10.0));
    const double now = controller->update(stateAt(k, kHome)).telemetry.tau_f_nm.norm();
    if (i == 0)
      after_one_tick = now;
    largest_step = std::max(largest_step, std::abs(now - previous));
    previous = now;
  }
  EXPECT_LT(after_one_tick - before, 0.01 * before);
  EXPECT_NEAR(previous, 2.0 * before, 0.01 * before);
  EXPECT_LT(largest_step, 0.01 * before);
  EXPECT_NEAR(controller->output().telemetry.tuning.feedback_gain, 2.0, 0.01);
  // The display filter's cut-off is taken at once.
  OperatorArmTuning unfiltered = tuning;
  unfiltered.feedback_cutoff_hz = 0.0;
  controller->submitTuning(unfiltered);
  controller->submitFeedback(feedback(k + 1, 10.0));
  controller->update(stateAt(k++, kHome));
  EXPECT_EQ(controller->output().telemetry.tuning.feedback_cutoff_hz, 0.0);

  OperatorArmTuning bad = tuning;
  bad.observer_amplitude_min = 600.0;  // above the max
  try {
    controller->submitTuning(bad);
    FAIL() << "min above max accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("observer_amplitude_min"), std::string::npos);
  }
  for (double cutoff : {-1.0, 500.0, kNan}) {
    bad = tuning;
    bad.feedback_cutoff_hz = cutoff;
    try {
      controller->submitTuning(bad);
      FAIL() << "feedback_cutoff_hz " << cutoff << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("feedback_cutoff_hz"), std::string::npos);
    }
  }
  bad = tuning;
  bad.command_gain = kNan;
  EXPECT_THROW(controller->submitTuning(bad), std::invalid_argument);
  controller->update(stateAt(k++, kHome));
  EXPECT_EQ(controller->output().telemetry.tuning.command_gain, tuning.command_gain);
}

TEST_F(OperatorArmControllerFaults, BadParametersAreRefusedByName) {
  OperatorArmControllerParams p = params_;
  p.feedback_timeout_s = 0.0;
  expectRefusedNaming(p, "feedback_timeout_s");
  p = params_;
  p.operator_limits.position_threshold_rad = -0.1;
  EXPECT_THROW(makeController(p), std::invalid_argument);
  // Above the robot contract's rate limit.
  p = params_;
  p.torque_rate_limit_nm_per_s = 1500.0;
  expectRefusedNaming(p, "torque_rate_limit_nm_per_s");
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
