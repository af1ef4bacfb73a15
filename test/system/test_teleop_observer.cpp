// The oscillation observer closing the teleoperation loop (Fig. 10), in the synchronized whole
// system with the simulated human: config/scenarios/handshake.yaml, whose grip of the partner's
// hand rings through the force feedback at about 17.6 Hz in this simulation (the paper's
// hardware rang at about 5.7 Hz, bin 3): the observer watches bin 9 (17.6 Hz at N = 512, 1 kHz),
// the bin being the parameter the paper's system was tuned with.
//  - Observer off (its clamps at the top of their range, as a person switches it off): the bin
//    amplitude rises above the upper clamp after the grip closes and is still above it 2 s after
//    the first contact, while the grip chatters.
//  - Observer on: beta falls to at most 0.2 and the amplitude falls at least 10x from its peak
//    within 2 s of the first contact, to a fifth of the observer-off run's at the same moment;
//    the grip keeps holding the partner's hand meanwhile (the fall is the loop calming down, not
//    the hand letting go).
//  - With the force feedback off the grip does not ring at that frequency: the ring is the loop's.
// Tuned to ring (the "tuned so that it oscillates"): in this grip the avatar's shoulder
// (joint 2) is 8.6 deg from its limit, where the predicted avatar's alpha
// (avatar_alpha_scales_command) takes up to a quarter of the operator's assistance, and the loop
// then rings at 410-480 at bin 9, below the observer's upper clamp. These runs leave the
// assistance whole (it rings at 650-700), the loop the observer is there for.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "teleop_test_support.h"

namespace avatar_telemanip {
namespace system {
namespace {

using test::baseConfig;
using test::scenario;

constexpr double kLeadInS = 4.0;     // as teleop_sim: tare, then the 3 s fade-in
constexpr int kBin = 9;              // 17.6 Hz
constexpr double kContactN = 5.0;    // the grip closed on the partner's hand
constexpr double kWithinS = 2.0;     // the "within 2 s of contact"
constexpr double kEndWindowS = 0.1;  // the amplitude at the end: its largest value in the last
                                     // 0.1 s before kWithinS

enum class Mode { kObserverOff, kObserverOn, kNoForceFeedback };

struct GripRun {
  double first_contact_s = -1.0;   // system time of the first tick with contact > kContactN
  double peak_amplitude = 0.0;     // within kWithinS of the first contact
  double end_amplitude = 0.0;      // its largest value in the last kEndWindowS before kWithinS
  double min_beta = 1.0;           // within kWithinS of the first contact
  double end_min_contact_n = 1e9;  // the hand's contact in the last 0.5 s before kWithinS
};

GripRun run(Mode mode) {
  TeleopSystemConfig c = baseConfig();
  c.operator_arm.observer.bin = kBin;
  c.operator_arm.avatar_alpha_scales_command = false;
  if (mode == Mode::kObserverOff) {
    c.operator_arm.observer.amplitude_max = 1e6;
    c.operator_arm.observer.amplitude_min = 1e6 - 1.0;
  }
  const plant::Scenario motion = scenario("handshake");
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kLeadInS);
  if (mode == Mode::kNoForceFeedback) {
    s.operatorArm(Side::kRight).setForceFeedbackEnabled(false);
  }
  GripRun r;
  const auto ticks = static_cast<std::int64_t>((kLeadInS + motion.durationS()) / kControlPeriodS);
  for (std::int64_t k = 0; k < ticks; ++k) {
    s.step();
    const double t = s.timeS();
    const double contact_n = s.avatarStation().handContactForceInWorld(Side::kRight).norm();
    const control::OperatorArmTelemetry& tm = s.operatorArm(Side::kRight).output().telemetry;
    if (r.first_contact_s < 0.0) {
      if (contact_n > kContactN)
        r.first_contact_s = t;
      continue;
    }
    const double since_s = t - r.first_contact_s;
    if (since_s > kWithinS)
      break;
    r.peak_amplitude = std::max(r.peak_amplitude, tm.amplitude_norm);
    r.min_beta = std::min(r.min_beta, tm.beta);
    if (since_s > kWithinS - kEndWindowS)
      r.end_amplitude = std::max(r.end_amplitude, tm.amplitude_norm);
    if (since_s > kWithinS - 0.5)
      r.end_min_contact_n = std::min(r.end_min_contact_n, contact_n);
  }
  return r;
}

void print(const char* name, const GripRun& r) {
  std::cout << "FIGURE: handshake grip, observer at bin " << kBin << ", " << name
            << ": first contact at " << r.first_contact_s - kLeadInS
            << " s of the scenario; within " << kWithinS << " s: peak amplitude "
            << r.peak_amplitude << ", at the end " << r.end_amplitude << " (fall "
            << r.peak_amplitude / std::max(r.end_amplitude, 1e-9) << "x), min beta " << r.min_beta
            << ", the hand's contact in the last 0.5 s at least " << r.end_min_contact_n << " N"
            << std::endl;
}

TEST(TeleopObserver, TheObserverStopsTheGripsLoopOscillationWithinTwoSecondsOfContact) {
  const GripRun off = run(Mode::kObserverOff);
  const GripRun on = run(Mode::kObserverOn);
  const GripRun open = run(Mode::kNoForceFeedback);
  print("observer off", off);
  print("observer on", on);
  print("force feedback off", open);
  ASSERT_GT(off.first_contact_s, kLeadInS);
  ASSERT_GT(on.first_contact_s, kLeadInS);
  // Off: the loop rings above the observer's upper clamp (500) and keeps ringing.
  EXPECT_GT(off.peak_amplitude, 500.0);
  EXPECT_GT(off.end_amplitude, 300.0);
  EXPECT_EQ(off.min_beta, 1.0);
  // On: beta down to 0.2 or less, the amplitude down 10x from its peak within 2 s of contact,
  // and a fifth of the observer-off run's at the same moment.
  EXPECT_LE(on.min_beta, 0.2);
  EXPECT_GT(on.peak_amplitude, 500.0);
  EXPECT_LE(on.end_amplitude, on.peak_amplitude / 10.0);
  EXPECT_LE(on.end_amplitude, off.end_amplitude / 5.0);
  // The grip holds meanwhile (no chatter down to an open hand).
  EXPECT_GT(on.end_min_contact_n, kContactN);
  // Without the force feedback the grip does not ring at that frequency.
  EXPECT_LT(open.peak_amplitude, 163.0);
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
