// long_run: the whole system (system::TeleopSystem, synchronized) for a long stretch of simulated
// time, cycling the scenarios, to show that nothing accumulates:
//  - resident memory (from /proc/self/statm) printed per simulated minute; after the baseline
//    (the end of the first simulated minute by default) it must grow by less than 1 %;
//  - safety stops (avatar arms by kind, operator arms' reflex stops) counted per scenario; none
//    may happen beyond a scenario's intended ones;
//  - the oscillation observer of each operator arm: beta, v and the bin amplitudes finite and in
//    range at every tick, and now and then its sliding-DFT bins compared with a direct DFT
//    (Hann window) of the last window of the forces it was given.
// Ends with one line "long_run: PASS" or "long_run: FAIL (<criteria>)" and exit code 0 / 1.
//
// One TeleopSystem runs throughout (one observer, one simulator state for the whole run). Its
// avatar world holds the default objects and the fixed optional ones the cycled scenarios place
// (the bar's stand), or those of the scenario given with --world; the partner hand of the
// handshake and the high five is welded where that scenario wants it, so those two are not in
// the default cycle (fixed objects stay where the world was built). Before each scenario the objects it places are put
// there at rest and the others are parked on the table out of the arms' reach (also during the
// lead-in). Between scenarios the operator's hands rest at the home pose that every scenario
// starts and ends with, until both avatar arms follow again with their hands within
// settle_tolerance_m of the operator's command (a stop in the last scenario leaves an arm braked
// and fading in for a while): only then are the next scenario's objects placed, so none is put
// where an arm still is, and the scenario starts gap_s later. An arm that does not settle
// within settle_timeout_s fails the run; a stop at home counts as unintended.
//
// Usage: long_run --source-dir DIR --urdf-dir DIR [--sim-hours H] [--out FILE.csv]
//        [--scenarios a,b,...] [--world SCENARIO] [--baseline-s S] [--report-s S] [--delay-ms D]
#include <unistd.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/oscillation_observer.h"
#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/system/command_line.h"
#include "avatar_telemanip/system/teleop_system.h"

namespace at = avatar_telemanip;
using at::plant::Side;

namespace {

struct Options {
  std::string source_dir;
  std::string urdf_dir;
  std::string out_csv;
  std::string world;  // scenario whose objects make the avatar world; empty: the default objects
  double sim_hours = 1.0;
  double baseline_s = 60.0;  // [s] simulated: memory is compared with its value at this time
  double report_s = 60.0;    // [s] simulated: one line of figures per this much
  double check_s = 1.0;      // [s] simulated: observer against a direct DFT
  double lead_in_s = 4.0;    // [s] tare and fade-in before the first scenario
  double gap_s = 2.0;        // [s] at home before each scenario starts (at least)
  double settle_tolerance_m = 0.02;  // [m] avatar hand to the operator's command, to go on
  double settle_timeout_s = 30.0;    // [s] longest wait for the arms to settle
  double tail_s = 1.0;       // [s] after each scenario
  int delay_ms = 1;          // one way
  // The scenarios of the default world; handshake and high_five need the partner hand, which is
  // welded where each of them wants it (run them with --world handshake --scenarios handshake).
  std::vector<std::string> scenarios{"puzzle",      "explore_artifact", "vase_place_harsh",
                                     "peg_in_hole", "free_motion",      "lower_arm_rest",
                                     "waving"};
};

[[noreturn]] void usage(const std::string& message) {
  std::cerr << "long_run: " << message << "\n"
            << "usage: long_run --source-dir DIR --urdf-dir DIR [--sim-hours H] [--out FILE.csv]\n"
               "       [--scenarios a,b,...] [--world SCENARIO] [--baseline-s S] [--report-s S]\n"
               "       [--delay-ms D]\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  at::system::ArgumentWalker args(argc, argv);
  try {
    while (args.next()) {
      if (args.is("--source-dir"))
        o.source_dir = args.value();
      else if (args.is("--urdf-dir"))
        o.urdf_dir = args.value();
      else if (args.is("--world"))
        o.world = args.value();
      else if (args.is("--out"))
        o.out_csv = args.value();
      else if (args.is("--sim-hours"))
        o.sim_hours = args.number(1e-3, 1000.0);
      else if (args.is("--baseline-s"))
        o.baseline_s = args.number(1.0, 36000.0);
      else if (args.is("--report-s"))
        o.report_s = args.number(1.0, 36000.0);
      else if (args.is("--delay-ms"))
        o.delay_ms = static_cast<int>(args.number(0.0, 1000.0));
      else if (args.is("--scenarios"))
        o.scenarios = at::system::parseListArgument(args.arg(), args.value());
      else
        args.unknown();
    }
  } catch (const at::system::UsageError& e) {
    usage(e.what());
  }
  if (o.source_dir.empty() || o.urdf_dir.empty())
    usage("--source-dir and --urdf-dir are required");
  if (o.baseline_s >= o.sim_hours * 3600.0)
    usage("--baseline-s must be shorter than the run");
  return o;
}

/// Resident set size [bytes] from /proc/self/statm (second field, in pages).
std::int64_t residentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t size_pages = 0, resident_pages = 0;
  statm >> size_pages >> resident_pages;
  if (!statm)
    return -1;
  return resident_pages * static_cast<std::int64_t>(::sysconf(_SC_PAGESIZE));
}

