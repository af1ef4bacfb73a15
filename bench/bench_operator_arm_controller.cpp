// One operator arm controller tick with every term of Eq. (1): the operator model query, the
// operator limit avoidance, tau_cmd, force feedback with f_diff, the oscillation observer (three
// sliding DFTs), the predictive avatar model (IK warm-started from the avatar joints of 100 ms ago,
// filtered derivative, avatar limit avoidance, damped (J_A^T)^+ mapping), null space, Coriolis.
// Reference in the same run: the operator ArmModel's per-tick query alone (setState, body
// Jacobian, tip pose, Coriolis), and the IK alone.
//
// Each benchmark times every iteration and reports the median and the 99th percentile [us].
// Run: build-<name>/devel/lib/avatar_telemanip/bench_operator_arm_controller (or under
// build-<name>/), e.g. with --benchmark_repetitions=3.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "avatar_telemanip/control/operator_arm_controller.h"
#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"

namespace at = avatar_telemanip;

namespace {

std::string urdfDir() {
  const char* env = std::getenv("AVATAR_TELEMANIP_URDF_DIR");
  return env != nullptr ? std::string(env) : std::string(AVATAR_TELEMANIP_URDF_DIR);
}

const at::Vector7d kHome = (at::Vector7d() << 0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0).finished();
constexpr int kTrajectoryTicks = 4000;
constexpr int kAvatarLagTicks = 100;

struct Fixture {
  std::unique_ptr<at::plant::ArmModel> op;
  std::unique_ptr<at::plant::ArmModel> av;
  Eigen::Isometry3d pose_torso_op_base;
  Eigen::Isometry3d pose_torso_av_base;
  std::vector<at::Vector7d> q;  // operator joint trajectory
  std::vector<at::Vector7d> qd;
  std::vector<at::Vector7d> avatar_q;  // the avatar arm following the operator's hand pose

