// The operator arm controller (Eq. (1)-(8)) in the whole system (system::TeleopSystem): closed-loop
// acceptance figures of the operator arm that fail when a part breaks:
//  - lower-arm contact (Fig. 4): the avatar's lower arm resting on the table is felt by the
//    operator through f_diff (Eq. (3)) although the wrist sensor reads almost nothing; with the
//    f_diff term switched off nothing is felt; the display is stable: the forearm rests on the
//    table without a safety stop (with f_diff's filters at 5 Hz the contact chattered at 17 Hz,
//    and the avatar's Cartesian reflex stopped the arm);
//  - the predictive avatar model (Fig. 8): with 200 ms added between the stations the predicted
//    avatar joints lead the measured ones (both as the operator sees them) by about the delay;
//  - predictive avatar limit avoidance (Eq. (8)) while waving: the avatar's limits are felt
//    before the avatar reaches them (on versus off; the velocity reflexes are reported).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/teleop_system.h"
#include "teleop_test_support.h"

namespace avatar_telemanip {
namespace system {
namespace {

using test::baseConfig;
using test::kSource;
using test::kUrdf;
using test::scenario;

std::int64_t ticksFor(double time_s) {
  return static_cast<std::int64_t>(std::lround(time_s / kControlPeriodS));
}

// --------------------------------------------------------------------------- lower-arm contact

/// Means over the ticks of the resting phase in which the avatar's lower arm touches the table
/// and its hand does not.
struct LowerArmRest {
  int contact_ticks = 0;
  Eigen::Vector3d contact_in_hand_n = Eigen::Vector3d::Zero();   // ground truth, avatar hand axes
  Eigen::Vector3d sensor_in_hand_n = Eigen::Vector3d::Zero();    // avatar wrist F/T (corrected)
  Eigen::Vector3d estimate_in_hand_n = Eigen::Vector3d::Zero();  // avatar arm's estimate
  Eigen::Vector3d f_diff_n = Eigen::Vector3d::Zero();            // operator telemetry, Eq. (3)
  double f_diff_max_n = 0.0;
  double tau_diff_mean_nm = 0.0;  // |tau_diff| (operator joints)
  double tau_diff_max_nm = 0.0;
  double tau_f_mean_nm = 0.0;  // |tau_f| as applied (beta, fade)
  double hand_contact_max_n = 0.0;
  double lower_arm_contact_max_n = 0.0;         // over the whole scenario (any contact)
  double lower_arm_contact_rms_change_n = 0.0;  // rms change per 10 ms while resting (chatter)
  double operator_wrench_mean_n = 0.0;          // |force| the human applies to the operator hand
  std::uint64_t avatar_stops = 0;               // safety stops of the avatar arm over the run
};

constexpr double kRestLeadInS = 3.5;  // tare 0.2 s + avatar fade-in 3 s + margin

LowerArmRest restLowerArm(bool diff_enabled, double end_scenario_s) {
  const plant::Scenario motion = scenario("lower_arm_rest");
  TeleopSystemConfig c = baseConfig();
  c.operator_arm.force_feedback.diff_enabled = diff_enabled;
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kRestLeadInS);
  const Side side = Side::kRight;
  LowerArmRest r;
  const std::int64_t end = ticksFor(kRestLeadInS + end_scenario_s);
  double change_sq = 0.0, last_contact_n = 0.0;
  int changes = 0;
  for (std::int64_t k = 0; k < end; ++k) {
    s.step();
    const double t = s.timeS() - kRestLeadInS;
    const plant::StationSimulator& avatar = s.avatarStation();
    const Eigen::Vector3d arm_world = avatar.armLinkContactForceInWorld(side);
    const Eigen::Vector3d hand_world = avatar.handContactForceInWorld(side);
    if (t >= 0.0) {
      r.lower_arm_contact_max_n = std::max(r.lower_arm_contact_max_n, arm_world.norm());
      if (k % 10 == 0) {
        if (t >= 5.0 && t < 9.0) {  // the scenario holds the hand still, the forearm resting
          change_sq += (arm_world.norm() - last_contact_n) * (arm_world.norm() - last_contact_n);
          ++changes;
        }
        last_contact_n = arm_world.norm();
      }
    }
    const Eigen::Matrix3d r_world_hand =
        (avatar.poseWorldBase(side) * avatar.poseBaseHand(side)).linear();
    const control::AvatarArmFeedback& fb = s.avatarArm(side).feedback();
    const control::OperatorArmTelemetry& tm = s.operatorArm(side).output().telemetry;
    if (t < 0.0 || arm_world.norm() < 5.0 || hand_world.norm() > 0.5)
      continue;
    ++r.contact_ticks;
    r.contact_in_hand_n += r_world_hand.transpose() * arm_world;
    r.sensor_in_hand_n += fb.sensor_wrench_in_hand.head<3>();
    r.estimate_in_hand_n += fb.external_wrench_in_hand.head<3>();
    r.f_diff_n += tm.f_diff_n;
    r.f_diff_max_n = std::max(r.f_diff_max_n, tm.f_diff_n.norm());
    r.tau_diff_mean_nm += tm.tau_diff_nm.norm();
    r.tau_diff_max_nm = std::max(r.tau_diff_max_nm, tm.tau_diff_nm.norm());
    r.tau_f_mean_nm += tm.tau_f_nm.norm();
    r.hand_contact_max_n = std::max(r.hand_contact_max_n, hand_world.norm());
    r.operator_wrench_mean_n += s.record(side).operator_wrench_in_hand.head<3>().norm();
  }
  r.avatar_stops = s.avatarArm(side).feedback().safety_stops.total();
  if (changes > 0)
    r.lower_arm_contact_rms_change_n = std::sqrt(change_sq / changes);
  if (r.contact_ticks > 0) {
    const double n = r.contact_ticks;
    r.contact_in_hand_n /= n;
    r.sensor_in_hand_n /= n;
    r.estimate_in_hand_n /= n;
    r.f_diff_n /= n;
    r.tau_diff_mean_nm /= n;
    r.tau_f_mean_nm /= n;
    r.operator_wrench_mean_n /= n;
  }
  return r;
}

double cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double d = a.norm() * b.norm();
  return d > 0.0 ? a.dot(b) / d : 0.0;
}

TEST(TeleopOperator, LowerArmOnTheTableIsFeltThroughFDiffAndNotWithoutIt) {
  const double end_s = 10.0;  // the scenario rests the lower arm from about 1.5 s to 10 s
  const LowerArmRest on = restLowerArm(true, end_s);
  const LowerArmRest off = restLowerArm(false, end_s);
  for (const LowerArmRest* r : {&on, &off}) {
    std::cout << "FIGURE: lower arm on the table, f_diff " << (r == &on ? "on" : "off") << ": "
              << r->contact_ticks << " ticks of lower-arm contact (hand untouched, max "
              << r->hand_contact_max_n << " N); means: contact force "
              << r->contact_in_hand_n.norm() << " N (avatar hand axes "
              << r->contact_in_hand_n.transpose() << "), wrist sensor "
              << r->sensor_in_hand_n.norm() << " N, arm estimate " << r->estimate_in_hand_n.norm()
              << " N; operator f_diff " << r->f_diff_n.transpose() << " N (|.| "
              << r->f_diff_n.norm() << ", max " << r->f_diff_max_n << "), cos(f_diff, contact) "
              << cosine(r->f_diff_n, r->contact_in_hand_n) << "; |tau_diff| " << r->tau_diff_mean_nm
              << " Nm (max " << r->tau_diff_max_nm << "), |tau_f| applied " << r->tau_f_mean_nm
              << " Nm; force the human holds the operator hand with " << r->operator_wrench_mean_n
              << " N; lower-arm contact max " << r->lower_arm_contact_max_n
              << " N, rms change per 10 ms while resting " << r->lower_arm_contact_rms_change_n
              << " N; avatar safety stops " << r->avatar_stops << std::endl;
  }
  // The scene: the lower arm rests on the table, the wrist sensor sees (almost) nothing.
  for (const LowerArmRest* r : {&on, &off}) {
    ASSERT_GT(r->contact_ticks, 1500);
    EXPECT_GT(r->contact_in_hand_n.norm(), 5.0);
    EXPECT_LT(r->sensor_in_hand_n.norm(), 1.0);
    EXPECT_EQ(r->hand_contact_max_n, 0.0);
  }
  // f_diff on: the operator gets the contact force, in its direction, through tau_diff.
  EXPECT_GT(on.f_diff_n.norm(), 0.5 * on.contact_in_hand_n.norm());
  EXPECT_LT(on.f_diff_n.norm(), 1.2 * on.contact_in_hand_n.norm());
  EXPECT_GT(cosine(on.f_diff_n, on.contact_in_hand_n), 0.9);
  EXPECT_GT(on.tau_diff_mean_nm, 2.0);
  EXPECT_GT(on.tau_f_mean_nm, 0.8 * on.tau_diff_mean_nm);  // beta and the fade let it through
  // The display is stable: the forearm rests, it does not bounce on the table, and feeling it
  // the operator does not press it into the table hard enough for the avatar's 20 N Cartesian
  // reflex (with f_diff's filters at 5 Hz: 29 N and 2 stops here; without f_diff: 28 N, 3).
  EXPECT_LT(on.lower_arm_contact_max_n, 25.0);
  EXPECT_LT(on.lower_arm_contact_rms_change_n, 1.0);
  EXPECT_EQ(on.avatar_stops, 0u);
  // ...and the human has to hold the operator's hand against it.
  EXPECT_GT(on.operator_wrench_mean_n, 1.0);
  EXPECT_GT(on.operator_wrench_mean_n, 5.0 * off.operator_wrench_mean_n);
  // f_diff off (the control): the same contact is not displayed at all.
  EXPECT_EQ(off.f_diff_max_n, 0.0);
  EXPECT_EQ(off.tau_diff_max_nm, 0.0);
  EXPECT_LT(off.tau_f_mean_nm, 0.2);
}

// --------------------------------------------------------------------------- predictive model

/// Over the free-motion scenario with a one-way delay of delay_ticks each way: the time shift
/// that best aligns the predicted avatar joints with the measured ones.
struct PredictionLead {
  int lead_received_ms = -1;  // measured joints as the operator receives them (Fig. 8)
  int lead_avatar_ms = -1;    // the avatar's own joints (ground truth)
  double rms_received_rad = 0.0;
  double rms_avatar_rad = 0.0;
  double joint_range_rad = 0.0;  // largest range of one predicted joint over the run
  std::uint64_t avatar_stops = 0;
  int ticks_not_following = 0;
};

PredictionLead leadOverFreeMotion(int delay_ticks, double duration_s) {
  const plant::Scenario motion = scenario("free_motion");
  TeleopSystemConfig c = baseConfig();
  c.delay_operator_to_avatar_ticks = delay_ticks;
  c.delay_avatar_to_operator_ticks = delay_ticks;
  const double lead_in_s = 4.0;  // tare 0.2 s + avatar fade-in 3 s + the delay, and margin
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, lead_in_s);
  const Side side = Side::kRight;
  const std::int64_t ticks = ticksFor(duration_s);
  std::vector<Vector7d> predicted, received, avatar;
  predicted.reserve(static_cast<std::size_t>(ticks));
  received.reserve(static_cast<std::size_t>(ticks));
  avatar.reserve(static_cast<std::size_t>(ticks));
  PredictionLead r;
  // Start 0.5 s before the scenario: the arm rests there, so the shift window sees no gap.
  const std::int64_t start = ticksFor(lead_in_s - 0.5);
  for (std::int64_t k = 0; k < start + ticks; ++k) {
    s.step();
    if (k < start)
      continue;
    if (s.avatarArm(side).state() != control::AvatarArmState::kFollowing)
      ++r.ticks_not_following;
    const control::OperatorArmTelemetry& tm = s.operatorArm(side).output().telemetry;
    predicted.push_back(tm.q_avatar_predicted_rad);
    received.push_back(tm.q_avatar_measured_rad);
    avatar.push_back(s.avatarStation().armState(side).q);
  }
  r.avatar_stops = s.avatarArm(side).feedback().safety_stops.total();
  Vector7d lo = predicted.front(), hi = predicted.front();
  for (const Vector7d& q : predicted) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  r.joint_range_rad = (hi - lo).maxCoeff();
  // argmin over shift of the mean |predicted(t - shift) - measured(t)|^2 over all joints, the
  // same ticks for every shift.
  constexpr int kMaxShiftTicks = 500;
  auto bestShift = [&](const std::vector<Vector7d>& measured, double* rms_rad) {
    double best = std::numeric_limits<double>::infinity();
    int best_shift = -1;
    for (int shift = 0; shift <= kMaxShiftTicks; ++shift) {
      double sum = 0.0;
      for (std::size_t i = kMaxShiftTicks; i < measured.size(); ++i)
        sum += (predicted[i - static_cast<std::size_t>(shift)] - measured[i]).squaredNorm();
      sum /= static_cast<double>(measured.size() - kMaxShiftTicks);
      if (sum < best) {
        best = sum;
        best_shift = shift;
      }
    }
    *rms_rad = std::sqrt(best / kArmDof);
    return static_cast<int>(std::lround(best_shift * kControlPeriodS * 1e3));
  };
  r.lead_received_ms = bestShift(received, &r.rms_received_rad);
  r.lead_avatar_ms = bestShift(avatar, &r.rms_avatar_rad);
  return r;
}

