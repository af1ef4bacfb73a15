// OperatorArmController, Eq. (1), in closed loop with a small operator plant and a simulated
// human (test_operator_arm_controller_plant.h): weightless motion, operator limit avoidance,
// force feedback direction, lower-arm feedback, the oscillation observer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "avatar_telemanip/control/operator_arm_controller.h"
#include "test_operator_arm_controller_plant.h"

namespace avatar_telemanip {
namespace control {
namespace {

using test::HumanParams;
using test::OperatorTestPlant;

const Vector7d kHome = (Vector7d() << 0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0).finished();

class OperatorArmControllerLoop : public ::testing::Test {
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

  AvatarFeedback feedbackSample(std::uint64_t sequence,
                                const Vector6d& sensor,
                                const Vector6d& panda,
                                const Vector7d& q) {
    AvatarFeedback f;
    f.frame_id = FixedName("hand");
    f.sequence = sequence;
    f.stamp_ns = static_cast<std::int64_t>(sequence) * 1000000;
    f.sensor_wrench_in_hand = sensor;
    f.panda_wrench_in_hand = panda;
    f.q_rad = q;
    f.state = AvatarArmState::kFollowing;
    return f;
  }

  // RMS of the human's force while it moves the hand along a free-motion trajectory: +-12 cm
  // forward-back and +-8 cm up-down around the start, 0.5 Hz and 0.35 Hz, hand orientation held.
  double freeMotionHumanForceRms(double command_gain, double* peak_n) {
    OperatorArmControllerParams p = params_;
    p.command_gain = command_gain;
    auto controller = makeController(p);
    OperatorTestPlant plant(*operator_, kHome);
    const Eigen::Isometry3d start = plant.tipPose();
    const Eigen::Matrix3d r_base_torso = pose_torso_operator_base_.linear().transpose();
    const HumanParams human;
    double sum = 0.0;
    int n = 0;
    *peak_n = 0.0;
    for (int k = 0; k < 8000; ++k) {
      const double t = k * kControlPeriodS;
      const double w1 = 2.0 * M_PI * 0.5, w2 = 2.0 * M_PI * 0.35;
      // Smooth start: the amplitude grows over the first second.
      const double ramp = std::min(1.0, t);
      const Eigen::Vector3d offset_torso(0.12 * ramp * std::sin(w1 * t), 0.0,
                                         0.08 * ramp * std::sin(w2 * t));
      const Eigen::Vector3d velocity_torso(0.12 * ramp * w1 * std::cos(w1 * t), 0.0,
                                           0.08 * ramp * w2 * std::cos(w2 * t));
      Eigen::Isometry3d goal = start;
      goal.translation() += r_base_torso * offset_torso;
      const Vector6d human_wrench = plant.humanWrench(human, goal, r_base_torso * velocity_torso);
      const OperatorArmOutput& out = controller->update(plant.state());
      EXPECT_EQ(out.status, OperatorControllerStatus::kOk);
      plant.step(out.tau_nm, human_wrench);
      if (t >= 2.0) {
        const double f = human_wrench.head<3>().norm();
        sum += f * f;
        ++n;
        *peak_n = std::max(*peak_n, f);
      }
    }
    return std::sqrt(sum / n);
  }

