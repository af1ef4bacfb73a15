// One avatar arm controller tick, as the nodelet runs it: hand over the newest pose command (and
// every other tick an F/T sample), then update(): command validation, the state machine, the
// model queries of the tick (setState, tip pose, zero Jacobian, mass matrix, Coriolis: 5 calls,
// reported as model_queries), the Cartesian impedance with its null-space projector and
// feed-forward, Coriolis, the clamp and rate limit, feedback and the diagnostics hand-over.
// References in the same run: the ArmModel's 5 per-tick queries alone, and the law alone
// (CartesianImpedance::compute on given model quantities).
//
// Each benchmark times every iteration and reports the median and the 99th percentile [us];
// a summary line after the run puts the controller beside the model queries (medians over the
// repetitions).
// Run: build-<name>/devel/lib/avatar_telemanip/bench_avatar_arm_controller (Release), e.g. with
// --benchmark_repetitions=3.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "avatar_telemanip/control/avatar_arm_controller.h"
#include "avatar_telemanip/control/cartesian_impedance.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/urdf_chain.h"

namespace at = avatar_telemanip;

namespace {

std::string urdfDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_URDF_DIR");
  return env != nullptr ? std::string(env) : std::string(AVATAR_TELEMANIP_URDF_DIR);
}

// The left arm's home configuration of config/stations/avatar.yaml (elbow out) [rad].
const at::Vector7d kHome =
    (at::Vector7d() << 0.6369, 0.9776, -0.8024, -2.5228, -1.5997, 1.9579, 0.6833).finished();
constexpr int kTrajectoryTicks = 4000;

struct Fixture {
  std::unique_ptr<at::plant::ArmModel> model;
  Eigen::Isometry3d pose_torso_base = Eigen::Isometry3d::Identity();
  std::vector<at::Vector7d> q;  // a brisk joint trajectory around home
  std::vector<at::Vector7d> qd;
  std::vector<Eigen::Isometry3d> command_in_torso;  // 1 cm off the hand along that trajectory