TEST(TeleopOperator, PredictionLeadsTheMeasuredAvatarJointsByTheAdded200ms) {
  // 200 ms added between the stations: 100 ms each way. The reference run (1 ms each way)
  // measures what the motion execution alone adds (the avatar's impedance lag).
  const double duration_s = 6.0;
  const PredictionLead base = leadOverFreeMotion(1, duration_s);
  const PredictionLead delayed = leadOverFreeMotion(100, duration_s);
  for (const PredictionLead* r : {&base, &delayed}) {
    std::cout << "FIGURE: free motion, " << (r == &base ? 1 : 100)
              << " ms each way: the predicted avatar joints lead the measured ones received at "
                 "the operator by "
              << r->lead_received_ms << " ms (rms " << r->rms_received_rad
              << " rad aligned), the avatar's own joints by " << r->lead_avatar_ms << " ms (rms "
              << r->rms_avatar_rad << " rad); predicted joint range " << r->joint_range_rad
              << " rad; avatar stops " << r->avatar_stops << ", ticks not following "
              << r->ticks_not_following << std::endl;
  }
  const int added_ms = delayed.lead_received_ms - base.lead_received_ms;
  std::cout << "FIGURE: prediction lead added by 200 ms between the stations: " << added_ms
            << " ms (received joints), " << delayed.lead_avatar_ms - base.lead_avatar_ms
            << " ms (avatar joints, 100 ms one way)" << std::endl;
  for (const PredictionLead* r : {&base, &delayed}) {
    EXPECT_GT(r->joint_range_rad, 0.3);  // the motion is large enough to align
    EXPECT_EQ(r->avatar_stops, 0u);
    EXPECT_EQ(r->ticks_not_following, 0);
    // Aligned, the prediction is the avatar's motion, not only as late: a prediction on the other
    // elbow branch, or one that lags right but swings less, leaves tenths of a radian here
    // (measured: 0.005 rad at 1 ms each way, 0.014 rad at 100 ms, over a range of 0.68 rad).
    EXPECT_LT(r->rms_received_rad, 0.03);
    EXPECT_LT(r->rms_avatar_rad, 0.03);
  }
  EXPECT_NEAR(added_ms, 200.0, 0.2 * 200.0);
  EXPECT_NEAR(delayed.lead_avatar_ms - base.lead_avatar_ms, 100.0, 0.2 * 100.0);
  EXPECT_GE(delayed.lead_received_ms, 200);  // the whole round trip is compensated
}

