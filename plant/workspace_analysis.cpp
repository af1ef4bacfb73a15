#include "avatar_telemanip/plant/workspace_analysis.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace avatar_telemanip {
namespace plant {

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d rotationFromRpy(const Eigen::Vector3d& rpy_rad) {
  return (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll), pitch in [-pi/2, pi/2].
Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& r) {
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  double roll = 0.0;
  double yaw = 0.0;
  if (std::hypot(r(0, 0), r(1, 0)) > 1e-9) {
    roll = std::atan2(r(2, 1), r(2, 2));
    yaw = std::atan2(r(1, 0), r(0, 0));
  } else {  // gimbal lock: put everything into yaw
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  return Eigen::Vector3d(roll, pitch, yaw);
}

// Radical inverse of i in the given prime base (Halton sequence), with a per-dimension digit
// permutation offset so that different seeds give different, still well-spread, point sets.
double halton(std::uint64_t i, int base, std::uint64_t scramble) {
  double f = 1.0;
  double r = 0.0;
  std::uint64_t n = i;
  while (n > 0) {
    f /= base;
    const std::uint64_t digit = (n % base + scramble) % base;
    r += f * static_cast<double>(digit);
    n /= base;
  }
  return r;
}

std::uint64_t splitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Uniform rotation from three numbers in [0, 1) (Shoemake, "Uniform random rotations", 1992).
Eigen::Quaterniond uniformRotation(double u1, double u2, double u3) {
  const double a = std::sqrt(1.0 - u1);
  const double b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2),
                            a * std::cos(2.0 * kPi * u2), b * std::sin(2.0 * kPi * u3));
}

void require(bool ok, const char* name, const char* range) {
  if (!ok) {
    throw std::invalid_argument(std::string("WorkspaceAnalysisOptions: ") + name + " must be " +
                                range);
  }
}

}  // namespace

// ------------------------------------------------------------------------------- MountPose

Eigen::Isometry3d MountPose::poseTorsoBase() const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotationFromRpy(rpy_rad);
  pose.translation() = position_m;
  return pose;
}

MountPose MountPose::fromPoseTorsoBase(const Eigen::Isometry3d& pose_torso_base) {
  MountPose mount;
  mount.position_m = pose_torso_base.translation();
  mount.rpy_rad = rpyFromRotation(pose_torso_base.linear());
  return mount;
}

MountPose MountPose::mirroredLeftRight() const {
  MountPose mirrored;
  mirrored.position_m = Eigen::Vector3d(position_m.x(), -position_m.y(), position_m.z());
  mirrored.rpy_rad = Eigen::Vector3d(-rpy_rad.x(), rpy_rad.y(), -rpy_rad.z());
  return mirrored;
}

// ------------------------------------------------------------------------ options, results

IkOptions WorkspaceAnalysisOptions::reachabilityIk() {
  IkOptions ik;
  ik.position_tolerance_m = 1e-5;
  ik.orientation_tolerance_rad = 1e-4;
  ik.max_iterations = 60;
  ik.max_restarts = 200;
  ik.min_singular_value = 0.05;
  return ik;
}

