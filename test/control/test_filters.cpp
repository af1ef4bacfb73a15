// Low-pass filter, filtered derivative, rate limiter and smooth parameter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <stdexcept>

#include "allocation_counter.h"
#include "avatar_telemanip/plant/butterworth_filter.h"
#include "avatar_telemanip/control/low_pass_filter.h"
#include "avatar_telemanip/control/rate_limiter.h"
#include "avatar_telemanip/plant/types.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr double kPeriodS = 0.001;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Amplitude of the component at `frequency_hz` in y, fitted over whole samples n0 .. n0 + m - 1.
double fittedAmplitude(const std::vector<double>& y, double frequency_hz, int n0, int m) {
  std::complex<double> sum = 0.0;
  for (int n = n0; n < n0 + m; ++n) {
    sum += y[n] * std::polar(1.0, -2.0 * M_PI * frequency_hz * n * kPeriodS);
  }
  return 2.0 * std::abs(sum) / m;
}

TEST(LowPassFilter, StepResponseFollowsExactDiscretisationAndTimeConstant) {
  const double fc = 10.0;  // tau = 15.9 ms
  LowPassFilter<1> filter(fc, kPeriodS);
  filter.reset(Eigen::Matrix<double, 1, 1>(0.0));
  const double tau_s = 1.0 / (2.0 * M_PI * fc);
  int crossing_tick = -1;
  for (int n = 1; n <= 200; ++n) {
    const double y = filter.update(Eigen::Matrix<double, 1, 1>(1.0))[0];
    EXPECT_NEAR(y, 1.0 - std::exp(-n * kPeriodS / tau_s), 1e-12) << "tick " << n;
    if (crossing_tick < 0 && y >= 1.0 - std::exp(-1.0))
      crossing_tick = n;
  }
  // 63.2 % is reached at the first tick at or after tau = 15.9 ms.
  EXPECT_EQ(crossing_tick, 16);
  EXPECT_NEAR(filter.alpha(), 1.0 - std::exp(-2.0 * M_PI * fc * kPeriodS), 1e-15);
}

TEST(LowPassFilter, GainAtCutoffIsMinus3dBWithinTwoPercent) {
  const double fc = 15.0;  // the F/T sensor's cut-off
  LowPassFilter<3> filter(fc, kPeriodS);
  std::vector<double> y;
  const int n_total = 3000;
  for (int n = 0; n < n_total; ++n) {
    const double x = std::sin(2.0 * M_PI * fc * n * kPeriodS);
    y.push_back(filter.update(Eigen::Vector3d(x, 2.0 * x, -x))[1] / 2.0);
  }
  // Last 2000 samples = 30 whole periods, long after the transient (tau = 10.6 ms).
  const double gain = fittedAmplitude(y, fc, n_total - 2000, 2000);
  EXPECT_NEAR(gain, 1.0 / std::sqrt(2.0), 0.02 / std::sqrt(2.0));
  RecordProperty("gain_at_cutoff_db", std::to_string(20.0 * std::log10(gain)));
}

TEST(LowPassFilter, GainFollowsDiscreteTransferFunctionAcrossFrequencies) {
  const double fc = 15.0;
  for (const double f : {2.0, 15.0, 50.0, 150.0}) {
    LowPassFilter<1> filter(fc, kPeriodS);
    std::vector<double> y;
    for (int n = 0; n < 4000; ++n) {
      y.push_back(
          filter.update(Eigen::Matrix<double, 1, 1>(std::sin(2 * M_PI * f * n * kPeriodS)))[0]);
    }
    const double a = filter.alpha();
    const std::complex<double> z = std::polar(1.0, -2.0 * M_PI * f * kPeriodS);
    const double expected = a / std::abs(1.0 - (1.0 - a) * z);
    EXPECT_NEAR(fittedAmplitude(y, f, 2000, 2000), expected, 1e-3) << f << " Hz";
  }
}

TEST(LowPassFilter, FirstSampleInitialisesAndNonFiniteSamplesAreIgnored) {
  LowPassFilter<7> filter(5.0, kPeriodS);
  EXPECT_FALSE(filter.initialized());
  const Vector7d first = Vector7d::LinSpaced(1.0, 7.0);
  EXPECT_EQ(filter.update(first), first);  // no transient from zero
  Vector7d bad = first;
  bad[3] = kNaN;
  const Vector7d before = filter.value();
  EXPECT_EQ(filter.update(bad), before);
  EXPECT_EQ(filter.rejectedSamples(), 1u);
  EXPECT_TRUE(filter.value().allFinite());
}