// --------------------------------------------------------------------------- avatar limits

/// The waving scenario (raise the hand, wave at 1.5 Hz) up to the end of the waving, with a delay
/// of delay_ticks each way: the avatar robot's reflexes and the predicted avatar limits.
struct WavingRun {
  int velocity_reflexes = 0;  // the avatar robot entering a reflex for a joint velocity
  int position_reflexes = 0;  // ... for a joint position
  int other_reflexes = 0;
  double braked_s = 0.0;                  // time the avatar robot spent in a reflex stop [s]
  double first_velocity_reflex_s = -1.0;  // scenario time [s], -1: none
  double first_position_reflex_s = -1.0;
  int velocity_reflex_joint = -1;
  int position_reflex_joint = -1;
  double min_alpha_avatar = 1.0;  // Eq. (7) on the predicted avatar joints
  double max_tau_la_nm = 0.0;
};

WavingRun wave(bool avatar_limit_avoidance, int delay_ticks) {
  const plant::Scenario motion = scenario("waving");
  TeleopSystemConfig c = baseConfig();
  c.delay_operator_to_avatar_ticks = delay_ticks;
  c.delay_avatar_to_operator_ticks = delay_ticks;
  c.operator_arm.avatar_limit_avoidance_enabled = avatar_limit_avoidance;
  const double lead_in_s = 3.5;
  const double waving_ends_s = 6.6;  // the last swing of the scenario
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, lead_in_s);
  WavingRun r;
  const Side side = Side::kRight;
  plant::ArmMode last_mode = plant::ArmMode::kIdle;
  const std::int64_t end = ticksFor(lead_in_s + waving_ends_s);
  for (std::int64_t k = 0; k < end; ++k) {
    s.step();
    const plant::ArmState& a = s.avatarStation().armState(side);
    if (a.mode == plant::ArmMode::kReflex && last_mode != plant::ArmMode::kReflex) {
      const double t = s.timeS() - lead_in_s;
      if (a.reflex_reason == plant::ReflexReason::kJointVelocity) {
        if (r.velocity_reflexes++ == 0) {
          r.first_velocity_reflex_s = t;
          r.velocity_reflex_joint = a.reflex_joint;
        }
      } else if (a.reflex_reason == plant::ReflexReason::kJointPosition) {
        if (r.position_reflexes++ == 0) {
          r.first_position_reflex_s = t;
          r.position_reflex_joint = a.reflex_joint;
        }
      } else {
        ++r.other_reflexes;
      }
    }
    if (a.mode == plant::ArmMode::kReflex)
      r.braked_s += kControlPeriodS;
    last_mode = a.mode;
    const control::OperatorArmTelemetry& tm = s.operatorArm(side).output().telemetry;
    r.min_alpha_avatar = std::min(r.min_alpha_avatar, tm.alpha_avatar.minCoeff());
    r.max_tau_la_nm = std::max(r.max_tau_la_nm, tm.tau_la_nm.norm());
  }
  return r;
}