void WorkspaceAnalysisOptions::validate() const {
  require(threads >= 1 && threads <= 256, "threads", "in [1, 256]");
  require(final_ik.max_restarts >= 0, "final_ik.max_restarts", ">= 0");
  require(final_ik.max_iterations >= 1, "final_ik.max_iterations", ">= 1");
  require(std::isfinite(final_ik.min_singular_value) && final_ik.min_singular_value >= 0.0,
          "final_ik.min_singular_value", "finite and >= 0");
  require(std::isfinite(final_ik.position_tolerance_m) && final_ik.position_tolerance_m > 0.0,
          "final_ik.position_tolerance_m", "finite and > 0");
  require(
      std::isfinite(final_ik.orientation_tolerance_rad) && final_ik.orientation_tolerance_rad > 0.0,
      "final_ik.orientation_tolerance_rad", "finite and > 0");
  require(search_restarts >= 0 && search_restarts <= final_ik.max_restarts, "search_restarts",
          "in [0, final_ik.max_restarts]");
  require(search_iterations >= 1, "search_iterations", ">= 1");
  require(coarse_candidates >= 0, "coarse_candidates", ">= 0");
  require(coarse_pose_stride >= 1, "coarse_pose_stride", ">= 1");
  require(refine_starts >= 1, "refine_starts", ">= 1");
  require(refine_pose_stride >= 1, "refine_pose_stride", ">= 1");
  require(std::isfinite(initial_step_m) && initial_step_m > 0.0, "initial_step_m",
          "finite and > 0");
  require(std::isfinite(initial_step_rad) && initial_step_rad > 0.0, "initial_step_rad",
          "finite and > 0");
  require(std::isfinite(final_step_m) && final_step_m > 0.0 && final_step_m <= initial_step_m,
          "final_step_m", "in (0, initial_step_m]");
  require(
      std::isfinite(final_step_rad) && final_step_rad > 0.0 && final_step_rad <= initial_step_rad,
      "final_step_rad", "in (0, initial_step_rad]");
  require(max_refine_evaluations >= 0, "max_refine_evaluations", ">= 0");
}

bool MountSearchSpace::contains(const MountPose& mount) const {
  for (int i = 0; i < 3; ++i) {
    if (!(mount.position_m[i] >= position_min_m[i] && mount.position_m[i] <= position_max_m[i])) {
      return false;
    }
  }
  return !admissible || admissible(mount);
}

int ReachabilityResult::reachedCount() const {
  return static_cast<int>(std::count(reached.begin(), reached.end(), 1));
}

int ReachabilityResult::missedCount() const {
  return static_cast<int>(reached.size()) - reachedCount();
}

double ReachabilityResult::reachedPercent() const {
  return reached.empty() ? 0.0 : 100.0 * reachedCount() / static_cast<double>(reached.size());
}

// ------------------------------------------------------------------------------------ Impl

struct WorkspaceAnalysis::Impl {
  struct Worker {
    std::unique_ptr<InverseKinematics> ik;  // each with its own chain kinematics
    Eigen::VectorXd q;
    Eigen::VectorXd q_previous;
  };

  WorkspaceAnalysisOptions options;
  std::unique_ptr<ArmModel> model;  // for the reach bound
  IkOptions search_ik;
  std::vector<Worker> workers;
  double reach_bound_m = std::numeric_limits<double>::infinity();
  Eigen::Vector3d first_joint_in_base = Eigen::Vector3d::Zero();

  // Runs task(worker, item) for item in [0, count) on all workers.
  template <typename Task>
  void parallelFor(int count, Task task) {
    std::atomic<int> next{0};
    auto run = [&](Worker& worker) {
      for (int item = next++; item < count; item = next++)
        task(worker, item);
    };
    const int used = std::min<int>(static_cast<int>(workers.size()), std::max(count, 1));
    std::vector<std::thread> threads;
    for (int t = 1; t < used; ++t)
      threads.emplace_back(run, std::ref(workers[t]));
    run(workers[0]);
    for (auto& thread : threads)
      thread.join();
  }

  bool outOfReach(const Eigen::Isometry3d& goal_in_base) const {
    return (goal_in_base.translation() - first_joint_in_base).norm() > reach_bound_m;
  }

  // The singularity margin for warm-started solutions (solveCold applies it itself). The IK
  // keeps its solutions within the joint limits.
  bool singularValueOk(Worker& w, const Eigen::VectorXd& q) const {
    return options.final_ik.min_singular_value <= 0.0 ||
           w.ik->minSingularValue(q) >= options.final_ik.min_singular_value;
  }

  std::uint64_t restartSeed(int pose_index) const {
    return splitMix64(options.seed * 1000003ULL + static_cast<std::uint64_t>(pose_index));
  }