// The largest loads on the avatar arms while a scenario ran: what the robot's own estimate saw
// (the reflexes act on it: per base axis, and the joint torques as a share of their thresholds)
// and the contact forces the simulator applied at the hands and at the lower arms.
struct ContactPeaks {
  double estimated_force_n = 0.0;       // largest |f_ext| on one base axis
  double estimated_moment_nm = 0.0;     // largest |m_ext| on one base axis
  double torque_share = 0.0;            // largest |tau_ext_i| / threshold_i
  double hand_contact_n = 0.0;          // |contact force on the hand|
  double lower_arm_contact_n = 0.0;     // |contact force on the arm's links|
  double estimated_force_t_s = 0.0;     // [s] into the scenario, when each peak was
  double lower_arm_contact_t_s = 0.0;
  void observe(const at::plant::ArmState& arm,
               const at::plant::ArmInterfaceParameters& p,
               double hand_n,
               double lower_arm_n,
               double t_s) {
    ContactPeaks now;
    now.estimated_force_n = arm.wrench_external_in_base.head<3>().cwiseAbs().maxCoeff();
    now.estimated_moment_nm = arm.wrench_external_in_base.tail<3>().cwiseAbs().maxCoeff();
    now.torque_share =
        (arm.tau_external.cwiseAbs().array() / p.external_torque_threshold_nm.array()).maxCoeff();
    now.hand_contact_n = hand_n;
    now.lower_arm_contact_n = lower_arm_n;
    now.estimated_force_t_s = now.lower_arm_contact_t_s = t_s;
    add(now);
  }
  void add(const ContactPeaks& o) {
    keepLarger(o.estimated_force_n, o.estimated_force_t_s, estimated_force_n, estimated_force_t_s);
    keepLarger(o.lower_arm_contact_n, o.lower_arm_contact_t_s, lower_arm_contact_n,
               lower_arm_contact_t_s);
    estimated_moment_nm = std::max(estimated_moment_nm, o.estimated_moment_nm);
    torque_share = std::max(torque_share, o.torque_share);
    hand_contact_n = std::max(hand_contact_n, o.hand_contact_n);
  }
  static void keepLarger(double value, double t_s, double& peak, double& peak_t_s) {
    if (value > peak) {
      peak = value;
      peak_t_s = t_s;
    }
  }
  std::string text() const {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "estimated force %.1f N (%.2f s into the scenario), moment %.1f Nm, joint "
                  "torque %.2f of its threshold; contact on a hand %.1f N, on a lower arm %.1f N "
                  "(%.2f s)",
                  estimated_force_n, estimated_force_t_s, estimated_moment_nm, torque_share,
                  hand_contact_n, lower_arm_contact_n, lower_arm_contact_t_s);
    return buf;
  }
};

