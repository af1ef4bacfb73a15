// The 1 kHz path allocates nothing: this binary counts every operator new (its own global
// replacement, which the Simbody, urdfdom and KDL libraries also call) around one tick of work.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "avatar_telemanip/plant/arm_model.h"
#include "avatar_telemanip/plant/inverse_kinematics.h"
#include "avatar_telemanip/plant/types.h"
#include "test_arm_model_urdfs.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size))
    return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size))
    return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace avatar_telemanip {
namespace plant {
namespace {

TEST(ArmModelRealtime, AllocationCounterSeesAllocations) {
  const long before = g_allocations.load();
  auto* p = new std::vector<double>(100);
  delete p;
  EXPECT_GE(g_allocations.load() - before, 2);
}

TEST(ArmModelRealtime, TickOfModelQueriesAllocatesNothing) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  Vector7d q, qd, qdd, tau;
  q << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.7;
  qd.setConstant(0.4);
  qdd.setConstant(-0.7);
  Jacobian6x7 j_zero, j_body, j_link;
  Matrix7d mass;
  Vector7d g, c;
  const int link4 = model.linkIndex("panda_link4");
  // One warm-up tick, then count over many ticks.
  ASSERT_EQ(model.setState(q, qd), StateStatus::kOk);
  const long before = g_allocations.load();
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    q(0) = 0.1 + 1e-3 * k;
    qd(2) = -0.2 + 1e-3 * k;
    if (model.setState(q, qd) != StateStatus::kOk)
      ++sink;
    const Eigen::Isometry3d pose = model.tipPose();
    const Eigen::Isometry3d pose4 = model.linkPose(link4);
    model.zeroJacobian(j_zero);
    model.bodyJacobian(j_body);
    model.linkJacobian(link4, Eigen::Vector3d(0.01, 0.02, 0.03), j_link);
    model.massMatrix(mass);
    model.gravityTorques(g);
    model.coriolisTorques(c);
    if (model.inverseDynamics(qdd, tau) != StateStatus::kOk)
      ++sink;
    // Refused input allocates nothing either.
    Vector7d bad = q;
    bad(1) = std::nan("");
    if (model.setState(bad, qd) != StateStatus::kNonFinite)
      ++sink;
    sink += pose.translation().x() + pose4.translation().y() + j_zero(0, 0) + j_body(1, 1) +
            j_link(2, 2) + mass(3, 3) + g(4) + c(5) + tau(6);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(ArmModelRealtime, WarmStartedIkAllocatesNothing) {
  ArmModel model(test::pandaUrdf(), "panda_link0", "panda_hand");
  InverseKinematics ik(model);
  Vector7d q, seed, solution;
  q << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.7;
  ASSERT_EQ(model.setState(q, Vector7d::Zero()), StateStatus::kOk);
  const Eigen::Isometry3d goal = model.tipPose();
  seed = q + Vector7d::Constant(0.01);
  ik.solve(goal, seed, solution);  // warm-up
  const long before = g_allocations.load();
  int converged = 0;
  for (int k = 0; k < 200; ++k) {
    seed(0) = q(0) + 1e-4 * k;
    converged += ik.solve(goal, seed, solution).converged ? 1 : 0;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(converged, 200);
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