  Fixture() {
    const std::string dir = urdfDir();
    op = std::make_unique<at::plant::ArmModel>(at::plant::ArmModel::fromFile(
        dir + "/operator.urdf", "operator/left/link0", "operator/left/hand"));
    av = std::make_unique<at::plant::ArmModel>(at::plant::ArmModel::fromFile(
        dir + "/avatar.urdf", "avatar/left/link0", "avatar/left/hand"));
    const at::plant::ArmModel op_torso = at::plant::ArmModel::fromFile(
        dir + "/operator.urdf", "operator/torso", "operator/left/hand");
    pose_torso_op_base = op_torso.linkPose(op_torso.linkIndex("operator/left/link0"));
    const at::plant::ArmModel av_torso =
        at::plant::ArmModel::fromFile(dir + "/avatar.urdf", "avatar/torso", "avatar/left/hand");
    pose_torso_av_base = av_torso.linkPose(av_torso.linkIndex("avatar/left/link0"));
    // A brisk operator motion: joints 1, 2, 4, 6 swing at 0.3-0.5 Hz.
    for (int k = 0; k < kTrajectoryTicks; ++k) {
      const double t = k * at::kControlPeriodS;
      at::Vector7d a = at::Vector7d::Zero(), w = at::Vector7d::Zero();
      a << 0.5, 0.3, 0.0, 0.3, 0.0, 0.2, 0.0;
      w << 0.4, 0.3, 0.0, 0.5, 0.0, 0.35, 0.0;
      at::Vector7d qk = kHome, qdk = at::Vector7d::Zero();
      for (int i = 0; i < 7; ++i) {
        qk[i] += a[i] * std::sin(2.0 * M_PI * w[i] * t);
        qdk[i] = a[i] * 2.0 * M_PI * w[i] * std::cos(2.0 * M_PI * w[i] * t);
      }
      q.push_back(qk);
      qd.push_back(qdk);
    }
    // The avatar joints that reach each operator hand pose (chained IK, as an arm that moves
    // continuously).
    std::unique_ptr<at::plant::ArmModel> fk = op->clone();
    at::plant::InverseKinematics ik(*av);
    Eigen::VectorXd seed = kHome, solution(7);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
    for (int k = 0; k < kTrajectoryTicks; ++k) {
      fk->setState(Eigen::VectorXd(q[k]), zero, false);
      const Eigen::Isometry3d goal_in_avatar_base =
          pose_torso_av_base.inverse() * pose_torso_op_base * fk->tipPose();
      ik.solve(goal_in_avatar_base, seed, solution);
      seed = solution;
      avatar_q.push_back(solution);
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void reportPercentiles(benchmark::State& state, std::vector<double>& samples_us) {
  if (samples_us.empty())
    return;
  std::sort(samples_us.begin(), samples_us.end());
  state.counters["median_us"] = samples_us[samples_us.size() / 2];
  state.counters["p99_us"] = samples_us[static_cast<std::size_t>(0.99 * (samples_us.size() - 1))];
  state.counters["max_us"] = samples_us.back();
}

using Clock = std::chrono::steady_clock;
double microseconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// The full tick, as the nodelet runs it: hand over the newest avatar feedback, then update().
void BM_OperatorTickAllTerms(benchmark::State& state) {
  Fixture& f = fixture();
  at::control::OperatorArmControllerParams params;
  params.null_space_q_rad = kHome;
  at::control::OperatorArmController controller(*f.op, f.pose_torso_op_base, *f.av,
                                                f.pose_torso_av_base, kHome, params);
  std::vector<double> samples;
  samples.reserve(2000000);
  at::control::OperatorRobotState robot;
  robot.mode = at::plant::ArmMode::kMoving;
  robot.ft_wrench_in_hand << 4.0, -2.0, 3.0, 0.2, 0.1, -0.1;
  at::control::AvatarFeedback feedback;
  feedback.frame_id = at::control::FixedName("hand");
  feedback.sensor_wrench_in_hand << 1.0, 2.0, 8.0, 0.1, 0.0, 0.05;
  feedback.panda_wrench_in_hand << 1.5, 2.0, 11.0, 0.3, 0.1, 0.0;
  std::int64_t tick = 0;
  double work = 0.0;
  for (auto _ : state) {
    const int k = static_cast<int>(tick % kTrajectoryTicks);
    robot.stamp_ns = tick * 1000000;
    robot.q_rad = f.q[k];
    robot.qd_rad_per_s = f.qd[k];
    // The avatar's joints: where the avatar arm was for the operator's pose 100 ms ago.
    feedback.sequence = static_cast<std::uint64_t>(tick + 1);
    feedback.q_rad = f.avatar_q[std::max(0, k - kAvatarLagTicks)];
    const Clock::time_point t0 = Clock::now();
    controller.submitFeedback(feedback);
    const at::control::OperatorArmOutput& out = controller.update(robot);
    const Clock::time_point t1 = Clock::now();
    benchmark::DoNotOptimize(out.tau_nm.data());
    work += out.tau_nm[0];
    samples.push_back(microseconds(t0, t1));
    ++tick;
  }
  benchmark::DoNotOptimize(work);
  reportPercentiles(state, samples);
  const at::control::OperatorArmTelemetry& tm = controller.output().telemetry;
  state.counters["ik_iterations_last"] = tm.ik_iterations;
  state.counters["ik_not_converged"] = static_cast<double>(tm.ik_not_converged);
}
BENCHMARK(BM_OperatorTickAllTerms)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// Reference: the operator ArmModel's per-tick query alone.
void BM_ReferenceArmModelQuery(benchmark::State& state) {
  Fixture& f = fixture();
  std::unique_ptr<at::plant::ArmModel> model = f.op->clone();
  Eigen::VectorXd q(7), qd(7), coriolis(7);
  Eigen::MatrixXd jacobian(6, 7);
  std::vector<double> samples;
  samples.reserve(2000000);
  std::int64_t tick = 0;
  for (auto _ : state) {
    const int k = static_cast<int>(tick % kTrajectoryTicks);
    q = f.q[k];
    qd = f.qd[k];
    const Clock::time_point t0 = Clock::now();
    model->setState(q, qd, false);
    model->bodyJacobian(jacobian);
    const Eigen::Isometry3d pose = model->tipPose();
    model->coriolisTorques(coriolis);
    const Clock::time_point t1 = Clock::now();
    benchmark::DoNotOptimize(pose.data());
    benchmark::DoNotOptimize(coriolis.data());
    samples.push_back(microseconds(t0, t1));
    ++tick;
  }
  reportPercentiles(state, samples);
}
BENCHMARK(BM_ReferenceArmModelQuery)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// Reference: the avatar IK alone, as the predictive model calls it (same goals, seeds 100 ms
// behind).
void BM_ReferenceAvatarIk(benchmark::State& state) {
  Fixture& f = fixture();
  at::control::PredictiveAvatarModelParams p;
  at::plant::IkOptions options;
  options.position_tolerance_m = p.ik_position_tolerance_m;
  options.orientation_tolerance_rad = p.ik_orientation_tolerance_rad;
  options.max_iterations = p.ik_max_iterations;
  options.max_restarts = 0;
  at::plant::InverseKinematics ik(*f.av, options);
  std::vector<Eigen::Isometry3d> goals;
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
  std::unique_ptr<at::plant::ArmModel> op_fk = f.op->clone();
  for (int k = 0; k < kTrajectoryTicks; ++k) {
    op_fk->setState(Eigen::VectorXd(f.q[k]), zero, false);
    goals.push_back(f.pose_torso_av_base.inverse() * f.pose_torso_op_base * op_fk->tipPose());
  }
  Eigen::VectorXd seed(7), q_out(7);
  std::vector<double> samples;
  samples.reserve(2000000);
  std::int64_t tick = 0;
  for (auto _ : state) {
    const int k = static_cast<int>(tick % kTrajectoryTicks);
    seed = f.avatar_q[std::max(0, k - kAvatarLagTicks)];
    const Clock::time_point t0 = Clock::now();
    const at::plant::IkResult r = ik.solve(goals[k], seed, q_out);
    const Clock::time_point t1 = Clock::now();
    benchmark::DoNotOptimize(r.iterations);
    samples.push_back(microseconds(t0, t1));
    ++tick;
  }
  reportPercentiles(state, samples);
}
BENCHMARK(BM_ReferenceAvatarIk)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