  // The exact test of one pose (cold start with the full budget).
  bool reachedExact(Worker& w, const Eigen::Isometry3d& goal_in_base, int pose_index) {
    if (outOfReach(goal_in_base))
      return false;
    return w.ik->solveCold(goal_in_base, restartSeed(pose_index), w.q).converged;
  }

  // The search's count of one mount over a subset of poses: warm start from the last solution,
  // then a cold start with few restarts. Returns the number of misses, or max_misses + 1 as
  // soon as the mount misses more than max_misses poses.
  int missesFast(Worker& w,
                 const MountPose& mount,
                 const std::vector<Eigen::Isometry3d>& poses,
                 const std::vector<int>& subset,
                 int max_misses) {
    const Eigen::Isometry3d pose_base_torso = mount.poseTorsoBase().inverse();
    bool have_previous = false;
    int misses = 0;
    for (int index : subset) {
      const Eigen::Isometry3d goal_in_base = pose_base_torso * poses[index];
      bool reached = false;
      if (!outOfReach(goal_in_base)) {
        if (have_previous) {
          const IkResult warm = w.ik->solve(goal_in_base, w.q_previous, w.q);
          reached = warm.converged && singularValueOk(w, w.q);
        }
        if (!reached) {
          reached = w.ik->solveCold(goal_in_base, restartSeed(index), w.q).converged;
        }
      }
      if (reached) {
        w.q_previous = w.q;
        have_previous = true;
      } else if (++misses > max_misses) {
        return max_misses + 1;
      }
    }
    return misses;
  }

  void computeReachBound();
};

// The tip's distance from a point P fixed in the base is bounded by a sum of distances between
// points of the chain that stay constant over every configuration. The distance from P to a link
// origin o_b is constant when every joint that moves o_b relative to P's link turns about an axis
// through P (a revolute joint's child origin lies on its own axis, so the joint creating link b
// never counts). Greedy: from the last link origin fixed in the base, jump to the farthest link
// origin at a constant distance, and repeat up to the tip. Checked at two configurations so that
// an axis crossing P by coincidence of one configuration does not count.
void WorkspaceAnalysis::Impl::computeReachBound() {
  ArmModel& model = *this->model;
  const int dof = model.dof();
  for (const auto& joint : model.joints()) {
    if (joint.type == JointDescription::Type::kPrismatic)
      return;  // no bound: infinity
  }
  const int links = static_cast<int>(model.linkNames().size());
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(dof);
  // Two configurations inside the limits, away from any special alignment.
  std::vector<Eigen::VectorXd> configurations;
  for (std::uint64_t c = 0; c < 2; ++c) {
    Eigen::VectorXd q(dof);
    for (int j = 0; j < dof; ++j) {
      const double lo = std::max(model.lowerLimits()[j], -kPi);
      const double hi = std::min(model.upperLimits()[j], kPi);
      const double u = 0.1 + 0.8 * static_cast<double>(splitMix64(7 * c + j) >> 11) * 0x1.0p-53;
      q[j] = lo + u * (hi - lo);
    }
    configurations.push_back(q);
  }
  const double eps = 1e-9;
  Eigen::MatrixXd jac(6, dof);
  // Origin of a link in the base frame at the current state.
  auto origin = [&](int link) -> Eigen::Vector3d { return model.linkPose(link).translation(); };
  // Does some joint move the origin of link?
  auto originMoves = [&](int link, int joint) {
    model.linkJacobian(link, Eigen::Vector3d::Zero(), jac);
    return jac.col(joint).head<3>().norm() > eps;
  };
  // Velocity of the point P (given in base) fixed on link, due to joint.
  auto pointMoves = [&](int link, const Eigen::Vector3d& point_in_base, int joint) {
    const Eigen::Isometry3d pose = model.linkPose(link);
    model.linkJacobian(link, pose.inverse() * point_in_base, jac);
    return jac.col(joint).head<3>().norm() > eps;
  };
  // Joints that move a link at all (the link frame's twist).
  auto movesLink = [&](int link, int joint) {
    model.linkJacobian(link, Eigen::Vector3d::Zero(), jac);
    return jac.col(joint).norm() > eps;
  };

  auto constantDistance = [&](int a, int b) {
    for (const auto& q : configurations) {
      if (model.setState(q, qd, true) != StateStatus::kOk)
        return false;
      const Eigen::Vector3d p = origin(a);
      for (int j = 0; j < dof; ++j) {
        if (movesLink(a, j))
          continue;  // moves P and o_b together
        if (originMoves(b, j) && pointMoves(b, p, j))
          return false;
      }
    }
    return true;
  };

  // Pivot: the last link whose origin no joint moves.
  if (model.setState(configurations[0], qd, true) != StateStatus::kOk)
    return;
  int pivot = 0;
  for (int link = 1; link < links; ++link) {
    bool fixed = true;
    for (int j = 0; j < dof && fixed; ++j)
      fixed = !originMoves(link, j);
    if (!fixed)
      break;
    pivot = link;
  }
  first_joint_in_base = origin(pivot);
  double bound = 0.0;
  int a = pivot;
  while (a < links - 1) {
    int b = a + 1;
    while (b + 1 < links && constantDistance(a, b + 1))
      ++b;
    model.setState(configurations[0], qd, true);
    bound += (origin(b) - origin(a)).norm();
    a = b;
  }
  reach_bound_m = bound + 1e-6;
}

