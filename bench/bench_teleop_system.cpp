// The whole synchronized system (system::TeleopSystem: both stations, the four arm controllers,
// hands, the link) while it runs the harsh vase placement, and what each part of one tick costs:
//  - BM_TeleopSystemStep: one step() (1 ms of simulated time), timed in its two halves,
//    stepControllers() (the four arm controllers, F/T tares and corrections, links, hands) and
//    stepPlants() (both stations' Simbody worlds); the real-time factor (simulated time / wall
//    time) beside the goal of 3, from 3.5 s on (past the first 3 s fade; following_share and
//    fading_share: the shares of avatar arm-ticks following and fading in).
//  - References: BM_AvatarStationAlone and BM_OperatorStationAlone, one StationSimulator step of
//    the same worlds with zero torque commands (no controller).
//  - BM_AvatarArmControllerReplay and BM_OperatorArmControllerReplay: one arm controller's
//    hand-over and update() alone, on the states recorded in BM_TeleopSystemStep (right arm; the
//    recording is played back and forth so the states stay continuous; stamps advance 1 ms).
//  - BM_LockStepScaling: 1, 2 and 4 independent avatar/operator pairs, each group stepped in
//    lock-step in one thread (ticks 300 to 1300 of each pair: avatar arms fading in while the
//    operator moves); time per tick per pair and its ratio to the 1-pair figure, in wall and in
//    thread CPU time.
//  - BM_OnePairPlantsOnTwoThreads: one pair stepped by step() on two threads (the avatar station
//    on TeleopSystem's worker, as teleop_sim runs), beside BM_LockStepScaling's 1 pair.
// A table after the run puts each figure beside its reference from the same run.
//
// Run from anywhere (Release build): build-<name>/devel/lib/avatar_telemanip/bench_teleop_system
// (or wherever catkin puts it). The source root (config/) comes from AVATAR_TELEMANIP_SOURCE_DIR,
// else from this file's location; the URDFs from AVATAR_TELEMANIP_URDF_DIR, else the build's.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "avatar_telemanip/plant/scenario.h"
#include "avatar_telemanip/plant/station_simulator.h"
#include "avatar_telemanip/system/teleop_system.h"
#include "reference_pin_chain.h"

namespace at = avatar_telemanip;
using at::plant::Side;
using at::system::TeleopSystem;

namespace {

std::string sourceDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_SOURCE_DIR");
  if (env != nullptr)
    return env;
  const std::string file = __FILE__;  // <source>/bench/bench_teleop_system.cpp
  return file.substr(0, file.rfind("/bench/"));
}

std::string urdfDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_URDF_DIR");
  return env != nullptr ? std::string(env) : std::string(AVATAR_TELEMANIP_URDF_DIR);
}

constexpr double kTickS = 1e-3;
constexpr double kScenarioStartS = 0.3;     // the operator starts moving after the tare
constexpr std::int64_t kFollowTick = 3500;  // tare 0.2 s + fade 3 s + margin
constexpr std::int64_t kPairsWarmTick = 300;
constexpr int kMaxPairs = 4;
constexpr double kGoalRealTimeFactor = 3.0;
constexpr std::int64_t kNsPerTick = 1000000;

const at::plant::Scenario& scenario() {
  static const at::plant::Scenario s =
      at::plant::Scenario::fromFile(sourceDir() + "/config/scenarios/vase_place_harsh.yaml");
  return s;
}

std::unique_ptr<TeleopSystem> makeSystem(std::int64_t warm_ticks, bool parallel = false) {
  at::system::TeleopSystemConfig c;
  c.parallel_stations = parallel;
  c.source_dir = sourceDir();
  c.urdf_dir = urdfDir();
  c.delay_operator_to_avatar_ticks = 1;
  c.delay_avatar_to_operator_ticks = 1;
  auto s = std::make_unique<TeleopSystem>(c, &scenario());
  s->setScenario(&scenario(), kScenarioStartS);
  while (s->tick() < warm_ticks)
    s->step();
  return s;
}

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// CPU time of the calling thread [s]: on a loaded machine the wall time includes the time the
// scheduler gave to others; this does not.
double threadCpuS() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Figures of the run for the closing table [us per tick] (the last repetition wins).
std::map<std::string, double>& figures() {
  static std::map<std::string, double> f;
  return f;
}
/// The integrator each station-alone figure was measured with (key: as in figures()).
std::map<std::string, std::string>& integratorNames() {
  static std::map<std::string, std::string> n;
  return n;
}