  Fixture() {
    const std::string path = urdfDir() + "/avatar.urdf";
    model = std::make_unique<at::plant::ArmModel>(
        at::plant::ArmModel::fromFile(path, "avatar/left/link0", "avatar/left/hand"));
    const at::plant::ArmModel to_torso =
        at::plant::ArmModel::fromFile(path, "avatar/torso", "avatar/left/hand");
    pose_torso_base = to_torso.linkPose(to_torso.linkIndex("avatar/left/link0"));
    // Frequencies are multiples of 0.25 Hz, so the 4 s trajectory repeats without a jump.
    at::Vector7d a, w;
    a << 0.3, 0.2, 0.2, 0.3, 0.2, 0.2, 0.3;
    w << 0.25, 0.5, 0.25, 0.5, 0.75, 0.5, 0.25;
    for (int k = 0; k < kTrajectoryTicks; ++k) {
      const double t = k * at::kControlPeriodS;
      at::Vector7d qk = kHome, qdk;
      for (int i = 0; i < 7; ++i) {
        qk[i] += a[i] * std::sin(2.0 * M_PI * w[i] * t);
        qdk[i] = a[i] * 2.0 * M_PI * w[i] * std::cos(2.0 * M_PI * w[i] * t);
      }
      q.push_back(qk);
      qd.push_back(qdk);
      model->setState(qk, qdk, false);
      Eigen::Isometry3d c = pose_torso_base * model->tipPose();
      c.translation() += Eigen::Vector3d(0.01, 0.0, 0.0);
      command_in_torso.push_back(c);
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Per benchmark, the median of each run with the final iteration count (Google Benchmark also
// runs a benchmark a few times with fewer iterations to choose that count; those are left out).
struct Medians {
  std::int64_t iterations = 0;
  std::vector<double> values;
};
std::map<std::string, Medians>& medians() {
  static std::map<std::string, Medians> m;
  return m;
}

double medianOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void reportPercentiles(benchmark::State& state, const char* name, std::vector<double>& samples_us) {
  if (samples_us.empty())
    return;
  std::sort(samples_us.begin(), samples_us.end());
  const double median = samples_us[samples_us.size() / 2];
  state.counters["median_us"] = median;
  state.counters["p99_us"] = samples_us[static_cast<std::size_t>(0.99 * (samples_us.size() - 1))];
  state.counters["max_us"] = samples_us.back();
  Medians& m = medians()[name];
  const std::int64_t iterations = static_cast<std::int64_t>(state.iterations());
  if (iterations > m.iterations) {
    m.iterations = iterations;
    m.values.clear();
  }
  if (iterations == m.iterations)
    m.values.push_back(median);
}

using Clock = std::chrono::steady_clock;
double microseconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// The reference: the 5 model queries the controller makes each tick, alone.
void BM_ArmModelQueriesPerTick(benchmark::State& state) {
  Fixture& f = fixture();
  std::unique_ptr<at::plant::ArmModel> model = f.model->clone();
  at::Jacobian6x7 jacobian;
  at::Matrix7d mass;
  at::Vector7d coriolis;
  std::vector<double> samples;
  samples.reserve(4000000);
  std::size_t k = 0;
  double sink = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    model->setState(f.q[k], f.qd[k], false);
    const Eigen::Isometry3d pose = model->tipPose();
    model->zeroJacobian(jacobian);
    model->massMatrix(mass);
    model->coriolisTorques(coriolis);
    const auto t1 = Clock::now();
    sink += pose.translation().x() + jacobian(0, 0) + mass(0, 0) + coriolis[0];
    samples.push_back(microseconds(t0, t1));
    k = (k + 1) % f.q.size();
  }
  benchmark::DoNotOptimize(sink);
  state.counters["model_queries"] = 5;
  reportPercentiles(state, "model", samples);
}
BENCHMARK(BM_ArmModelQueriesPerTick);

// The law alone, on model quantities computed beforehand.
void BM_CartesianImpedanceLaw(benchmark::State& state) {
  Fixture& f = fixture();
  std::unique_ptr<at::plant::ArmModel> model = f.model->clone();
  std::vector<at::control::CartesianImpedanceInput> inputs(256);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::size_t k = i * 13 % f.q.size();
    at::control::CartesianImpedanceInput& in = inputs[i];
    model->setState(f.q[k], f.qd[k], false);
    model->zeroJacobian(in.jacobian);
    model->massMatrix(in.mass);
    const Eigen::Isometry3d pose = model->tipPose();
    in.q_rad = f.q[k];
    in.qd_rad_per_s = f.qd[k];
    in.position_m = pose.translation();
    in.orientation = Eigen::Quaterniond(pose.linear());
    in.goal_position_m = in.position_m + Eigen::Vector3d(0.01, 0.0, 0.0);
    in.goal_orientation = in.orientation;
    in.goal_twist << 0.1, 0.0, 0.0, 0.0, 0.1, 0.0;
    in.goal_acceleration << 0.5, 0.0, 0.0, 0.0, 0.0, 0.2;
    in.nullspace_goal_rad = kHome;
  }
  at::control::CartesianImpedance law;
  at::control::CartesianImpedanceGains gains;
  gains.translational_stiffness_n_per_m = 2000.0;
  gains.rotational_stiffness_nm_per_rad = 100.0;
  gains.nullspace_stiffness_nm_per_rad = 5.0;
  std::vector<double> samples;
  samples.reserve(4000000);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const bool ok = law.compute(inputs[i], gains);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(ok);
    samples.push_back(microseconds(t0, t1));
    i = (i + 1) % inputs.size();
  }
  reportPercentiles(state, "law", samples);
}
BENCHMARK(BM_CartesianImpedanceLaw);

// The full tick, following a moving command (after the 3 s fade).
void BM_AvatarArmControllerTick(benchmark::State& state) {
  Fixture& f = fixture();
  at::control::AvatarArmParameters p;
  p.pose_torso_base = f.pose_torso_base;
  p.nullspace_posture_rad = kHome;
  at::control::AvatarArmController controller(*f.model, p);
  at::plant::RobotState robot;
  robot.mode = at::plant::ArmMode::kMoving;
  at::control::PoseCommand command;
  command.frame_id = at::control::FixedName("torso");
  command.publisher_id = at::control::FixedName("/operator");
  command.publisher_count = 1;
  at::control::ForceTorqueSample sample;
  sample.wrench_in_sensor << 1.0, -2.0, 9.0, 0.1, 0.05, 0.0;
  std::int64_t tick = 0;
  const auto one_tick = [&] {
    const std::size_t k = static_cast<std::size_t>(tick) % f.q.size();
    robot.stamp_ns = 1000000000 + tick * 1000000;
    robot.q_rad = f.q[k];
    robot.qd_rad_per_s = f.qd[k];
    command.position_torso_hand_m = f.command_in_torso[k].translation();
    command.orientation_torso_hand = Eigen::Quaterniond(f.command_in_torso[k].linear());
    command.stamp_ns = robot.stamp_ns;
    command.sequence = static_cast<std::uint64_t>(tick) + 1;
    controller.submitCommand(command);
    if (tick % 2 == 0) {
      sample.stamp_ns = robot.stamp_ns;
      controller.submitForceTorque(sample);
    }
    ++tick;
    return controller.update(robot).tau_nm[0];
  };
  double sink = 0.0;
  while (controller.state() != at::control::AvatarArmState::kFollowing)
    sink += one_tick();
  std::vector<double> samples;
  samples.reserve(4000000);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    sink += one_tick();
    const auto t1 = Clock::now();
    samples.push_back(microseconds(t0, t1));
  }
  benchmark::DoNotOptimize(sink);
  if (controller.state() != at::control::AvatarArmState::kFollowing) {
    state.SkipWithError("the controller left the following state");
  }
  state.counters["model_queries"] = controller.diagnostics().model_queries_per_tick;
  reportPercentiles(state, "tick", samples);
}
BENCHMARK(BM_AvatarArmControllerTick);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const auto& m = medians();
  const auto tick = m.find("tick");
  const auto model = m.find("model");
  const auto law = m.find("law");
  if (tick != m.end() && model != m.end() && law != m.end()) {
    std::printf(
        "summary: controller tick median %.2f us (goal < 10 us) = model queries %.2f us "
        "(%.0f %%) + law %.2f us + the rest %.2f us\n",
        medianOf(tick->second.values), medianOf(model->second.values),
        100.0 * medianOf(model->second.values) / medianOf(tick->second.values),
        medianOf(law->second.values),
        medianOf(tick->second.values) - medianOf(model->second.values) -
            medianOf(law->second.values));
  }
  return 0;
}