/// Safety stops so far, all arms: avatar arms by kind, then the operator arms' reflex stops.
struct StopCount {
  std::array<std::uint64_t, at::control::kSafetyStopKindCount> avatar{};
  std::uint64_t operator_reflex = 0;
  std::uint64_t total() const {
    std::uint64_t n = operator_reflex;
    for (std::uint64_t k : avatar)
      n += k;
    return n;
  }
  StopCount minus(const StopCount& o) const {
    StopCount d;
    for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
      d.avatar[k] = avatar[k] - o.avatar[k];
    d.operator_reflex = operator_reflex - o.operator_reflex;
    return d;
  }
  void add(const StopCount& o) {
    for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
      avatar[k] += o.avatar[k];
    operator_reflex += o.operator_reflex;
  }
  std::string text() const {
    std::ostringstream s;
    s << "torque " << avatar[0] << ", velocity " << avatar[1] << ", force " << avatar[2]
      << ", communication " << avatar[3] << ", other " << avatar[4] << "; operator reflex "
      << operator_reflex;
    return s.str();
  }
};

StopCount stopsNow(at::system::TeleopSystem& system) {
  StopCount c;
  for (int s = 0; s < at::plant::kNumSides; ++s) {
    const Side side = static_cast<Side>(s);
    const at::control::SafetyStopCounters& stops = system.avatarArm(side).feedback().safety_stops;
    for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
      c.avatar[k] += stops.by_kind[k];
    c.operator_reflex += system.operatorArm(side).output().telemetry.reflex_stops;
  }
  return c;
}

/// Stops a scenario is meant to cause, at most, in this world. Waving is the paper's Table 3
/// velocity-limit stop (config/scenarios/waving.yaml): the avatar arm's joint velocity reflex
/// may stop it, at most twice (a stop, 1 s to the recovery and the 3 s fade leave room for two
/// in its 4 s of swinging). The high five's force stop needs the partner hand, which this world
/// does not hold: no other scenario is meant to stop here.
StopCount intendedStops(const std::string& scenario) {
  StopCount intended;
  if (scenario == "waving")
    intended.avatar[static_cast<int>(at::control::SafetyStopKind::kVelocity)] = 2;
  return intended;
}

/// The forces one observer was given, in order (the last dft_size of them), and the checks.
class ObserverShadow {
 public:
  void observe(const at::control::OscillationObserver& observer, const Eigen::Vector3d& input_n) {
    const int n = observer.params().dft_size;
    if (static_cast<int>(window_.size()) != n || observer.updates() < seen_updates_) {
      window_.assign(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());  // reset or resize
      next_ = 0;
      last_valid_.setZero();
      seen_updates_ = 0;
    }
    if (observer.updates() == seen_updates_)
      return;  // not updated this tick (refused state)
    if (observer.updates() != seen_updates_ + 1)
      ++missed_updates_;
    seen_updates_ = observer.updates();
    Eigen::Vector3d x = input_n;
    for (int a = 0; a < 3; ++a) {  // the observer's own rule for a sample it cannot use
      if (std::isfinite(x[a]) && std::abs(x[a]) <= at::control::OscillationObserver::kMaxAbsForceN)
        last_valid_[a] = x[a];
      else
        x[a] = last_valid_[a];
    }
    window_[static_cast<std::size_t>(next_)] = x;
    next_ = (next_ + 1) % n;
  }

  /// Largest |Xw_observer - Xw_direct| over the axes, relative to 1 + sum |x| of that axis.
  double compare(const at::control::OscillationObserver& observer) const {
    const int n = static_cast<int>(window_.size());
    const int k = observer.params().bin;
    double worst = 0.0;
    for (int a = 0; a < 3; ++a) {
      std::complex<double> direct = 0.0;
      double scale = 1.0;
      for (int m = 0; m < n; ++m) {  // m = 0: the oldest sample
        const double x = window_[static_cast<std::size_t>((next_ + m) % n)][a];
        const double w = 0.5 - 0.5 * std::cos(2.0 * M_PI * m / n);
        const double angle = -2.0 * M_PI * static_cast<double>(k) * m / n;
        direct += x * w * std::complex<double>(std::cos(angle), std::sin(angle));
        scale += std::abs(x);
      }
      worst = std::max(worst, std::abs(observer.windowedBin(a) - direct) / scale);
    }
    return worst;
  }

  std::uint64_t missedUpdates() const { return missed_updates_; }

 private:
  std::vector<Eigen::Vector3d> window_;
  int next_ = 0;
  Eigen::Vector3d last_valid_ = Eigen::Vector3d::Zero();
  std::uint64_t seen_updates_ = 0;
  std::uint64_t missed_updates_ = 0;
};

}  // namespace