// ------------------------------------------------------------------ the whole system

// What the right arms' controllers were given, per tick, while the whole system ran.
struct Recorded {
  at::plant::RobotState avatar_state;
  bool pose_valid = false;
  at::control::PoseCommand pose;
  bool ft_ready = false;
  at::Vector6d ft_raw = at::Vector6d::Zero();
  at::control::OperatorRobotState operator_state;
  at::control::AvatarFeedback feedback;
};

TeleopSystem& mainSystem() {
  static std::unique_ptr<TeleopSystem> s = makeSystem(kFollowTick);
  return *s;
}

std::vector<Recorded>& recording() {
  static std::vector<Recorded> r;
  return r;
}

// The inputs the right arms' controllers get in the next tick, built as TeleopSystem builds them.
void record(TeleopSystem& s, Recorded& r) {
  const Side side = Side::kRight;
  const std::int64_t next_ns = s.tick() * kNsPerTick;
  const at::plant::ArmState& a = s.avatarStation().armState(side);
  r.avatar_state.stamp_ns = next_ns;
  r.avatar_state.q_rad = a.q;
  r.avatar_state.qd_rad_per_s = a.qd;
  r.avatar_state.tau_measured_nm = a.tau_measured - (a.tau_motor - a.tau_commanded);
  r.avatar_state.external_wrench_in_hand = a.wrench_external_in_hand;
  r.avatar_state.mode = a.mode;
  r.avatar_state.reflex = a.reflex_reason;
  const at::system::SideRecord& rec = s.record(side);
  r.pose_valid = rec.pose_sent;
  r.pose = rec.pose_sent_command;
  r.ft_ready = s.avatarStation().ftSampleReady(side);
  if (r.ft_ready)
    r.ft_raw = s.avatarStation().ftSample(side);
  const at::plant::ArmState& o = s.operatorStation().armState(side);
  r.operator_state.stamp_ns = next_ns;
  r.operator_state.q_rad = o.q;
  r.operator_state.qd_rad_per_s = o.qd;
  r.operator_state.mode = o.mode;
  r.operator_state.ft_wrench_in_hand = rec.operator_wrench_in_hand;
  const at::control::AvatarArmFeedback& f = s.avatarArm(side).feedback();
  r.feedback.frame_id = at::control::FixedName("hand");
  r.feedback.joint_count = at::kArmDof;
  r.feedback.stamp_ns = f.stamp_ns;
  r.feedback.last_command_stamp_ns = f.last_command_stamp_ns;
  r.feedback.sensor_wrench_in_hand = f.sensor_wrench_in_hand;
  r.feedback.panda_wrench_in_hand = f.external_wrench_in_hand;
  r.feedback.q_rad = f.q_rad;
  r.feedback.state = f.state;
}

// The machine-speed reference (bench/reference_pin_chain.h), run first: the figures below divided
// by it compare across runs on a machine whose speed varies.
void BM_ReferencePinChainStep(benchmark::State& state) {
  avatar_telemanip::bench::ReferencePinChain chain;
  const auto t0 = Clock::now();
  for (auto _ : state)
    benchmark::DoNotOptimize(chain.step());
  figures()["reference"] =
      1e6 * seconds(t0, Clock::now()) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ReferencePinChainStep)->Iterations(20000)->Unit(benchmark::kMicrosecond);