// ------------------------------------------------------------------------ WorkspaceAnalysis

WorkspaceAnalysis::WorkspaceAnalysis(const ArmModel& arm, const WorkspaceAnalysisOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  impl_->options = options;
  impl_->search_ik = options.final_ik;
  impl_->search_ik.max_restarts = options.search_restarts;
  impl_->search_ik.max_iterations = options.search_iterations;
  impl_->model = arm.clone();
  impl_->workers.resize(options.threads);
  for (auto& w : impl_->workers) {
    w.ik = std::make_unique<InverseKinematics>(arm, options.final_ik);
    w.q = Eigen::VectorXd::Zero(arm.dof());
    w.q_previous = Eigen::VectorXd::Zero(arm.dof());
  }
  impl_->computeReachBound();
}

WorkspaceAnalysis::~WorkspaceAnalysis() = default;

const WorkspaceAnalysisOptions& WorkspaceAnalysis::options() const {
  return impl_->options;
}

double WorkspaceAnalysis::reachBoundM() const {
  return impl_->reach_bound_m;
}

const Eigen::Vector3d& WorkspaceAnalysis::firstJointInBase() const {
  return impl_->first_joint_in_base;
}

ReachabilityResult WorkspaceAnalysis::evaluate(const MountPose& mount,
                                               const std::vector<Eigen::Isometry3d>& poses) {
  for (auto& w : impl_->workers)
    w.ik->setOptions(impl_->options.final_ik);
  const Eigen::Isometry3d pose_base_torso = mount.poseTorsoBase().inverse();
  ReachabilityResult result;
  result.reached.assign(poses.size(), 0);
  impl_->parallelFor(static_cast<int>(poses.size()), [&](Impl::Worker& w, int index) {
    result.reached[index] = impl_->reachedExact(w, pose_base_torso * poses[index], index) ? 1 : 0;
  });
  return result;
}

