// The oscillation observer closing the teleoperation loop (Fig. 10), in the synchronized whole
// system with the simulated human. What the avatar hand holds swings with it, and its inertia,
// fed back, closes a loop through the operator's light, weightless-moving wrist that rings at
// about 17.6 Hz in this simulation (the paper's hardware rang at about 5.7 Hz, bin 3): the
// observer watches bin 9 (17.6 Hz at N = 512, 1 kHz), the bin being the parameter the paper's
// system was tuned with. The station's default low-pass of the displayed sensor wrench (10 Hz,
// ForceFeedbackParams::sensor_cutoff_hz) keeps that loop from ringing; these runs are tuned to
// ring (the "tuned so that it oscillates") with a wider one, or none.
//  - The vase (config/scenarios/vase_place_harsh.yaml, the display filter at 20 Hz): lifting the
//    1 kg vase rings. Observer off (its clamps at the top of their range, as a person switches it
//    off): the amplitude rises above the upper clamp and is still above it 2 s after the grasp
//    (in tools/teleop_sim, with the predicted avatar's alpha on tau_cmd, the swinging wrists then
//    throw the avatar's wrist into its joint-velocity reflex). Observer on: beta falls to at most
//    0.2, the amplitude falls at least 10x from its peak within 2 s of the grasp, to a fifth of
//    the observer-off run's, no avatar stop meanwhile, and the hand still holds the vase. With
//    the force feedback off it does not ring at that frequency: the ring is the loop's.
//  - The handshake (config/scenarios/handshake.yaml, the display unfiltered): the grip of the
//    partner's hand rings. Observer off: above the upper clamp and still above 300 two seconds
//    after the first contact, while the grip chatters. Observer on: beta at most 0.2, the
//    amplitude down at least 10x from its peak within 2 s of the first contact, to a fifth of the
//    observer-off run's, the grip holding meanwhile (the fall is the loop calming down, not the
//    hand letting go). In this grip the avatar's shoulder (joint 2) is 8.6 deg from its limit,
//    where the predicted avatar's alpha (avatar_alpha_scales_command) takes up to a quarter of
//    the operator's assistance and the ring stays at 410-480, below the upper clamp: these runs
//    leave the assistance whole (it rings at 650-700), the loop the observer is there for.
//  - The paper's preset at the paper's bin (config/scenarios/press_down_hold.yaml, a firm hand of
//    600 N/m): the palm pressing on a fixed object, the contact loop rings at 2.5-3.5 Hz, not
//    near bin 3 (5.86 Hz); the observer at the paper's settings sees that ring's leakage into
//    its bin, and beta falls, but not to 0.2 (doc/deviations.md, the observer's frequency).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "teleop_test_support.h"