void BM_TeleopSystemStep(benchmark::State& state) {
  TeleopSystem& s = mainSystem();
  std::vector<Recorded>& rec = recording();
  const bool recording_now = rec.empty();
  double controllers_s = 0.0, plants_s = 0.0, worst_s = 0.0, cpu_s = 0.0;
  int following = 0, fading = 0;  // avatar arm-ticks in that state
  for (auto _ : state) {
    const double c0 = threadCpuS();
    const auto t0 = Clock::now();
    s.stepControllers();
    const auto t1 = Clock::now();
    s.stepPlants();
    const auto t2 = Clock::now();
    cpu_s += threadCpuS() - c0;
    controllers_s += seconds(t0, t1);
    plants_s += seconds(t1, t2);
    worst_s = std::max(worst_s, seconds(t0, t2));
    state.SetIterationTime(seconds(t0, t2));
    for (Side side : {Side::kLeft, Side::kRight}) {
      following += s.avatarArm(side).state() == at::control::AvatarArmState::kFollowing;
      fading += s.avatarArm(side).state() == at::control::AvatarArmState::kFadingIn;
    }
    if (recording_now) {
      rec.emplace_back();
      record(s, rec.back());
    }
  }
  const double n = static_cast<double>(state.iterations());
  const double tick_s = (controllers_s + plants_s) / n;
  state.counters["controllers_us"] = 1e6 * controllers_s / n;
  state.counters["plants_us"] = 1e6 * plants_s / n;
  state.counters["max_tick_us"] = 1e6 * worst_s;
  state.counters["rtf"] = kTickS / tick_s;
  state.counters["rtf_cpu"] = kTickS * n / cpu_s;
  state.counters["rtf_goal"] = kGoalRealTimeFactor;
  state.counters["following_share"] = following / (2.0 * n);  // of the avatar arm-ticks
  state.counters["fading_share"] = fading / (2.0 * n);
  figures()["step"] = 1e6 * tick_s;
  figures()["step_cpu"] = 1e6 * cpu_s / n;
  figures()["controllers"] = 1e6 * controllers_s / n;
  figures()["plants"] = 1e6 * plants_s / n;
}
BENCHMARK(BM_TeleopSystemStep)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);

// ------------------------------------------------------------------ references: plants alone