// Waving (config/scenarios/waving.yaml) swings the raised hand faster than the avatar's joints
// can follow at its reversals. With the prediction the operator feels the avatar's velocity
// limits (tau_la, and alpha_avatar fading the weightless-motion assistance) before the avatar
// reaches them, and the avatar trips fewer joint-velocity reflexes than without it. Measured:
// 1 ms each way, on 1 (joint 1, at the first swings), off 2; 100 ms each way, on 1, off 2.
class WavingPrediction : public ::testing::TestWithParam<int> {};

TEST_P(WavingPrediction, FewerAvatarVelocityReflexesWithThePredictionThanWithout) {
  const int delay_ticks = GetParam();  // one way
  const WavingRun on = wave(true, delay_ticks);
  const WavingRun off = wave(false, delay_ticks);
  for (const WavingRun* r : {&on, &off})
    std::cout << "FIGURE: waving, " << delay_ticks << " ms each way, avatar limit avoidance "
              << (r == &on ? "on" : "off") << ": " << r->velocity_reflexes
              << " avatar joint-velocity reflexes (first at " << r->first_velocity_reflex_s
              << " s, joint index " << r->velocity_reflex_joint << "), " << r->position_reflexes
              << " joint-position reflexes (first at " << r->first_position_reflex_s
              << " s, joint index " << r->position_reflex_joint << "), " << r->other_reflexes
              << " other; braked " << r->braked_s << " s; min alpha_avatar " << r->min_alpha_avatar
              << ", max |tau_la| " << r->max_tau_la_nm << " Nm" << std::endl;
  EXPECT_GE(off.velocity_reflexes, 1);  // the scenario does demand more than the avatar can do
  EXPECT_LT(on.velocity_reflexes, off.velocity_reflexes);
  EXPECT_EQ(on.position_reflexes, 0);
  EXPECT_EQ(on.other_reflexes, 0);
  // The limits were felt: Eq. (7) on the predicted joints went to 0, tau_la pushed.
  EXPECT_LT(on.min_alpha_avatar, 0.5);
  EXPECT_GT(on.max_tau_la_nm, 1.0);
  EXPECT_EQ(off.max_tau_la_nm, 0.0);
}

INSTANTIATE_TEST_SUITE_P(OneWayDelayTicks, WavingPrediction, ::testing::Values(1, 100));

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
