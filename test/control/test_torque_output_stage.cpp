// The output stage and the recovery policy both arm controllers share: clamp, step limit,
// non-finite guard, the decaying hold of a fault, and when a reflex stop's recovery is asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "avatar_telemanip/control/reflex_recovery.h"
#include "avatar_telemanip/control/torque_output_stage.h"

namespace avatar_telemanip {
namespace control {
namespace {

const Vector7d kLimits = (Vector7d() << 87, 87, 87, 87, 12, 12, 12).finished();  // [Nm]

TEST(TorqueOutputStage, ClampsToTheEffortLimitsAndStepsAtMostMaxStepPerTick) {
  TorqueOutputStage stage(kLimits, 1.0, 0.5, 0.001);
  const Vector7d target = Vector7d::Constant(100.0);
  int ticks = 0;
  while (stage.output() != target.cwiseMin(kLimits) && ticks < 200) {
    const Vector7d before = stage.output();
    stage.apply(target);
    EXPECT_LE((stage.output() - before).cwiseAbs().maxCoeff(), 1.0 + 1e-12);
    ++ticks;
  }
  EXPECT_EQ(ticks, 87);  // 87 Nm at 1 Nm per tick; the wrist joints stop at 12 Nm
  EXPECT_EQ(stage.output()[4], 12.0);
  // The last of the 87 steps is exactly 1 Nm: not cut.
  EXPECT_EQ(stage.limitedTicks(), 86u);
  stage.apply(target);
  EXPECT_EQ(stage.limitedTicks(), 86u);  // at the limit: nothing cut any more
}

TEST(TorqueOutputStage, ANonFiniteComponentKeepsThatJointsTorque) {
  TorqueOutputStage stage(kLimits, 1.0, 0.5, 0.001);
  stage.apply(Vector7d::Constant(0.5));
  Vector7d target = Vector7d::Constant(0.7);
  target[2] = std::numeric_limits<double>::quiet_NaN();
  target[5] = std::numeric_limits<double>::infinity();
  stage.apply(target);
  EXPECT_TRUE(stage.output().allFinite());
  EXPECT_EQ(stage.output()[2], 0.5);
  EXPECT_EQ(stage.output()[5], 0.5);
  EXPECT_EQ(stage.output()[0], 0.7);
}

TEST(TorqueOutputStage, AFaultHoldsTheLastTorqueAndDecaysItToZeroOverTheDecayTime) {
  TorqueOutputStage stage(kLimits, 1.0, 0.5, 0.001);  // 500 ticks of decay
  stage.apply(Vector7d::Constant(0.8));
  stage.hold();
  EXPECT_TRUE(stage.inFault());
  EXPECT_NEAR(stage.output()[0], 0.8 * (1.0 - 1.0 / 500.0), 1e-12);
  for (int k = 1; k < 250; ++k)
    stage.hold();
  EXPECT_NEAR(stage.output()[0], 0.4, 1e-12);  // half way
  for (int k = 0; k < 250; ++k)
    stage.hold();
  EXPECT_EQ(stage.output()[0], 0.0);
  stage.apply(Vector7d::Constant(0.3));  // the fault ends with the next good tick
  EXPECT_FALSE(stage.inFault());
  EXPECT_EQ(stage.output()[0], 0.3);
  stage.reset();
  EXPECT_EQ(stage.output(), Vector7d::Zero());
  EXPECT_THROW(TorqueOutputStage(kLimits, 0.0, 0.5, 0.001), std::invalid_argument);
  EXPECT_THROW(TorqueOutputStage(-kLimits, 1.0, 0.5, 0.001), std::invalid_argument);
}

TEST(ReflexRecovery, AsksAfterTheWaitThenEveryRetryWhileTheStopLasts) {
  ReflexRecovery recovery(1.0, 0.5);
  recovery.begin(3'000'000'000);
  std::vector<std::int64_t> requests_ms;
  for (std::int64_t ms = 3000; ms <= 5200; ++ms)
    if (recovery.due(ms * 1'000'000))
      requests_ms.push_back(ms);
  EXPECT_EQ(requests_ms, (std::vector<std::int64_t>{4000, 4500, 5000}));
  recovery.begin(6'000'000'000);  // a new stop waits again
  EXPECT_FALSE(recovery.due(6'999'000'000));
  EXPECT_TRUE(recovery.due(7'000'000'000));
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
