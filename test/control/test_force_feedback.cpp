// ForceFeedback: Eq. (3), (4), the sign convention, the deadband, the bounds and the display
// filter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "avatar_telemanip/control/force_feedback.h"

namespace avatar_telemanip {
namespace control {
namespace {

Jacobian6x7 someJacobian() {
  Jacobian6x7 j;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 7; ++c) {
      j(r, c) = 0.1 * (r + 1) - 0.05 * c + 0.01 * r * c;
    }
  }
  return j;
}

// The sensor wrench displayed as it is (torque in full), without the lower-arm term.
ForceFeedbackParams paramsWithoutDiff() {
  ForceFeedbackParams p;
  p.diff_enabled = false;
  p.torque_scale = 1.0;
  return p;
}

TEST(ForceFeedback, SensorWrenchIsFeltThroughTheOperatorBodyJacobianTranspose) {
  ForceFeedback feedback(paramsWithoutDiff());
  const Jacobian6x7 j = someJacobian();
  Vector6d sensor;
  sensor << 3.0, -2.0, 5.0, 0.2, -0.1, 0.3;
  ForceFeedbackOutput out;
  feedback.update(sensor, Vector6d::Zero(), j, out);
  // The operator's hand is pushed the way the avatar hand is pushed: the same hand-frame wrench.
  EXPECT_LT((out.wrench_in_hand - sensor).norm(), 1e-12);
  EXPECT_LT((out.tau_sensor_nm - j.transpose() * sensor).norm(), 1e-12);
  EXPECT_LT(out.tau_diff_nm.norm(), 1e-12);
  EXPECT_LT((out.tau_f_nm - out.tau_sensor_nm).norm(), 1e-12);
}

TEST(ForceFeedback, GainScalesTheDisplayedWrench) {
  ForceFeedbackParams p = paramsWithoutDiff();
  p.feedback_gain = 0.5;
  ForceFeedback feedback(p);
  Vector6d sensor;
  sensor << 4.0, 0.0, -6.0, 0.0, 0.4, 0.0;
  ForceFeedbackOutput out;
  feedback.update(sensor, Vector6d::Zero(), someJacobian(), out);
  EXPECT_LT((out.wrench_in_hand - 0.5 * sensor).norm(), 1e-12);
  // The observer watches the avatar's force itself, not the gained one.
  EXPECT_LT((out.observed_force_n - sensor.head<3>()).norm(), 1e-12);
}

TEST(ForceFeedback, TorqueScaleReducesTheDisplayedTorqueOnlyAndIsThreeTenthsByDefault) {
  ForceFeedbackParams p;
  p.diff_enabled = false;
  EXPECT_EQ(p.torque_scale, 0.3);
  p.feedback_gain = 2.0;
  ForceFeedback feedback(p);
  const Jacobian6x7 j = someJacobian();
  Vector6d sensor;
  sensor << 3.0, -2.0, 5.0, 0.2, -0.1, 0.3;
  ForceFeedbackOutput out;
  feedback.update(sensor, Vector6d::Zero(), j, out);
  Vector6d expected = 2.0 * sensor;
  expected.tail<3>() *= 0.3;
  EXPECT_LT((out.wrench_in_hand - expected).norm(), 1e-12);
  EXPECT_LT((out.tau_sensor_nm - j.transpose() * expected).norm(), 1e-12);
  // The observer watches the force, which the scale leaves alone.
  EXPECT_LT((out.observed_force_n - sensor.head<3>()).norm(), 1e-12);
  p.torque_scale = 0.0;
  feedback.setParams(p);
  feedback.update(sensor, Vector6d::Zero(), j, out);
  EXPECT_EQ(out.wrench_in_hand.tail<3>().norm(), 0.0);
  EXPECT_LT((out.wrench_in_hand.head<3>() - 2.0 * sensor.head<3>()).norm(), 1e-12);
}

TEST(ForceFeedback, LowerArmContactSeenOnlyByTheArmEstimateIsFeltAsForceWithoutTorque) {
  ForceFeedbackParams p;
  p.diff_deadband_n = 1.0;
  p.diff_cutoff_hz = 5.0;
  ForceFeedback feedback(p);
  const Jacobian6x7 j = someJacobian();
  ForceFeedbackOutput out;
  feedback.reset(Vector6d::Zero(), Vector6d::Zero());
  // The lower arm rests on a table: the arm's estimate sees 8 N up (hand frame z), with a
  // torque; the wrist sensor sees nothing.
  Vector6d panda;
  panda << 0.0, 0.0, 8.0, 0.5, 0.5, 0.5;
  feedback.update(Vector6d::Zero(), panda, j, out);
  const double first = out.f_diff_n.z();
  EXPECT_LT(first, 1.0);  // low-pass: no step
  for (int i = 0; i < 2000; ++i)
    feedback.update(Vector6d::Zero(), panda, j, out);
  EXPECT_NEAR(out.f_diff_n.z(), 8.0 - 1.0, 1e-6);  // Eq. (3), magnitude less the deadband
  EXPECT_NEAR(out.f_diff_n.head<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(out.wrench_in_hand.tail<3>().norm(), 0.0, 1e-12);  // forces only
  Vector6d expected_wrench = Vector6d::Zero();
  expected_wrench.z() = 7.0;
  EXPECT_LT((out.tau_diff_nm - j.transpose() * expected_wrench).norm(), 1e-6);
  EXPECT_LT((out.tau_f_nm - out.tau_sensor_nm - out.tau_diff_nm).norm(), 1e-12);  // Eq. (4)
}

TEST(ForceFeedback, ContactSeenByBothSourcesIsNotCountedTwice) {
  ForceFeedback feedback;
  const Jacobian6x7 j = someJacobian();
  Vector6d wrench;
  wrench << 2.0, -5.0, 9.0, 0.1, 0.2, 0.0;
  ForceFeedbackOutput out;
  for (int i = 0; i < 3000; ++i)
    feedback.update(wrench, wrench, j, out);
  EXPECT_LT(out.f_diff_n.norm(), 1e-9);
  Vector6d displayed = wrench;  // the sensor's wrench alone, its torque scaled
  displayed.tail<3>() *= feedback.params().torque_scale;
  EXPECT_LT((out.tau_f_nm - j.transpose() * displayed).norm(), 1e-9);
}

TEST(ForceFeedback, SmallArmEstimateErrorsStayBelowTheDeadband) {
  ForceFeedback feedback;  // deadband 1 N
  Vector6d panda = Vector6d::Zero();
  panda.head<3>() << 0.5, -0.4, 0.6;  // 0.88 N of model error
  ForceFeedbackOutput out;
  for (int i = 0; i < 3000; ++i)
    feedback.update(Vector6d::Zero(), panda, someJacobian(), out);
  EXPECT_EQ(out.f_diff_n.norm(), 0.0);
  EXPECT_EQ(out.tau_f_nm.norm(), 0.0);
}

TEST(ForceFeedback, DisplayedForceAndTorqueAreBounded) {
  ForceFeedbackParams p = paramsWithoutDiff();
  p.max_force_n = 20.0;
  p.max_torque_nm = 2.0;
  ForceFeedback feedback(p);
  Vector6d sensor;
  sensor << 30.0, 40.0, 0.0, 0.0, 0.0, 5.0;  // 50 N, 5 Nm
  ForceFeedbackOutput out;
  feedback.update(sensor, Vector6d::Zero(), someJacobian(), out);
  EXPECT_NEAR(out.wrench_in_hand.head<3>().norm(), 20.0, 1e-12);
  EXPECT_NEAR(out.wrench_in_hand.x() / out.wrench_in_hand.y(), 0.75, 1e-12);  // direction kept
  EXPECT_NEAR(out.wrench_in_hand.tail<3>().norm(), 2.0, 1e-12);
}

TEST(ForceFeedback, DisplayedSensorWrenchIsLowPassedAtItsCutOffAndTheObserverSeesItRaw) {
  ForceFeedbackParams p = paramsWithoutDiff();
  EXPECT_EQ(p.sensor_cutoff_hz, 10.0);  // the station's default
  ForceFeedback feedback(p);
  feedback.reset(Vector6d::Zero(), Vector6d::Zero());
  Vector6d step = Vector6d::Zero();
  step << 10.0, 0.0, 0.0, 0.0, 1.0, 0.0;
  ForceFeedbackOutput out;
  // A step: 63.2 % of it after the time constant 1 / (2 pi 10 Hz) = 15.9 ms; the observer's force
  // is the step at once.
  const int tau_ticks = static_cast<int>(std::lround(1.0 / (2.0 * M_PI * 10.0) / p.period_s));
  for (int k = 0; k < tau_ticks; ++k)
    feedback.update(step, Vector6d::Zero(), someJacobian(), out);
  EXPECT_NEAR(out.wrench_in_hand[0] / step[0], 0.632, 0.02);
  EXPECT_NEAR(out.wrench_in_hand[4] / step[4], 0.632, 0.02);
  EXPECT_LT((out.observed_force_n - step.head<3>()).norm(), 1e-12);
  // A 17.6 Hz swing (the hand loop's ring, bin 9) is displayed at 1 / sqrt(1 + (17.6 / 10)^2).
  ForceFeedback swing(p);
  double peak = 0.0;
  for (int k = 0; k < 2000; ++k) {
    Vector6d w = Vector6d::Zero();
    w[2] = std::sin(2.0 * M_PI * 17.6 * k * p.period_s);
    swing.update(w, Vector6d::Zero(), someJacobian(), out);
    if (k > 1000)
      peak = std::max(peak, std::abs(out.wrench_in_hand[2]));
  }
  EXPECT_NEAR(peak, 1.0 / std::sqrt(1.0 + (17.6 / 10.0) * (17.6 / 10.0)), 0.02);
  // Without the filter (0) the step is displayed at once.
  p.sensor_cutoff_hz = 0.0;
  ForceFeedback unfiltered(p);
  unfiltered.reset(Vector6d::Zero(), Vector6d::Zero());
  unfiltered.update(step, Vector6d::Zero(), someJacobian(), out);
  EXPECT_LT((out.wrench_in_hand - step).norm(), 1e-12);
}

TEST(ForceFeedback, ParametersOutOfRangeAreRefusedByName) {
  ForceFeedbackParams p;
  p.feedback_gain = -1.0;
  try {
    ForceFeedback feedback(p);
    FAIL() << "negative gain accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("feedback_gain"), std::string::npos);
  }
  p = ForceFeedbackParams();
  p.diff_cutoff_hz = 600.0;
  EXPECT_THROW(ForceFeedback{p}, std::invalid_argument);
  for (double bad : {-1.0, 500.0, std::numeric_limits<double>::infinity()}) {
    p = ForceFeedbackParams();
    p.sensor_cutoff_hz = bad;
    try {
      ForceFeedback feedback(p);
      FAIL() << "sensor_cutoff_hz " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("sensor_cutoff_hz"), std::string::npos);
    }
  }
  for (double bad : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    p = ForceFeedbackParams();
    p.torque_scale = bad;
    try {
      ForceFeedback feedback(p);
      FAIL() << "torque_scale " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("torque_scale"), std::string::npos);
    }
  }
  ForceFeedback feedback;
  p = ForceFeedbackParams();
  p.max_force_n = 0.0;
  EXPECT_THROW(feedback.setParams(p), std::invalid_argument);
  EXPECT_EQ(feedback.params().max_force_n, ForceFeedbackParams().max_force_n);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