void BM_StationAlone(benchmark::State& state,
                     at::plant::StationKind kind,
                     at::plant::StationSimulatorConfig::Integrator integrator) {
  const bool avatar = kind == at::plant::StationKind::kAvatar;
  at::plant::StationSimulatorConfig config = at::plant::StationSimulatorConfig::load(
      kind, sourceDir(), urdfDir() + (avatar ? "/avatar.urdf" : "/operator.urdf"));
  const bool standard = integrator == config.integrator;  // as the system runs it
  config.integrator = integrator;
  if (avatar)
    config.applyScenario(scenario());
  at::plant::StationSimulator sim(config);
  if (!avatar)
    sim.setScenario(&scenario(), kScenarioStartS);
  const at::Vector7d zero = at::Vector7d::Zero();
  double sum_s = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    sim.arm(Side::kLeft).setTorqueCommand(zero);
    sim.arm(Side::kRight).setTorqueCommand(zero);
    sim.step();
    const auto t1 = Clock::now();
    sum_s += seconds(t0, t1);
    state.SetIterationTime(seconds(t0, t1));
  }
  const std::string key =
      std::string(avatar ? "avatar_alone" : "operator_alone") + (standard ? "" : "_other");
  figures()[key] = 1e6 * sum_s / static_cast<double>(state.iterations());
  integratorNames()[key] = at::plant::StationSimulatorConfig::integratorName(integrator);
  state.counters["system_integrator"] = standard;
}
// Each station with both integrators: the one its station file gives (as in the system) is the
// reference of the other (SemiExplicitEuler: one evaluation per tick; SemiExplicitEuler2,
// error-controlled: two).
using Integrator = at::plant::StationSimulatorConfig::Integrator;
BENCHMARK_CAPTURE(BM_StationAlone,
                  avatar,
                  at::plant::StationKind::kAvatar,
                  Integrator::kSemiExplicitEuler2)
    ->Name("BM_AvatarStationAlone")
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationAlone,
                  operator,
                  at::plant::StationKind::kOperator,
                  Integrator::kSemiExplicitEuler2)
    ->Name("BM_OperatorStationAlone")
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationAlone,
                  avatar_see,
                  at::plant::StationKind::kAvatar,
                  Integrator::kSemiExplicitEuler)
    ->Name("BM_AvatarStationAloneSemiExplicitEuler")
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_StationAlone,
                  operator_see,
                  at::plant::StationKind::kOperator,
                  Integrator::kSemiExplicitEuler)
    ->Name("BM_OperatorStationAloneSemiExplicitEuler")
    ->Iterations(2000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

// ------------------------------------------------------------------ controllers on the recording

// Index into the recording, played back from its end to its start and forth again.
std::size_t pingPong(std::size_t j, std::size_t n) {
  const std::size_t p = j % (2 * n);
  return p < n ? n - 1 - p : p - n;
}

void BM_AvatarArmControllerReplay(benchmark::State& state) {
  TeleopSystem& s = mainSystem();
  const std::vector<Recorded>& rec = recording();
  if (rec.empty()) {
    state.SkipWithError("run BM_TeleopSystemStep first (it records the states)");
    return;
  }
  at::control::AvatarArmController& controller = s.avatarArm(Side::kRight);
  static std::int64_t now_ns = s.tick() * kNsPerTick;  // after the recording
  static std::size_t j = 0;
  static std::uint64_t sequence = 1u << 30;
  at::control::ForceTorqueSample sample;
  double sum_s = 0.0, sink = 0.0;
  for (auto _ : state) {
    const Recorded& r = rec[pingPong(j++, rec.size())];
    at::plant::RobotState robot = r.avatar_state;
    robot.stamp_ns = now_ns;
    const auto t0 = Clock::now();
    if (r.pose_valid) {
      at::control::PoseCommand command = r.pose;
      command.stamp_ns = now_ns - kNsPerTick;
      command.sequence = ++sequence;
      controller.submitCommand(command);
    }
    if (r.ft_ready) {
      sample.stamp_ns = now_ns;
      sample.wrench_in_sensor = r.ft_raw;
      controller.submitForceTorque(sample);
    }
    sink += controller.update(robot).tau_nm[0];
    const auto t1 = Clock::now();
    sum_s += seconds(t0, t1);
    state.SetIterationTime(seconds(t0, t1));
    now_ns += kNsPerTick;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["recorded_ticks"] = static_cast<double>(rec.size());
  state.counters["following"] = controller.state() == at::control::AvatarArmState::kFollowing;
  figures()["avatar_controller"] = 1e6 * sum_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_AvatarArmControllerReplay)
    ->Iterations(20000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void BM_OperatorArmControllerReplay(benchmark::State& state) {
  TeleopSystem& s = mainSystem();
  const std::vector<Recorded>& rec = recording();
  if (rec.empty()) {
    state.SkipWithError("run BM_TeleopSystemStep first (it records the states)");
    return;
  }
  at::control::OperatorArmController& controller = s.operatorArm(Side::kRight);
  static std::int64_t now_ns = s.tick() * kNsPerTick;
  static std::size_t j = 0;
  static std::uint64_t sequence = 1u << 30;
  double sum_s = 0.0, sink = 0.0, fade = 0.0;
  for (auto _ : state) {
    const Recorded& r = rec[pingPong(j++, rec.size())];
    at::control::OperatorRobotState robot = r.operator_state;
    robot.stamp_ns = now_ns;
    at::control::AvatarFeedback feedback = r.feedback;
    feedback.stamp_ns = now_ns - kNsPerTick;
    feedback.last_command_stamp_ns = now_ns - 2 * kNsPerTick;
    feedback.sequence = ++sequence;
    const auto t0 = Clock::now();
    controller.submitFeedback(feedback);
    const at::control::OperatorArmOutput& out = controller.update(robot);
    const auto t1 = Clock::now();
    sink += out.tau_nm[0];
    fade = out.telemetry.feedback_fade;
    sum_s += seconds(t0, t1);
    state.SetIterationTime(seconds(t0, t1));
    now_ns += kNsPerTick;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["feedback_fade"] = fade;  // 1: the force feedback is on
  figures()["operator_controller"] = 1e6 * sum_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_OperatorArmControllerReplay)
    ->Iterations(20000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

// ------------------------------------------------------------------ scaling

// The groups of 1, 2 and 4 pairs are stepped one after the other within each iteration, so a
// burst of load from other processes hits all of them alike.
void BM_LockStepScaling(benchmark::State& state) {
  const std::array<int, 3> sizes{1, 2, kMaxPairs};
  // Fresh pairs at the same tick: every pair does the same work (the runs are deterministic),
  // so the ratio shows what stepping more of them costs beyond N times one.
  std::array<std::vector<std::unique_ptr<TeleopSystem>>, 3> groups;
  for (std::size_t g = 0; g < sizes.size(); ++g)
    for (int i = 0; i < sizes[g]; ++i)
      groups[g].push_back(makeSystem(kPairsWarmTick));
  std::array<double, 3> wall_s{}, cpu_s{};
  for (auto _ : state) {
    const auto start = Clock::now();
    for (std::size_t g = 0; g < sizes.size(); ++g) {
      const double c0 = threadCpuS();
      const auto t0 = Clock::now();
      for (std::unique_ptr<TeleopSystem>& pair : groups[g])
        pair->step();
      wall_s[g] += seconds(t0, Clock::now());
      cpu_s[g] += threadCpuS() - c0;
    }
    state.SetIterationTime(seconds(start, Clock::now()));
  }
  const double ticks = static_cast<double>(state.iterations());
  for (std::size_t g = 0; g < sizes.size(); ++g) {
    const std::string n = std::to_string(sizes[g]);
    const double per_pair_us = 1e6 * wall_s[g] / ticks / sizes[g];
    const double cpu_per_pair_us = 1e6 * cpu_s[g] / ticks / sizes[g];
    figures()["pairs" + n] = per_pair_us;
    figures()["pairs" + n + "_cpu"] = cpu_per_pair_us;
    state.counters["per_pair_us_" + n] = per_pair_us;
    state.counters["rtf_" + n] = kTickS * ticks / wall_s[g];
    state.counters["ratio_" + n] = per_pair_us / (1e6 * wall_s[0] / ticks);
    state.counters["cpu_ratio_" + n] = cpu_per_pair_us / (1e6 * cpu_s[0] / ticks);
  }
}
BENCHMARK(BM_LockStepScaling)->Iterations(1000)->UseManualTime()->Unit(benchmark::kMillisecond);

// Two threads: one pair as in BM_LockStepScaling's 1 pair (the same ticks), stepped by
// TeleopSystem::step() with parallel_stations (the avatar station on TeleopSystem's worker
// thread while the operator station steps on this one; the same run bit for bit).
void BM_OnePairPlantsOnTwoThreads(benchmark::State& state) {
  std::unique_ptr<TeleopSystem> s = makeSystem(kPairsWarmTick, true);
  if (!s->parallel()) {
    state.SkipWithError("the system does not step on two threads");
    return;
  }
  double sum_s = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    s->step();
    const auto t1 = Clock::now();
    sum_s += seconds(t0, t1);
    state.SetIterationTime(seconds(t0, t1));
  }
  const double tick_us = 1e6 * sum_s / static_cast<double>(state.iterations());
  figures()["two_threads"] = tick_us;
  state.counters["rtf"] = 1e3 / tick_us;
  const auto one = figures().find("pairs1");
  if (one != figures().end())
    state.counters["ratio_to_1_pair_one_thread"] = tick_us / one->second;
}
BENCHMARK(BM_OnePairPlantsOnTwoThreads)
    ->Iterations(1000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void printTable() {
  std::map<std::string, double>& f = figures();
  auto has = [&](const std::string& key) { return f.count(key) != 0; };
  auto row = [](const std::string& figure, double measured, const std::string& reference,
                double reference_value) {
    std::printf("| %s | %.1f | %s %.1f | %.2f |\n", figure.c_str(), measured, reference.c_str(),
                reference_value, measured / reference_value);
  };
  std::printf("\nThe whole system per 1 ms tick [us], each figure beside its reference:\n");
  std::printf("| figure | measured | reference | ratio |\n|---|---|---|---|\n");
  if (has("reference")) {
    // Each headline figure in units of the machine-speed reference, measured in this run.
    const double ref = f["reference"];
    const std::pair<const char*, const char*> keys[] = {
        {"step", "step(), one thread"},
        {"two_threads", "step(), the stations on two threads"},
        {"avatar_alone", "avatar station alone"},
        {"operator_alone", "operator station alone"}};
    for (const auto& [key, label] : keys)
      if (has(key))
        std::printf("| %s [us] | %.1f | 7-body pin chain step %.1f us | %.2f |\n", label, f[key],
                    ref, f[key] / ref);
  }
  if (has("step")) {
    const double step = f["step"], cpu = f["step_cpu"];
    std::printf("| real-time factor, wall time | %.2f | goal %.1f | %.2f |\n", 1e3 / step,
                kGoalRealTimeFactor, 1e3 / step / kGoalRealTimeFactor);
    std::printf("| real-time factor, thread CPU time | %.2f | goal %.1f | %.2f |\n", 1e3 / cpu,
                kGoalRealTimeFactor, 1e3 / cpu / kGoalRealTimeFactor);
    row("step()", step, "budget for the goal", 1e3 / kGoalRealTimeFactor);
    row("stepControllers() in the system", f["controllers"], "step()", step);
    row("stepPlants() in the system", f["plants"], "step()", step);
    if (has("avatar_alone") && has("operator_alone"))
      row("stepPlants() in the system", f["plants"], "both stations alone, zero torque",
          f["avatar_alone"] + f["operator_alone"]);
    if (has("avatar_controller") && has("operator_controller"))
      row("stepControllers() in the system", f["controllers"],
          "2 x (avatar + operator arm controller, replayed)",
          2.0 * (f["avatar_controller"] + f["operator_controller"]));
  }
  if (has("step")) {
    const double step = f["step"];
    if (has("avatar_alone"))
      row("avatar station alone", f["avatar_alone"], "step()", step);
    if (has("operator_alone"))
      row("operator station alone", f["operator_alone"], "step()", step);
    if (has("avatar_controller"))
      row("avatar arm controller (replayed)", f["avatar_controller"], "step()", step);
    if (has("operator_controller"))
      row("operator arm controller (replayed)", f["operator_controller"], "step()", step);
  }
  for (const char* station : {"avatar", "operator"}) {
    const std::string key = std::string(station) + "_alone";
    if (has(key) && has(key + "_other"))
      row(std::string(station) + " station alone, " + integratorNames()[key + "_other"],
          f[key + "_other"], integratorNames()[key] + " (as in the system)", f[key]);
  }
  if (has("pairs1")) {
    for (int n : {1, 2, kMaxPairs}) {
      const std::string key = "pairs" + std::to_string(n);
      if (!has(key))
        continue;
      std::printf("| %d pair(s) in lock-step, per pair; RTF %.2f | %.1f | 1 pair %.1f | %.2f |\n",
                  n, 1e3 / (n * f[key]), f[key], f["pairs1"], f[key] / f["pairs1"]);
      std::printf("| %d pair(s), thread CPU time per pair | %.1f | 1 pair %.1f | %.2f |\n", n,
                  f[key + "_cpu"], f["pairs1_cpu"], f[key + "_cpu"] / f["pairs1_cpu"]);
    }
    if (has("two_threads"))
      std::printf(
          "| 1 pair, the stations on two threads; RTF %.2f | %.1f | 1 pair, one thread "
          "%.1f | %.2f |\n",
          1e3 / f["two_threads"], f["two_threads"], f["pairs1"], f["two_threads"] / f["pairs1"]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  printTable();
  return 0;
}
