// PredictiveAvatarModel, Eq. (8): prediction ahead of a delayed avatar, avatar limits felt
// early, seeding from the measured joints, and the damped mapping into operator torques.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "avatar_telemanip/control/predictive_avatar_model.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"

namespace avatar_telemanip {
namespace control {
namespace {

std::string urdf(const std::string& name) {
  return std::string(AVATAR_TELEMANIP_URDF_DIR) + "/" + name;
}

const Vector7d kHome = (Vector7d() << 0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0).finished();

class PredictiveAvatarModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    avatar_ = std::make_unique<plant::ArmModel>(
        plant::ArmModel::fromFile(urdf("avatar.urdf"), "avatar/left/link0", "avatar/left/hand"));
    const plant::ArmModel torso_chain =
        plant::ArmModel::fromFile(urdf("avatar.urdf"), "avatar/torso", "avatar/left/hand");
    pose_torso_base_ = torso_chain.linkPose(torso_chain.linkIndex("avatar/left/link0"));
    operator_ = std::make_unique<plant::ArmModel>(plant::ArmModel::fromFile(
        urdf("operator_optimised.urdf"), "operator/left/link0", "operator/left/hand"));
    fk_ = avatar_->clone();
  }

  // The avatar hand pose for avatar joints q, in the avatar torso frame.
  Eigen::Isometry3d handInTorso(const Vector7d& q) {
    const Eigen::VectorXd qx = q;
    fk_->setState(qx, Eigen::VectorXd::Zero(7), false);
    return pose_torso_base_ * fk_->tipPose();
  }

  Jacobian6x7 bodyJacobian(plant::ArmModel& model, const Vector7d& q) {
    const Eigen::VectorXd qx = q;
    model.setState(qx, Eigen::VectorXd::Zero(7), false);
    Eigen::MatrixXd j(6, 7);
    model.bodyJacobian(j);
    return j;
  }

  std::unique_ptr<plant::ArmModel> avatar_;
  std::unique_ptr<plant::ArmModel> operator_;
  std::unique_ptr<plant::ArmModel> fk_;
  Eigen::Isometry3d pose_torso_base_;
};

// The avatar's joints follow the commanded pose 200 ms late (its impedance controller and the
// network); the model predicts them from the operator's current pose. The avatar stand-in
// tracks the delayed goal by chained IK (each solution seeded from its previous one), as an arm
// that moves continuously and settles its redundancy by minimal motion.
TEST_F(PredictiveAvatarModelTest, PredictionLeadsTheMeasuredAvatarJointsByTheDelay) {
  PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome);
  const Jacobian6x7 j_operator = bodyJacobian(*operator_, kHome);
  const int delay_ticks = 200;
  const int ticks = 6000;
  std::vector<Eigen::Isometry3d> goal(ticks);
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kControlPeriodS;
    Vector7d q = kHome;
    q[0] += 0.6 * std::sin(2.0 * M_PI * 0.4 * t);
    q[1] += 0.3 * std::sin(2.0 * M_PI * 0.25 * t);
    q[3] += 0.3 * std::sin(2.0 * M_PI * 0.3 * t + 1.0);
    q[5] += 0.2 * std::sin(2.0 * M_PI * 0.35 * t);
    goal[k] = handInTorso(q);
  }
  std::vector<Vector7d> truth(ticks);
  plant::InverseKinematics avatar_ik(*avatar_);
  Eigen::VectorXd avatar_q = kHome, solution(7);
  for (int k = 0; k < ticks; ++k) {
    const plant::IkResult r = avatar_ik.solve(
        pose_torso_base_.inverse() * goal[std::max(0, k - delay_ticks)], avatar_q, solution);
    ASSERT_TRUE(r.converged) << "tick " << k;
    avatar_q = solution;
    truth[k] = avatar_q;
  }
  std::vector<double> predicted(ticks), measured(ticks);
  PredictiveAvatarModelOutput out;
  int not_converged = 0;
  for (int k = 0; k < ticks; ++k) {
    const Vector7d& measured_q = truth[k];
    model.update(goal[k], &measured_q, j_operator, out);
    ASSERT_TRUE(out.seeded_from_measurement);
    not_converged += out.ik.converged ? 0 : 1;
    predicted[k] = out.q_rad[0];
    measured[k] = measured_q[0];
  }
  EXPECT_EQ(not_converged, 0);
  // The lag that best aligns predicted and measured joint 1.
  int best_lag = -1;
  double best_rms = 1e9;
  for (int lag = 0; lag <= 400; ++lag) {
    double sum = 0.0;
    int n = 0;
    for (int k = 1000; k < ticks; ++k) {
      const double e = measured[k] - predicted[k - lag];
      sum += e * e;
      ++n;
    }
    const double rms = std::sqrt(sum / n);
    if (rms < best_rms) {
      best_rms = rms;
      best_lag = lag;
    }
  }
  double unaligned = 0.0;
  for (int k = 1000; k < ticks; ++k)
    unaligned += std::pow(measured[k] - predicted[k], 2);
  unaligned = std::sqrt(unaligned / (ticks - 1000));
  std::printf(
      "[ figure ] prediction lead over measured avatar joint 1: best lag %d ms "
      "(rms %.5f rad aligned, %.4f rad unaligned), delay 200 ms\n",
      best_lag, best_rms, unaligned);
  RecordProperty("best_lag_ms", best_lag);
  EXPECT_NEAR(best_lag, 200, 10);
  EXPECT_LT(best_rms, 0.1 * unaligned);
}