MountSearchResult WorkspaceAnalysis::optimise(const std::vector<Eigen::Isometry3d>& poses,
                                              const MountSearchSpace& space,
                                              const std::vector<MountPose>& starts) {
  const WorkspaceAnalysisOptions& o = impl_->options;
  for (auto& w : impl_->workers)
    w.ik->setOptions(impl_->search_ik);
  MountSearchResult result;
  auto clock = std::chrono::steady_clock::now();
  auto lap = [&clock]() {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - clock).count();
    clock = now;
    return seconds;
  };

  auto subsetOf = [&](int stride) {
    std::vector<int> subset;
    for (int i = 0; i < static_cast<int>(poses.size()); i += stride)
      subset.push_back(i);
    return subset;
  };

  // ---- coarse stage: the starts and quasi-random mounts, the best refine_starts kept.
  std::vector<MountPose> candidates;
  for (const auto& start : starts) {
    if (space.contains(start))
      candidates.push_back(start);
  }
  const std::uint64_t scramble = splitMix64(o.seed);
  const int primes[6] = {2, 3, 5, 7, 11, 13};
  std::uint64_t index = 1;
  const std::uint64_t max_tries = 1000ULL * static_cast<std::uint64_t>(o.coarse_candidates) + 1000;
  int drawn = 0;
  while (drawn < o.coarse_candidates && index < max_tries) {
    double u[6];
    for (int d = 0; d < 6; ++d)
      u[d] = halton(index, primes[d], (scramble >> (8 * d)) % primes[d]);
    ++index;
    Eigen::Quaterniond rotation = space.rotation_centre * uniformRotation(u[3], u[4], u[5]);
    if (Eigen::AngleAxisd(space.rotation_centre.inverse() * rotation).angle() >
        space.max_rotation_rad) {
      continue;
    }
    MountPose mount;
    for (int i = 0; i < 3; ++i) {
      mount.position_m[i] =
          space.position_min_m[i] + u[i] * (space.position_max_m[i] - space.position_min_m[i]);
    }
    mount.rpy_rad = rpyFromRotation(rotation.normalized().toRotationMatrix());
    if (!space.contains(mount))
      continue;
    candidates.push_back(mount);
    ++drawn;
  }
  if (candidates.empty()) {
    throw std::invalid_argument("WorkspaceAnalysis::optimise: the search space admits no mount");
  }

  const std::vector<int> coarse = subsetOf(o.coarse_pose_stride);
  result.coarse_subset = static_cast<int>(coarse.size());
  const int keep = std::min<int>(o.refine_starts, static_cast<int>(candidates.size()));
  std::vector<int> coarse_misses(candidates.size(), std::numeric_limits<int>::max());
  std::mutex mutex;
  std::vector<int> best_misses;  // sorted, at most keep entries
  impl_->parallelFor(static_cast<int>(candidates.size()), [&](Impl::Worker& w, int c) {
    int bound;
    {
      std::lock_guard<std::mutex> lock(mutex);
      bound = static_cast<int>(best_misses.size()) < keep ? static_cast<int>(coarse.size())
                                                          : best_misses.back();
    }
    const int misses = impl_->missesFast(w, candidates[c], poses, coarse, bound);
    std::lock_guard<std::mutex> lock(mutex);
    coarse_misses[c] = misses;
    if (misses <= bound) {
      best_misses.insert(std::upper_bound(best_misses.begin(), best_misses.end(), misses), misses);
      if (static_cast<int>(best_misses.size()) > keep)
        best_misses.pop_back();
    }
  });
  result.evaluations += static_cast<int>(candidates.size());
  std::vector<int> order(candidates.size());
  for (size_t i = 0; i < order.size(); ++i)
    order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return coarse_misses[a] < coarse_misses[b]; });
  result.coarse_reached = result.coarse_subset - coarse_misses[order[0]];
  result.coarse_s = lap();

  // ---- refinement: pattern search from each kept candidate on a larger subset.
  const std::vector<int> fine = subsetOf(o.refine_pose_stride);
  result.refine_subset = static_cast<int>(fine.size());
  const int fine_size = static_cast<int>(fine.size());
  std::vector<MountPose> finalists;
  int best_misses_fine = std::numeric_limits<int>::max();

  auto neighbour = [](const MountPose& m, int k, double step_m, double step_rad) {
    MountPose n = m;
    const int axis = (k / 2) % 3;
    const double sign = (k % 2) ? -1.0 : 1.0;
    if (k < 6) {
      n.position_m[axis] += sign * step_m;
    } else {  // turn the base about a torso axis through its own origin
      const Eigen::Matrix3d turned =
          Eigen::AngleAxisd(sign * step_rad, Eigen::Vector3d::Unit(axis)).toRotationMatrix() *
          rotationFromRpy(m.rpy_rad);
      n.rpy_rad = rpyFromRotation(turned);
    }
    return n;
  };

  for (int s = 0; s < keep; ++s) {
    MountPose current = candidates[order[s]];
    std::vector<int> current_misses(1);
    impl_->parallelFor(1, [&](Impl::Worker& w, int) {
      current_misses[0] = impl_->missesFast(w, current, poses, fine, fine_size);
    });
    int misses = current_misses[0];
    int evaluations = 1;
    double step_m = o.initial_step_m;
    double step_rad = o.initial_step_rad;
    while ((step_m >= o.final_step_m || step_rad >= o.final_step_rad) &&
           evaluations < o.max_refine_evaluations && misses > 0) {
      std::vector<MountPose> trial;
      for (int k = 0; k < 12; ++k) {
        if (k < 6 && step_m < o.final_step_m)
          continue;
        if (k >= 6 && step_rad < o.final_step_rad)
          continue;
        const MountPose n = neighbour(current, k, step_m, step_rad);
        if (space.contains(n))
          trial.push_back(n);
      }
      std::vector<int> trial_misses(trial.size(), std::numeric_limits<int>::max());
      int bound = misses - 1;  // only an improvement counts
      impl_->parallelFor(static_cast<int>(trial.size()), [&](Impl::Worker& w, int t) {
        int local_bound;
        {
          std::lock_guard<std::mutex> lock(mutex);
          local_bound = bound;
        }
        const int m = impl_->missesFast(w, trial[t], poses, fine, local_bound);
        std::lock_guard<std::mutex> lock(mutex);
        trial_misses[t] = m;
        if (m <= bound)
          bound = m;
      });
      evaluations += static_cast<int>(trial.size());
      int chosen = -1;
      for (size_t t = 0; t < trial.size(); ++t) {
        if (trial_misses[t] < misses && (chosen < 0 || trial_misses[t] < trial_misses[chosen])) {
          chosen = static_cast<int>(t);
        }
      }
      if (chosen >= 0) {
        current = trial[chosen];
        misses = trial_misses[chosen];
      } else {
        step_m *= 0.5;
        step_rad *= 0.5;
      }
    }
    result.evaluations += evaluations;
    finalists.push_back(current);
    best_misses_fine = std::min(best_misses_fine, misses);
  }
  result.refined_reached = fine_size - best_misses_fine;
  result.refine_s = lap();

  // ---- final choice: the exact count on every pose, among the refined mounts and the starts
  // (so the result never reaches fewer poses than a start, and a run from the result keeps it).
  for (const auto& start : starts) {
    if (space.contains(start))
      finalists.push_back(start);
  }
  for (auto& w : impl_->workers)
    w.ik->setOptions(o.final_ik);
  const int all = static_cast<int>(poses.size());
  int best_final_misses = all + 1;
  for (const auto& finalist : finalists) {
    // A finalist is dropped as soon as it misses more poses than the best one so far.
    const int bound = std::min(best_final_misses, all);
    const Eigen::Isometry3d pose_base_torso = finalist.poseTorsoBase().inverse();
    std::atomic<int> misses{0};
    impl_->parallelFor(all, [&](Impl::Worker& w, int index) {
      if (misses.load() > bound)
        return;
      if (!impl_->reachedExact(w, pose_base_torso * poses[index], index))
        ++misses;
    });
    ++result.evaluations;
    if (misses.load() < best_final_misses) {
      best_final_misses = misses.load();
      result.best = finalist;
    }
  }
  result.best_reached = all - best_final_misses;
  result.final_s = lap();
  return result;
}

}  // namespace plant
}  // namespace avatar_telemanip