int run(const Options& o) {
  constexpr double kObserverTolerance = 1e-9;  // relative, see ObserverShadow::compare
  constexpr double kMemoryGrowthLimit = 0.01;  // of the baseline

  std::vector<at::plant::Scenario> scenarios;
  for (const std::string& name : o.scenarios)
    scenarios.push_back(
        at::plant::Scenario::fromFile(o.source_dir + "/config/scenarios/" + name + ".yaml"));

  at::system::TeleopSystemConfig config;
  config.source_dir = o.source_dir;
  config.urdf_dir = o.urdf_dir;
  config.delay_operator_to_avatar_ticks = o.delay_ms;
  config.delay_avatar_to_operator_ticks = o.delay_ms;
  std::optional<at::plant::Scenario> world;
  if (!o.world.empty()) {
    world = at::plant::Scenario::fromFile(o.source_dir + "/config/scenarios/" + o.world + ".yaml");
  } else {
    // The default world lacks the optional objects; add those the cycled scenarios place (the
    // bar's stand of peg_in_hole), where the first of them places it.
    for (const std::string& name : o.scenarios) {
      const at::plant::Scenario s =
          at::plant::Scenario::fromFile(o.source_dir + "/config/scenarios/" + name + ".yaml");
      for (const at::plant::ScenarioObject& placed : s.objects()) {
        for (const at::plant::WorldObject& known : at::plant::defaultWorldObjects())
          if (known.optional && known.name == placed.name &&
              std::none_of(config.extra_avatar_objects.begin(), config.extra_avatar_objects.end(),
                           [&](const at::plant::ScenarioObject& e) { return e.name == placed.name; }))
            config.extra_avatar_objects.push_back(placed);
      }
    }
  }
  at::system::TeleopSystem system(config, world ? &*world : nullptr);

  // Where each object starts (its default pose), and a parking place out of reach on the table.
  at::plant::StationSimulator& avatar = system.avatarStation();
  const Eigen::Isometry3d world_torso = avatar.poseWorldTorso();
  std::vector<Eigen::Isometry3d> parked;
  for (int i = 0; i < avatar.objectCount(); ++i) {
    Eigen::Isometry3d torso_object = world_torso.inverse() * avatar.objectPoseInWorld(i);
    torso_object.translation().x() = 1.8;
    torso_object.translation().y() = -1.0 + 0.3 * i;
    parked.push_back(world_torso * torso_object);
  }
  auto fixed = [&](int i) { return avatar.config().objects[static_cast<std::size_t>(i)].fixed; };
  auto placeObjects = [&](const at::plant::Scenario& scenario) {
    for (int i = 0; i < avatar.objectCount(); ++i) {
      if (fixed(i))
        continue;  // welded where the world was built
      const at::plant::ScenarioObject* placed = scenario.object(avatar.objectName(i));
      avatar.setObjectPoseInWorld(
          i, placed != nullptr ? world_torso * placed->pose_torso_object : parked[i]);
    }
  };

  for (int i = 0; i < avatar.objectCount(); ++i)  // the lead-in: nothing near the arms
    if (!fixed(i))
      avatar.setObjectPoseInWorld(i, parked[i]);

  const auto total_ticks =
      static_cast<std::int64_t>(std::llround(o.sim_hours * 3600.0 / at::kControlPeriodS));
  const auto report_ticks =
      static_cast<std::int64_t>(std::llround(o.report_s / at::kControlPeriodS));
  const auto check_ticks = static_cast<std::int64_t>(std::llround(o.check_s / at::kControlPeriodS));
  const auto baseline_tick =
      static_cast<std::int64_t>(std::llround(o.baseline_s / at::kControlPeriodS));

  std::ofstream csv;
  if (!o.out_csv.empty()) {
    csv.open(o.out_csv);
    if (!csv) {
      std::cerr << "long_run: cannot write '" << o.out_csv << "'\n";
      return 2;
    }
    csv << "sim_s,wall_s,rss_bytes,growth_vs_baseline,stops_total,unintended_stops,"
           "observer_checks,observer_max_error,cycles\n";
  }

  std::cout << "long_run: " << o.sim_hours << " h simulated, scenarios";
  for (const std::string& name : o.scenarios)
    std::cout << ' ' << name;
  std::cout << "; memory baseline at " << o.baseline_s << " s" << std::endl;

  std::array<ObserverShadow, at::plant::kNumSides> shadows;
  std::uint64_t observer_checks = 0, observer_nonfinite_ticks = 0;
  double observer_max_error = 0.0;
  std::map<std::string, StopCount> stops_by_scenario, unintended_by_scenario;
  std::map<std::string, int> runs_by_scenario;
  std::map<std::string, ContactPeaks> peaks_by_scenario;
  ContactPeaks peaks_now;  // of the scenario that runs
  double scenario_start_s = 0.0;
  StopCount unintended_total;

  // Scenario schedule: [start_tick, end_tick) of the current one.
  std::size_t current = 0;
  int cycles = 0;
  std::int64_t scenario_end_tick = 0;
  StopCount stops_at_scenario_start;
  StopCount stops_at_close;  // at the end of the last scenario (zero before the first)
  bool scenario_open = false;
  auto closeScenario = [&]() {
    if (!scenario_open)
      return;
    const std::string& name = o.scenarios[current];
    const StopCount stops = stopsNow(system).minus(stops_at_scenario_start);
    stops_by_scenario[name].add(stops);
    peaks_by_scenario[name].add(peaks_now);
    peaks_now = ContactPeaks();
    const StopCount intended = intendedStops(name);
    StopCount extra;
    for (int k = 0; k < at::control::kSafetyStopKindCount; ++k)
      extra.avatar[k] =
          stops.avatar[k] > intended.avatar[k] ? stops.avatar[k] - intended.avatar[k] : 0;
    extra.operator_reflex = stops.operator_reflex > intended.operator_reflex
                                ? stops.operator_reflex - intended.operator_reflex
                                : 0;
    unintended_by_scenario[name].add(extra);
    unintended_total.add(extra);
    if (extra.total() > 0)
      std::cout << "   unintended safety stop(s) in " << name << " ending at t = " << system.timeS()
                << " s: " << extra.text() << std::endl;
    ++runs_by_scenario[name];
    stops_at_close = stopsNow(system);
    current = (current + 1) % scenarios.size();
    if (current == 0)
      ++cycles;
  };
  // Both avatar arms follow with their hands near the operator's commands.
  auto settled = [&]() {
    for (int s = 0; s < at::plant::kNumSides; ++s) {
      const Side side = static_cast<Side>(s);
      const at::control::AvatarArmFeedback& fb = system.avatarArm(side).feedback();
      const at::system::SideRecord& record = system.record(side);
      if (fb.state != at::control::AvatarArmState::kFollowing || !record.pose_sent)
        return false;
      const Eigen::Vector3d command = record.pose_sent_command.position_torso_hand_m;
      if ((fb.hand_position_in_torso_m - command).norm() > o.settle_tolerance_m)
        return false;
    }
    return true;
  };
  auto openScenario = [&](std::int64_t now_tick) {
    // No stop is intended at home, in the lead-in or between two scenarios.
    const StopCount between = stopsNow(system).minus(stops_at_close);
    if (between.total() > 0) {
      unintended_total.add(between);
      std::cout << "   unintended safety stop(s) before " << o.scenarios[current]
                << " (lead-in or at home): " << between.text() << std::endl;
    }
    const at::plant::Scenario& scenario = scenarios[current];
    placeObjects(scenario);
    const double start_s = static_cast<double>(now_tick) * at::kControlPeriodS + o.gap_s;
    scenario_start_s = start_s;
    system.setScenario(&scenario, start_s);
    scenario_end_tick =
        now_tick + std::llround((o.gap_s + scenario.durationS() + o.tail_s) / at::kControlPeriodS);
    stops_at_scenario_start = stopsNow(system);
    scenario_open = true;
  };

  const auto wall_start = std::chrono::steady_clock::now();
  std::int64_t rss_baseline = -1, rss_max_after = -1, rss_first = residentBytes();
  bool in_reflex[2][at::plant::kNumSides] = {};  // [avatar, operator][side]
  const auto lead_in_ticks = std::llround(o.lead_in_s / at::kControlPeriodS);
  const auto settle_timeout_ticks = std::llround(o.settle_timeout_s / at::kControlPeriodS);
  std::int64_t settle_start = -1;  // >= 0: waiting for the arms to settle since this tick
  int unsettled = 0;               // waits that ran into settle_timeout_s
  double longest_settle_s = 0.0;
  for (std::int64_t k = 0; k < total_ticks; ++k) {
    if (k == lead_in_ticks || (scenario_open && k == scenario_end_tick)) {
      closeScenario();
      scenario_open = false;
      settle_start = k;
    }
    if (settle_start >= 0) {
      const bool timed_out = k - settle_start >= settle_timeout_ticks;
      if (settled() || timed_out) {
        if (timed_out) {
          ++unsettled;
          std::cout << "   the avatar arms did not settle at home within " << o.settle_timeout_s
                    << " s (t = " << system.timeS() << " s)" << std::endl;
        }
        longest_settle_s =
            std::max(longest_settle_s, static_cast<double>(k - settle_start) * at::kControlPeriodS);
        settle_start = -1;
        openScenario(k);
      }
    }
    system.step();
    for (int s = 0; s < at::plant::kNumSides; ++s) {  // each reflex as it begins
      const Side side = static_cast<Side>(s);
      for (const bool avatar_side : {true, false}) {
        const at::plant::ArmState& arm = avatar_side ? system.avatarStation().armState(side)
                                                     : system.operatorStation().armState(side);
        const bool reflex = arm.mode == at::plant::ArmMode::kReflex;
        bool& was = in_reflex[avatar_side ? 0 : 1][s];
        if (reflex && !was)
          std::cout << "   " << (avatar_side ? "avatar " : "operator ") << at::plant::toString(side)
                    << " arm: reflex stop at t = " << system.timeS() << " s ("
                    << (scenario_open ? o.scenarios[current]
                                      : std::string(k < lead_in_ticks ? "lead-in"
                                                                      : "between scenarios"))
                    << "): " << at::plant::toString(arm.reflex_reason) << " (joint/axis "
                    << arm.reflex_joint << ")" << (avatar_side ? ", hand contact " : "")
                    << (avatar_side
                            ? std::to_string(
                                  system.avatarStation().handContactForceInWorld(side).norm())
                            : std::string())
                    << (avatar_side ? " N, lower-arm contact " : "")
                    << (avatar_side
                            ? std::to_string(
                                  system.avatarStation().armLinkContactForceInWorld(side).norm()) +
                                  " N; contacts of 10 N or more: " + system.avatarStation().contactSummary(10.0)
                            : std::string())
                    << std::endl;
        was = reflex;
      }
      if (scenario_open) {
        at::plant::StationSimulator& avatar = system.avatarStation();
        peaks_now.observe(avatar.armState(side), avatar.arm(side).parameters(),
                          avatar.handContactForceInWorld(side).norm(),
                          avatar.armLinkContactForceInWorld(side).norm(),
                          system.timeS() - scenario_start_s);
      }
    }

    for (int s = 0; s < at::plant::kNumSides; ++s) {
      const Side side = static_cast<Side>(s);
      const at::control::OperatorArmController& arm = system.operatorArm(side);
      const at::control::OscillationObserver& observer = arm.observer();
      shadows[s].observe(observer, arm.output().telemetry.observer_input_n);
      const bool ok = std::isfinite(observer.beta()) && observer.beta() >= 0.0 &&
                      observer.beta() <= 1.0 && std::isfinite(observer.v()) &&
                      observer.binAmplitudes().allFinite() &&
                      std::isfinite(observer.amplitudeNorm());
      if (!ok)
        ++observer_nonfinite_ticks;
      if ((k + 1) % check_ticks == 0) {
        observer_max_error = std::max(observer_max_error, shadows[s].compare(observer));
        ++observer_checks;
      }
    }

    const std::int64_t done = k + 1;
    if (done == baseline_tick)
      rss_baseline = residentBytes();
    if (done % report_ticks == 0 || done == total_ticks) {
      const std::int64_t rss = residentBytes();
      if (done > baseline_tick)
        rss_max_after = std::max(rss_max_after, rss);
      const double wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
      const double sim_s = static_cast<double>(done) * at::kControlPeriodS;
      const double growth =
          rss_baseline > 0 ? static_cast<double>(rss - rss_baseline) / rss_baseline : 0.0;
      const StopCount stops = stopsNow(system);
      char line[400];
      std::snprintf(line, sizeof(line),
                    "t = %7.0f s  RSS %8.2f MiB  growth vs %.0f s %+7.3f %%  stops %llu "
                    "(unintended %llu)  observer checks %llu, max error %.2e  wall %.0f s "
                    "(real-time factor %.2f)",
                    sim_s, static_cast<double>(rss) / (1024.0 * 1024.0), o.baseline_s,
                    100.0 * growth, static_cast<unsigned long long>(stops.total()),
                    static_cast<unsigned long long>(unintended_total.total()),
                    static_cast<unsigned long long>(observer_checks), observer_max_error, wall_s,
                    sim_s / wall_s);
      std::cout << line << std::endl;
      if (csv)
        csv << sim_s << ',' << wall_s << ',' << rss << ',' << growth << ',' << stops.total() << ','
            << unintended_total.total() << ',' << observer_checks << ',' << observer_max_error
            << ',' << cycles << '\n'
            << std::flush;
    }
  }
  // The scenario still running at the end counts as well.
  closeScenario();

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const double growth = rss_baseline > 0 && rss_max_after > 0
                            ? static_cast<double>(rss_max_after - rss_baseline) / rss_baseline
                            : 0.0;
  std::uint64_t missed = 0;
  for (const ObserverShadow& shadow : shadows)
    missed += shadow.missedUpdates();

  std::cout
      << "\nSafety stops by scenario (runs, the last one possibly cut short by the end; all stops; "
         "beyond the intended ones):\n";
  for (const std::string& name : o.scenarios) {
    if (runs_by_scenario.count(name) == 0)
      continue;
    std::cout << "  " << name << " (" << runs_by_scenario[name]
              << " runs): " << stops_by_scenario[name].text() << "; unintended "
              << unintended_by_scenario[name].total() << "\n    largest loads on the avatar arms: "
              << peaks_by_scenario[name].text() << "\n";
    runs_by_scenario.erase(name);  // a name listed twice is printed once
  }
  std::printf(
      "Memory: RSS %.2f MiB at start, %.2f MiB at %.0f s, largest after it %.2f MiB: growth "
      "%+.3f %% (limit %.0f %%)\n",
      static_cast<double>(rss_first) / (1024.0 * 1024.0),
      static_cast<double>(rss_baseline) / (1024.0 * 1024.0), o.baseline_s,
      static_cast<double>(rss_max_after) / (1024.0 * 1024.0), 100.0 * growth,
      100.0 * kMemoryGrowthLimit);
  std::printf(
      "Observer: %llu comparisons with a direct DFT, largest relative error %.3e (limit %.0e); "
      "ticks with a non-finite or out-of-range state %llu; updates not seen %llu\n",
      static_cast<unsigned long long>(observer_checks), observer_max_error, kObserverTolerance,
      static_cast<unsigned long long>(observer_nonfinite_ticks),
      static_cast<unsigned long long>(missed));
  std::printf(
      "Between scenarios: longest wait for both avatar arms to follow at home %.1f s; waits "
      "beyond %.0f s: %d\n",
      longest_settle_s, o.settle_timeout_s, unsettled);
  std::printf("Run: %.0f s simulated in %.0f s wall (real-time factor %.2f), %d full cycles\n",
              static_cast<double>(total_ticks) * at::kControlPeriodS, wall_s,
              static_cast<double>(total_ticks) * at::kControlPeriodS / wall_s, cycles);

  std::vector<std::string> failed;
  if (rss_baseline <= 0 || rss_max_after <= 0 || growth >= kMemoryGrowthLimit)
    failed.push_back("memory");
  if (unintended_total.total() > 0)
    failed.push_back("safety stops");
  if (unsettled > 0)
    failed.push_back("settling");
  if (observer_checks == 0 || observer_max_error > kObserverTolerance ||
      observer_nonfinite_ticks > 0 || missed > 0)
    failed.push_back("observer");
  if (failed.empty()) {
    std::cout << "long_run: PASS" << std::endl;
    return 0;
  }
  std::cout << "long_run: FAIL (";
  for (std::size_t i = 0; i < failed.size(); ++i)
    std::cout << (i ? ", " : "") << failed[i];
  std::cout << ")" << std::endl;
  return 1;
}

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    // A station that cannot be built, or a simulator step that fails (Simbody throws).
    std::cout << "long_run: FAIL (" << e.what() << ")" << std::endl;
    return 1;
  }
}