// The avatar stretches its arm: the elbow (joint 4) moves toward its upper limit (straight arm),
// a motion no redundancy can avoid (the shoulder-wrist distance depends on joint 4 alone), and
// its measured joints arrive 200 ms late. The predicted limit torque is felt before the
// measured avatar even enters the threshold zone.
TEST_F(PredictiveAvatarModelTest, AvatarLimitIsFeltBeforeTheDelayedAvatarReachesIt) {
  PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome);
  const int joint = 3;
  const double upper = avatar_->upperLimits()[joint];
  const double t_p = model.params().limits.position_threshold_rad;
  const Jacobian6x7 j_operator = bodyJacobian(*operator_, kHome);
  const int delay_ticks = 200;
  const int ticks = 8000;
  const double speed_rad_per_s = 0.3;
  const double stop = upper - 0.03;  // the commanded motion ends 1.7 deg before the limit
  Vector7d start = kHome;
  start[1] = 0.3;
  std::vector<Eigen::Isometry3d> goal(ticks);
  std::vector<Vector7d> commanded(ticks);
  for (int k = 0; k < ticks; ++k) {
    commanded[k] = start;
    commanded[k][joint] =
        std::min(stop, start[joint] + speed_rad_per_s * std::max(0.0, k * kControlPeriodS - 0.5));
    goal[k] = handInTorso(commanded[k]);
  }
  double t_felt = -1.0, t_zone_measured = -1.0, t_zone_predicted = -1.0, t_zone_commanded = -1.0;
  double max_measured = -1e9;
  PredictiveAvatarModelOutput out;
  model.reset(start);
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kControlPeriodS;
    const Vector7d& measured = commanded[std::max(0, k - delay_ticks)];
    model.update(goal[k], &measured, j_operator, out);
    max_measured = std::max(max_measured, measured[joint]);
    if (t_felt < 0.0 && out.tau_la_nm.norm() > 0.05) {
      t_felt = t;
      // The felt wrench opposes the hand's motion toward the limit: moving the elbow further
      // with the wrench applied would do negative work on the avatar arm.
      const Jacobian6x7 j_avatar = bodyJacobian(*fk_, out.q_rad);
      Vector7d toward_limit = Vector7d::Zero();
      toward_limit[joint] = 1.0;
      const Vector6d hand_twist = j_avatar * toward_limit;
      EXPECT_LT(out.wrench_in_hand.dot(hand_twist), 0.0);
      EXPECT_LT(out.tau_model_nm[joint], 0.0);
    }
    if (t_zone_commanded < 0.0 && upper - commanded[k][joint] < t_p)
      t_zone_commanded = t;
    if (t_zone_predicted < 0.0 && upper - out.q_rad[joint] < t_p)
      t_zone_predicted = t;
    if (t_zone_measured < 0.0 && upper - measured[joint] < t_p)
      t_zone_measured = t;
  }
  std::printf(
      "[ figure ] avatar elbow limit: commanded pose enters the zone at %.3f s, "
      "prediction %.3f s, felt %.3f s, measured avatar %.3f s (felt %.0f ms earlier)\n",
      t_zone_commanded, t_zone_predicted, t_felt, t_zone_measured,
      1e3 * (t_zone_measured - t_felt));
  ASSERT_GT(t_felt, 0.0);
  ASSERT_GT(t_zone_measured, 0.0);
  EXPECT_LE(t_felt, t_zone_predicted + 0.005);
  EXPECT_GE(t_zone_measured - t_felt, 0.18);
  EXPECT_LT(max_measured, upper);
}