TEST(LowPassFilter, InvalidCutoffOrPeriodThrowsNamingIt) {
  try {
    LowPassFilter<1> filter(-1.0, kPeriodS);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cutoff_hz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LowPassFilter<1>(10.0, 0.0), std::invalid_argument);
  EXPECT_THROW(LowPassFilter<1>(kNaN, kPeriodS), std::invalid_argument);
}

// The F/T sensor's filter: unit gain at rest, -3 dB at the cut-off (15 Hz at 1 kHz), -40 dB per
// decade above it; reset() settles at a value; a NaN sample is ignored.
TEST(ButterworthFilter, UnitDcGainMinus3dBAtCutoffAndSecondOrderRollOff) {
  auto amplitude = [](double f_hz) {
    plant::ButterworthFilter<3> filter(15.0, 0.001);
    double peak = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double x = std::sin(2.0 * M_PI * f_hz * k * 0.001);
      const double y = filter.update(Eigen::Vector3d::Constant(x)).x();
      if (k > 10000)
        peak = std::max(peak, std::abs(y));
    }
    return peak;
  };
  plant::ButterworthFilter<3> step(15.0, 0.001);
  for (int k = 0; k < 2000; ++k)
    step.update(Eigen::Vector3d(1.0, -2.0, 3.0));
  EXPECT_NEAR((step.value() - Eigen::Vector3d(1.0, -2.0, 3.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(20.0 * std::log10(amplitude(15.0)), -3.01, 0.05);
  const double decade = 20.0 * std::log10(amplitude(150.0) / amplitude(15.0));
  EXPECT_LT(decade, -30.0);
  plant::ButterworthFilter<3> settled(15.0, 0.001);
  settled.reset(Eigen::Vector3d(0.5, 0.5, 0.5));
  EXPECT_NEAR(settled.update(Eigen::Vector3d(0.5, 0.5, 0.5)).x(), 0.5, 1e-15);
  const Eigen::Vector3d held = settled.value();
  settled.update(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
  EXPECT_EQ(settled.value(), held);
  EXPECT_EQ(settled.rejectedSamples(), 1u);
  EXPECT_THROW(plant::ButterworthFilter<3>(600.0, 0.001), std::invalid_argument);
  EXPECT_THROW(plant::ButterworthFilter<3>(15.0, 0.0), std::invalid_argument);
}

TEST(FilteredDerivative, RampConvergesToItsSlopeAndLagsByTheTimeConstant) {
  const double fc = 20.0;
  FilteredDerivative<7> derivative(fc, kPeriodS);
  const Vector7d slope = Vector7d::LinSpaced(-1.5, 1.5);  // [rad/s]
  const Vector7d q0 = Vector7d::Constant(0.3);
  EXPECT_EQ(derivative.update(q0), Vector7d::Zero());  // first sample: position only
  for (int n = 1; n <= 500; ++n)
    derivative.update(q0 + slope * (n * kPeriodS));
  EXPECT_LT((derivative.value() - slope).cwiseAbs().maxCoeff(), 1e-9);
  // A sinusoid well below fc: amplitude of the derivative = omega A (within 1 %).
  FilteredDerivative<7> d2(fc, kPeriodS);
  const double f = 1.0;
  std::vector<double> rate;
  for (int n = 0; n < 4000; ++n) {
    rate.push_back(d2.update(Vector7d::Constant(0.2 * std::sin(2 * M_PI * f * n * kPeriodS)))[4]);
  }
  EXPECT_NEAR(fittedAmplitude(rate, f, 2000, 2000), 2 * M_PI * f * 0.2, 0.01 * 2 * M_PI * f * 0.2);
}

TEST(FilteredDerivative, NonFiniteSampleHoldsRate) {
  FilteredDerivative<7> derivative(20.0, kPeriodS);
  for (int n = 0; n < 100; ++n)
    derivative.update(Vector7d::Constant(0.001 * n));
  const Vector7d rate = derivative.value();
  Vector7d bad = Vector7d::Constant(0.1);
  bad[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(derivative.update(bad), rate);
  EXPECT_EQ(derivative.rejectedSamples(), 1u);
}

TEST(ScalarRateLimiter, FallAndRiseTakeExactlyTheirTickCount) {
  // beta of the oscillation observer: 1 -> 0 in 800 ticks, 0 -> 1 in 1700 ticks.
  ScalarRateLimiter limiter(ScalarRateLimiter::ratePerTick(1.0, 1.7, kPeriodS),
                            ScalarRateLimiter::ratePerTick(1.0, 0.8, kPeriodS), 1.0);
  int ticks = 0;
  while (limiter.value() > 0.0 && ticks < 10000) {
    limiter.update(0.0);
    ++ticks;
  }
  EXPECT_EQ(ticks, 800);
  ticks = 0;
  while (limiter.value() < 1.0 && ticks < 10000) {
    limiter.update(1.0);
    ++ticks;
  }
  EXPECT_EQ(ticks, 1700);
  // Halfway through a fall the value is exactly proportional.
  for (int n = 0; n < 400; ++n)
    limiter.update(0.0);
  EXPECT_NEAR(limiter.value(), 0.5, 1e-12);
}

TEST(ScalarRateLimiter, PartialStepLandsOnTargetAndRatesAreSeparate) {
  ScalarRateLimiter limiter(0.3, 0.1, 0.0);
  EXPECT_DOUBLE_EQ(limiter.update(1.0), 0.3);
  EXPECT_DOUBLE_EQ(limiter.update(1.0), 0.6);
  EXPECT_DOUBLE_EQ(limiter.update(1.0), 0.9);
  EXPECT_EQ(limiter.update(1.0), 1.0);         // ceil(1 / 0.3) = 4 ticks
  EXPECT_DOUBLE_EQ(limiter.update(0.0), 0.9);  // falls at its own rate
  EXPECT_EQ(limiter.update(0.85), 0.85);       // within one step: exact
  EXPECT_EQ(limiter.update(kNaN), 0.85);
  EXPECT_EQ(limiter.rejectedTargets(), 1u);
  EXPECT_THROW(limiter.setRates(0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(ScalarRateLimiter::ratePerTick(1.0, -1.0, kPeriodS), std::invalid_argument);
}

TEST(SmoothScalar, StepReaches63PercentAfterOneTimeConstantThenLandsExactly) {
  SmoothScalar gain(0.1, kPeriodS, 200.0);  // e.g. stiffness 200 -> 400 N/m over tau = 100 ms
  EXPECT_TRUE(gain.setTarget(400.0));
  for (int n = 0; n < 100; ++n)
    gain.update();
  EXPECT_NEAR(gain.value(), 200.0 + 200.0 * (1.0 - std::exp(-1.0)), 1e-9);
  int ticks = 100;
  while (!gain.settled() && ticks < 100000) {
    gain.update();
    ++ticks;
  }
  EXPECT_EQ(gain.value(), 400.0);
  EXPECT_LT(ticks, 4000);  // about 28 time constants to reach 1e-12
  EXPECT_FALSE(gain.setTarget(kNaN));
  EXPECT_EQ(gain.target(), 400.0);
}

TEST(SmoothParameter, ZeroTimeConstantAppliesAtOnceAndEachElementMovesIndependently) {
  using V6 = Eigen::Matrix<double, 6, 1>;
  SmoothParameter<6> immediate(0.0, kPeriodS, V6::Zero());
  immediate.setTarget(V6::Constant(3.0));
  EXPECT_EQ(immediate.update(), V6::Constant(3.0));

  SmoothParameter<6> stiffness(0.05, kPeriodS, V6::Constant(100.0));
  V6 target = V6::Constant(100.0);
  target[2] = 1000.0;
  stiffness.setTarget(target);
  const double k = 1.0 - std::exp(-kPeriodS / 0.05);
  const V6& v = stiffness.update();
  EXPECT_NEAR(v[2], 100.0 + k * 900.0, 1e-9);
  EXPECT_EQ(v[0], 100.0);
  EXPECT_THROW(stiffness.setTimeConstant(-1.0), std::invalid_argument);
}

TEST(Filters, AllocationCounterSeesEigenAndOperatorNewAllocations) {
  test::AllocationCounter counter;
  Eigen::VectorXd dynamic = Eigen::VectorXd::Constant(100, 1.0);
  EXPECT_EQ(counter.count(), 1);
  auto boxed = std::make_unique<double>(dynamic.sum());
  EXPECT_EQ(counter.count(), 2);
  EXPECT_EQ(*boxed, 100.0);
}

TEST(Filters, UpdatesAllocateNothing) {
  LowPassFilter<7> lp(10.0, kPeriodS);
  FilteredDerivative<7> d(10.0, kPeriodS);
  ScalarRateLimiter r(0.01, 0.01);
  SmoothParameter<6> s(0.1, kPeriodS, Eigen::Matrix<double, 6, 1>::Zero());
  s.setTarget(Eigen::Matrix<double, 6, 1>::Ones());
  test::AllocationCounter counter;
  for (int n = 0; n < 1000; ++n) {
    lp.update(Vector7d::Constant(n));
    d.update(Vector7d::Constant(n));
    r.update(n);
    s.update();
  }
  EXPECT_EQ(counter.count(), 0);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