namespace avatar_telemanip {
namespace system {
namespace {

using test::baseConfig;
using test::scenario;

constexpr double kLeadInS = 4.0;     // as teleop_sim: tare, then the 3 s fade-in
constexpr int kBin = 9;              // 17.6 Hz
constexpr double kContactN = 5.0;    // the grip closed on the partner's hand, or on the vase
constexpr double kWithinS = 2.0;     // the "within 2 s of contact"
constexpr double kEndWindowS = 0.1;  // the amplitude at the end: its largest value in the last
                                     // 0.1 s before kWithinS

enum class Mode { kObserverOff, kObserverOn, kNoForceFeedback };

// What starts the window: the hand's first contact above kContactN, or the grasp of an object.
enum class Start { kContact, kGrasp };

struct LoopRun {
  Start start = Start::kContact;
  double first_contact_s = -1.0;   // system time of the start (contact or grasp)
  double peak_amplitude = 0.0;     // within kWithinS of the first contact
  double end_amplitude = 0.0;      // its largest value in the last kEndWindowS before kWithinS
  double min_beta = 1.0;           // within kWithinS of the first contact
  double end_min_contact_n = 1e9;  // the hand's contact in the last 0.5 s before kWithinS
  std::uint64_t velocity_stops = 0;  // avatar joint-velocity reflexes within kWithinS
  std::uint64_t stops = 0;           // all avatar safety stops within kWithinS
};

LoopRun run(const std::string& name, Mode mode, double display_cutoff_hz, Start start) {
  TeleopSystemConfig c = baseConfig();
  c.adjust_operator_arm = [&](Side, station::OperatorArmStationParameters& p) {
    p.controller.observer.bin = kBin;
    p.controller.avatar_alpha_scales_command = false;
    p.controller.force_feedback.sensor_cutoff_hz = display_cutoff_hz;
    if (mode == Mode::kObserverOff) {
      p.controller.observer.amplitude_max = 1e6;
      p.controller.observer.amplitude_min = 1e6 - 1.0;
    }
  };
  const plant::Scenario motion = scenario(name);
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kLeadInS);
  if (mode == Mode::kNoForceFeedback) {
    s.operatorArm(Side::kRight).setForceFeedbackEnabled(false);
  }
  LoopRun r;
  r.start = start;
  const auto ticks = static_cast<std::int64_t>((kLeadInS + motion.durationS()) / kControlPeriodS);
  for (std::int64_t k = 0; k < ticks; ++k) {
    s.step();
    const double t = s.timeS();
    const double contact_n = s.avatarStation().handContactForceInWorld(Side::kRight).norm();
    const control::OperatorArmTelemetry& tm = s.operatorArm(Side::kRight).output().telemetry;
    if (r.first_contact_s < 0.0) {
      bool started = contact_n > kContactN;
      if (start == Start::kGrasp) {
        started = false;
        for (int i = 0; i < s.avatarStation().objectCount(); ++i)
          started = started || s.avatarStation().objectGraspedBy(i) == static_cast<int>(Side::kRight);
      }
      if (started)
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
  const control::SafetyStopCounters& stops = s.avatarArm(Side::kRight).feedback().safety_stops;
  r.velocity_stops = stops.count(control::SafetyStopKind::kVelocity);
  r.stops = stops.total();
  return r;
}

void print(const char* task, const char* name, const LoopRun& r) {
  std::cout << "FIGURE: " << task << ", observer at bin " << kBin << ", " << name
            << ": " << (r.start == Start::kGrasp ? "the grasp" : "first contact") << " at "
            << r.first_contact_s - kLeadInS
            << " s of the scenario; within " << kWithinS << " s: peak amplitude "
            << r.peak_amplitude << ", at the end " << r.end_amplitude << " (fall "
            << r.peak_amplitude / std::max(r.end_amplitude, 1e-9) << "x), min beta " << r.min_beta
            << ", the hand's contact in the last 0.5 s at least " << r.end_min_contact_n
            << " N, avatar stops " << r.stops << " (" << r.velocity_stops << " velocity)"
            << std::endl;
}

// The three runs of one task: observer off, on, and the force feedback off.
struct Comparison {
  LoopRun off, on, open;
};

Comparison compare(const char* task, const std::string& scenario_name, double display_cutoff_hz,
                   Start start) {
  Comparison c;
  c.off = run(scenario_name, Mode::kObserverOff, display_cutoff_hz, start);
  c.on = run(scenario_name, Mode::kObserverOn, display_cutoff_hz, start);
  c.open = run(scenario_name, Mode::kNoForceFeedback, display_cutoff_hz, start);
  print(task, "observer off", c.off);
  print(task, "observer on", c.on);
  print(task, "force feedback off", c.open);
  return c;
}

// What both tasks show: off, the loop rings above the observer's upper clamp (500) and is still
// above off_end_min at the end; on, beta down to 0.2 or less, the amplitude down 10x from its
// peak within 2 s of the start and to a fifth of the observer-off run's at the same moment, the
// hand still in contact (the fall is the loop calming down, not the hand letting go); without the
// force feedback no ring at that frequency.
void expectTheObserverStopsTheRing(const Comparison& c, double off_end_min) {
  ASSERT_GT(c.off.first_contact_s, kLeadInS);
  ASSERT_GT(c.on.first_contact_s, kLeadInS);
  EXPECT_GT(c.off.peak_amplitude, 500.0);
  EXPECT_GT(c.off.end_amplitude, off_end_min);
  EXPECT_EQ(c.off.min_beta, 1.0);
  EXPECT_LE(c.on.min_beta, 0.2);
  EXPECT_GT(c.on.peak_amplitude, 500.0);
  EXPECT_LE(c.on.end_amplitude, c.on.peak_amplitude / 10.0);
  EXPECT_LE(c.on.end_amplitude, c.off.end_amplitude / 5.0);
  EXPECT_GT(c.on.end_min_contact_n, kContactN);
  EXPECT_LT(c.open.peak_amplitude, 163.0);
}

TEST(TeleopObserver, TheObserverStopsTheVaseLiftsLoopOscillationWithinTwoSecondsOfTheGrasp) {
  constexpr double kDisplayCutoffHz = 20.0;
  const Comparison c = compare("vase lift", "vase_place_harsh", kDisplayCutoffHz, Start::kGrasp);
  expectTheObserverStopsTheRing(c, 500.0);
  // The observer-on run carries the vase without a stop.
  EXPECT_EQ(c.on.stops, 0u);
}

TEST(TeleopObserver, TheObserverStopsTheGripsLoopOscillationWithinTwoSecondsOfContact) {
  const Comparison c = compare("handshake grip", "handshake", 0.0, Start::kContact);
  expectTheObserverStopsTheRing(c, 300.0);
}

// The paper's preset in contact, with a firm hand: where its loop rings.
struct ContactRing {
  double first_contact_s = -1.0;
  double peak_hz = 0.0;        // largest amplitude of the fed-back force, 1-10 Hz
  double peak_n = 0.0;         // its amplitude [N]
  double observer_band_n = 0.0;  // the largest amplitude in 4.9-6.8 Hz (around bin 3) [N]
  double min_beta = 1.0;
  std::uint64_t stops = 0;
};

/// Amplitude [N] of the Hann-windowed samples x (1 kHz) at f [Hz], as a sinusoid's.
double amplitudeAt(const std::vector<double>& x, double f_hz) {
  double re = 0.0, im = 0.0, mean = 0.0;
  for (double v : x)
    mean += v / static_cast<double>(x.size());
  const double n = static_cast<double>(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double w = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(k) / (n - 1.0));
    const double phase = 2.0 * M_PI * f_hz * static_cast<double>(k) * kControlPeriodS;
    re += w * (x[k] - mean) * std::cos(phase);
    im -= w * (x[k] - mean) * std::sin(phase);
  }
  return 4.0 * std::hypot(re, im) / n;  // the Hann window's gain is 1/2
}

ContactRing paperContactRing(bool observer) {
  TeleopSystemConfig c = baseConfig();
  c.controller = "paper";
  plant::SimulatedHumanParameters hand;
  hand.stiffness_n_per_m = 600.0;  // a firm grip (co-contraction: 500-800 N/m)
  hand.damping_n_s_per_m = 10.0;
  c.operator_human = hand;
  if (!observer) {
    c.adjust_operator_arm = [](Side, station::OperatorArmStationParameters& p) {
      p.controller.observer.amplitude_max = 1e6;
      p.controller.observer.amplitude_min = 1e6 - 1.0;
    };
  }
  const plant::Scenario motion = scenario("press_down_hold");
  TeleopSystem s(c, &motion);
  s.setScenario(&motion, kLeadInS);
  ContactRing r;
  std::vector<double> force;
  const auto ticks = static_cast<std::int64_t>((kLeadInS + motion.durationS()) / kControlPeriodS);
  for (std::int64_t k = 0; k < ticks; ++k) {
    s.step();
    const double contact_n = s.avatarStation().handContactForceInWorld(Side::kRight).norm();
    if (r.first_contact_s < 0.0 && contact_n > 3.0)
      r.first_contact_s = s.timeS();
    if (r.first_contact_s < 0.0)
      continue;
    if (s.timeS() - r.first_contact_s >= kWithinS)
      break;
    force.push_back(s.avatarArm(Side::kRight).feedback().sensor_wrench_in_hand.head<3>().norm());
    r.min_beta = std::min(r.min_beta, s.operatorArm(Side::kRight).output().telemetry.beta);
  }
  for (double f = 1.0; f <= 10.0 + 1e-9; f += 0.05) {
    const double a = amplitudeAt(force, f);
    if (a > r.peak_n) {
      r.peak_n = a;
      r.peak_hz = f;
    }
    if (f >= 4.9 && f <= 6.8)
      r.observer_band_n = std::max(r.observer_band_n, a);
  }
  r.stops = s.avatarArm(Side::kRight).feedback().safety_stops.total();
  std::cout << "FIGURE: paper preset, press_down_hold, hand 600 N/m, observer "
            << (observer ? "on (bin 3)" : "off") << ": first contact at "
            << r.first_contact_s - kLeadInS << " s; the fed-back force within " << kWithinS
            << " s rings at " << r.peak_hz << " Hz, " << r.peak_n << " N; in 4.9-6.8 Hz at most "
            << r.observer_band_n << " N; min beta " << r.min_beta << ", avatar stops " << r.stops
            << std::endl;
  return r;
}

TEST(TeleopObserver, ThePaperPresetsContactRingsNearThreeHertzAndThePapersBinDoesNotTakeBetaTo0p2) {
  const ContactRing off = paperContactRing(false);
  const ContactRing on = paperContactRing(true);
  for (const ContactRing* r : {&off, &on}) {
    ASSERT_GT(r->first_contact_s, kLeadInS);
    EXPECT_GE(r->peak_hz, 2.3);
    EXPECT_LE(r->peak_hz, 3.5);
    EXPECT_GT(r->peak_n, 1.5) << "the contact rings";
    EXPECT_LT(r->observer_band_n, 0.3 * r->peak_n) << "not near bin 3";
    EXPECT_EQ(r->stops, 0u);
  }
  EXPECT_EQ(off.min_beta, 1.0);
  EXPECT_LT(on.min_beta, 0.8) << "the observer sees the ring's leakage into bin 3";
  EXPECT_GT(on.min_beta, 0.2) << "but not the paper's fall to 0.2 or less";
}

}  // namespace
}  // namespace system
}  // namespace avatar_telemanip