// Seeding from the measured joints keeps the prediction on the real arm's elbow.
TEST_F(PredictiveAvatarModelTest, NewMeasuredJointsReanchorTheElbowOfThePrediction) {
  PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome);
  const Jacobian6x7 j_operator = bodyJacobian(*operator_, kHome);
  Vector7d q_a = kHome;
  q_a[0] = 0.3;
  q_a[1] = 0.2;
  const Eigen::Isometry3d goal = handInTorso(q_a);
  // The same hand pose with another elbow angle (self-motion of the redundant arm).
  plant::InverseKinematics ik(*avatar_);
  Eigen::VectorXd seed = q_a;
  seed[2] += 0.5;
  Eigen::VectorXd q_bx(7);
  ASSERT_TRUE(ik.solve(pose_torso_base_.inverse() * goal, seed, q_bx).converged);
  const Vector7d q_b = q_bx;
  ASSERT_GT((q_b - q_a).norm(), 0.2);

  PredictiveAvatarModelOutput out;
  for (int k = 0; k < 50; ++k)
    model.update(goal, &q_a, j_operator, out);
  EXPECT_LT((out.q_rad - q_a).norm(), 1e-3);
  model.update(goal, &q_b, j_operator, out);
  EXPECT_TRUE(out.seeded_from_measurement);
  EXPECT_LT((out.q_rad - q_b).norm(), 1e-3);
  // Without new joints the model chains its own solution, and stays on that elbow.
  for (int k = 0; k < 50; ++k)
    model.update(goal, nullptr, j_operator, out);
  EXPECT_FALSE(out.seeded_from_measurement);
  EXPECT_LT((out.q_rad - q_b).norm(), 1e-3);
}

// Eq. (8): a model torque that a hand wrench can produce comes back as exactly that wrench.
TEST_F(PredictiveAvatarModelTest, ModelTorqueIsCarriedThroughTheHandFrameWrench) {
  PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome);
  Vector7d q = kHome;
  q[0] = avatar_->upperLimits()[0] - 0.05;  // joint 1 inside its threshold zone
  const Jacobian6x7 j_operator = bodyJacobian(*operator_, kHome);
  PredictiveAvatarModelOutput out;
  for (int k = 0; k < 20; ++k)
    model.update(handInTorso(q), &q, j_operator, out);
  ASSERT_LT(out.tau_model_nm[0], -1.0);
  EXPECT_EQ(out.damping, 0.0);  // far from singular
  const Jacobian6x7 j_avatar = bodyJacobian(*fk_, out.q_rad);
  // Least squares: J_A^T W is the projection of tau_model onto the range of J_A^T.
  const Vector7d residual = out.tau_model_nm - j_avatar.transpose() * out.wrench_in_hand;
  EXPECT_LT((j_avatar * residual).norm(), 1e-9);
  EXPECT_LT((out.tau_la_nm - j_operator.transpose() * out.wrench_in_hand).norm(), 1e-12);
}

// Near a singularity (stretched elbow) the pseudo-inverse is damped: bounded, finite output.
TEST_F(PredictiveAvatarModelTest, StretchedAvatarArmGivesABoundedWrench) {
  PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome);
  Vector7d q = kHome;
  q[3] = avatar_->upperLimits()[3] - 0.01;  // elbow almost straight, deep in its zone
  q[5] = 0.0;
  const Jacobian6x7 j_operator = bodyJacobian(*operator_, kHome);
  PredictiveAvatarModelOutput out;
  for (int k = 0; k < 20; ++k)
    model.update(handInTorso(q), &q, j_operator, out);
  EXPECT_LT(out.min_singular_value, model.params().singular_threshold);
  EXPECT_GT(out.damping, 0.0);
  EXPECT_TRUE(out.tau_la_nm.allFinite());
  EXPECT_LE(out.wrench_in_hand.head<3>().norm(), model.params().max_force_n + 1e-9);
  EXPECT_LE(out.wrench_in_hand.tail<3>().norm(), model.params().max_torque_nm + 1e-9);
}

TEST_F(PredictiveAvatarModelTest, BadParametersAreRefusedByName) {
  PredictiveAvatarModelParams p;
  p.velocity_cutoff_hz = 0.0;
  try {
    PredictiveAvatarModel model(*avatar_, pose_torso_base_, kHome, p);
    FAIL() << "zero cut-off accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("velocity_cutoff_hz"), std::string::npos);
  }
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