  std::unique_ptr<plant::ArmModel> operator_;
  std::unique_ptr<plant::ArmModel> avatar_;
  Eigen::Isometry3d pose_torso_operator_base_;
  Eigen::Isometry3d pose_torso_avatar_base_;
  OperatorArmControllerParams params_;
};

// Fig. 9: the force needed to move the arm with the controller vs. with tau_cmd = 0 (the robot's
// gravity compensation and the controller's other terms only).
TEST_F(OperatorArmControllerLoop, WeightlessMotionNeedsAtMostAThirdOfTheForce) {
  double peak_with = 0.0, peak_without = 0.0;
  const double with_controller = freeMotionHumanForceRms(params_.command_gain, &peak_with);
  const double without = freeMotionHumanForceRms(0.0, &peak_without);
  std::printf(
      "[ figure ] free motion, human force rms (peak): tau_cmd on %.2f N (%.2f N), "
      "tau_cmd = 0 %.2f N (%.2f N), ratio %.3f\n",
      with_controller, peak_with, without, peak_without, with_controller / without);
  RecordProperty("force_rms_with_controller_n", std::to_string(with_controller));
  RecordProperty("force_rms_without_n", std::to_string(without));
  EXPECT_GT(without, 1.0);  // the motion does need force without assistance
  EXPECT_LE(with_controller, without / 3.0);
  EXPECT_LE(peak_with, peak_without / 3.0);
}

// A human pushes joint 1 toward its upper limit with a moderate force (8 N at the hand, about
// 5 Nm on joint 1): each tick the intended hand pose is where the hand would be with joint 1
// 0.3 rad further on.
TEST_F(OperatorArmControllerLoop, PushedJointStopsBeforeItsLimitWithAlphaZeroHalfway) {
  auto controller = makeController(params_);
  const double upper = operator_->upperLimits()[0];
  Vector7d start = kHome;
  start[0] = upper - 0.5;
  OperatorTestPlant plant(*operator_, start);
  const double t_p = params_.operator_limits.position_threshold_rad;
  std::unique_ptr<plant::ArmModel> fk = operator_->clone();
  HumanParams human;
  human.max_force_n = 8.0;
  human.max_torque_nm = 1.0;
  double max_q = -1e9;
  double min_distance = 1e9;
  int ticks_past_halfway = 0, alpha_nonzero_past_halfway = 0;
  int ticks_outside = 0, alpha_not_one_outside = 0;
  for (int k = 0; k < 6000; ++k) {
    Vector7d further = plant.q();
    further[0] += 0.3;
    fk->setState(Eigen::VectorXd(further), Eigen::VectorXd::Zero(7), false);
    const Vector6d human_wrench = plant.humanWrench(human, fk->tipPose());
    const OperatorArmOutput& out = controller->update(plant.state());
    const double d = upper - plant.q()[0];
    const double speed_margin = operator_->velocityLimits()[0] - std::abs(plant.qd()[0]);
    if (d <= 0.5 * t_p) {
      ++ticks_past_halfway;
      alpha_nonzero_past_halfway += out.telemetry.alpha[0] > 0.0 ? 1 : 0;
    }
    if (d >= t_p && speed_margin >= params_.operator_limits.velocity_threshold_rad_per_s) {
      ++ticks_outside;
      alpha_not_one_outside += out.telemetry.alpha[0] < 1.0 ? 1 : 0;
    }
    plant.step(out.tau_nm, human_wrench);
    max_q = std::max(max_q, plant.q()[0]);
    min_distance = std::min(min_distance, upper - plant.q()[0]);
  }
  std::printf(
      "[ figure ] pushed joint 1: closest %.2f deg to its limit (threshold %.1f deg, "
      "halfway %.1f deg), %d ticks past halfway\n",
      min_distance * 180.0 / M_PI, t_p * 180.0 / M_PI, 0.5 * t_p * 180.0 / M_PI,
      ticks_past_halfway);
  EXPECT_LT(max_q, upper);
  EXPECT_GT(min_distance, 0.0);
  ASSERT_GT(ticks_past_halfway, 100) << "the push must reach past halfway for the check";
  EXPECT_EQ(alpha_nonzero_past_halfway, 0);
  ASSERT_GT(ticks_outside, 100);
  EXPECT_EQ(alpha_not_one_outside, 0);
}

// The operator feels what the avatar hand feels: an environment force on the avatar hand along
// its -x (pushing it back from where the fingers point) moves the free operator hand along its
// own -x.
TEST_F(OperatorArmControllerLoop, AvatarHandPushedBackPushesTheOperatorHandBack) {
  // Force feedback alone: the avatar of this loop reports the same joints while the operator
  // hand moves, so a prediction of its limits (Eq. (8)) would act on an arm that is not there.
  params_.avatar_limit_avoidance_enabled = false;
  auto controller = makeController(params_);
  OperatorTestPlant plant(*operator_, kHome);
  const Eigen::Isometry3d start = plant.tipPose();
  Vector6d sensor = Vector6d::Zero();
  sensor.x() = -5.0;
  for (int k = 0; k < 400; ++k) {
    controller->submitFeedback(feedbackSample(k + 1, sensor, sensor, kHome));
    const OperatorArmOutput& out = controller->update(plant.state());
    plant.step(out.tau_nm, Vector6d::Zero());
  }
  const Eigen::Vector3d moved_in_start_hand =
      start.linear().transpose() * (plant.tipPose().translation() - start.translation());
  std::printf("[ figure ] hand motion under -5 N x feedback in 400 ms: (%.1f, %.1f, %.1f) mm\n",
              1e3 * moved_in_start_hand.x(), 1e3 * moved_in_start_hand.y(),
              1e3 * moved_in_start_hand.z());
  EXPECT_LT(moved_in_start_hand.x(), -0.002);
  EXPECT_GT(std::abs(moved_in_start_hand.x()), 2.0 * moved_in_start_hand.tail<2>().norm());
}

// Fig. 4: the avatar's lower arm rests on the table. The wrist sensor reads nothing, the arm's
// estimate reads the contact: the operator feels it through f_diff.
TEST_F(OperatorArmControllerLoop, LowerArmContactIsFeltThroughTheArmEstimate) {
  auto controller = makeController(params_);
  OperatorTestPlant plant(*operator_, kHome);
  Vector6d panda = Vector6d::Zero();
  panda.z() = 10.0;
  panda.tail<3>() << 0.8, -0.4, 0.2;  // a lower-arm contact also shows as a torque at the hand
  const OperatorArmOutput* out = nullptr;
  for (int k = 0; k < 1000; ++k) {
    controller->submitFeedback(feedbackSample(k + 1, Vector6d::Zero(), panda, kHome));
    out = &controller->update(plant.state());
    plant.step(Vector7d::Zero(), Vector6d::Zero());  // arm held still: look at the command
  }
  const double deadband = params_.force_feedback.diff_deadband_n;
  EXPECT_NEAR(out->telemetry.f_diff_n.z(), 10.0 - deadband, 0.01);
  EXPECT_LT(out->telemetry.tau_sensor_nm.norm(), 1e-12);
  Jacobian6x7 j;
  {
    std::unique_ptr<plant::ArmModel> m = operator_->clone();
    m->setState(Eigen::VectorXd(plant.q()), Eigen::VectorXd(plant.qd()), false);
    Eigen::MatrixXd jx(6, 7);
    m->bodyJacobian(jx);
    j = jx;
  }
  Vector6d felt = Vector6d::Zero();
  felt.z() = out->telemetry.f_diff_n.z();
  EXPECT_LT((out->telemetry.tau_diff_nm - j.transpose() * felt).norm(), 1e-9);
  EXPECT_GT(out->telemetry.tau_f_nm.norm(), 0.5);
}

// Fig. 10 in a reduced loop: the avatar's feedback force rings at the observed bin (5.86 Hz,
// 5 N on top of a 10 N contact) while the simulated human holds the operator arm. The observer
// removes the feedback; a steady contact of the same size keeps it.
TEST_F(OperatorArmControllerLoop, ObserverRemovesFeedbackThatOscillatesAtTheObservedBin) {
  for (const bool ringing : {true, false}) {
    auto controller = makeController(params_);
    OperatorTestPlant plant(*operator_, kHome);
    const Eigen::Isometry3d hold = plant.tipPose();
    const HumanParams human;
    double beta_at_2s = 1.0, t_beta_02 = -1.0;
    double early_amplitude = 0.0, late_amplitude = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * kControlPeriodS;
      const double f_hz = 3.0 / (512 * kControlPeriodS);  // bin 3
      Vector6d sensor = Vector6d::Zero();
      sensor.z() = 10.0 + (ringing ? 5.0 * std::sin(2.0 * M_PI * f_hz * t) : 0.0);
      controller->submitFeedback(feedbackSample(k + 1, sensor, sensor, kHome));
      const Vector6d human_wrench = plant.humanWrench(human, hold);
      const OperatorArmOutput& out = controller->update(plant.state());
      plant.step(out.tau_nm, human_wrench);
      const double tau_f_dev = out.telemetry.tau_f_nm.norm();
      if (t > 0.55 && t < 0.75)
        early_amplitude = std::max(early_amplitude, tau_f_dev);
      if (t > 2.5)
        late_amplitude = std::max(late_amplitude, tau_f_dev);
      if (t_beta_02 < 0.0 && out.telemetry.beta <= 0.2)
        t_beta_02 = t;
      if (k == 1999)
        beta_at_2s = out.telemetry.beta;
    }
    if (ringing) {
      std::printf(
          "[ figure ] ringing feedback: beta <= 0.2 at %.3f s, beta(2 s) = %.3f, "
          "|tau_f| %.3f Nm -> %.3f Nm\n",
          t_beta_02, beta_at_2s, early_amplitude, late_amplitude);
      ASSERT_GT(t_beta_02, 0.0);
      EXPECT_LT(t_beta_02, 1.5);
      EXPECT_LE(beta_at_2s, 0.2);
      EXPECT_LT(late_amplitude, 0.1 * early_amplitude);
    } else {
      EXPECT_EQ(t_beta_02, -1.0);
      EXPECT_GT(beta_at_2s, 0.99);
    }
  }
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
