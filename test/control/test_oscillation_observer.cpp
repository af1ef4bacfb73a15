// Oscillation observer: normalisation, window, long-run accuracy of the sliding DFT, beta rates.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "allocation_counter.h"
#include "avatar_telemanip/control/oscillation_observer.h"

namespace avatar_telemanip {
namespace control {
namespace {

constexpr int kN = 512;
constexpr double kPeriodS = 0.001;

// Frequency of DFT bin k at N = 512 and 1 kHz [Hz].
double binHz(double k) {
  return k / (kN * kPeriodS);
}

Eigen::Vector3d sinusoid(const Eigen::Vector3d& amplitude_n,
                         double frequency_hz,
                         long tick,
                         double phase_rad = 0.3) {
  return amplitude_n * std::sin(2.0 * M_PI * frequency_hz * tick * kPeriodS + phase_rad);
}

// Direct Hann-windowed DFT of the last N samples (oldest first), in long double.
std::complex<long double> directWindowedBin(const std::vector<double>& window, int k) {
  const int n = static_cast<int>(window.size());
  std::complex<long double> sum = 0.0L;
  for (int m = 0; m < n; ++m) {
    const long double angle = -2.0L * static_cast<long double>(M_PI) * k * m / n;
    const long double hann = 0.5L - 0.5L * std::cos(2.0L * static_cast<long double>(M_PI) * m / n);
    sum += static_cast<long double>(window[m]) * hann *
           std::complex<long double>(std::cos(angle), std::sin(angle));
  }
  return sum;
}

// Ring of the last N samples of one axis, for the direct reference.
class History {
 public:
  explicit History(int n) : data_(n, 0.0) {}
  void push(double x) {
    data_[next_] = x;
    next_ = (next_ + 1) % data_.size();
  }
  std::vector<double> oldestFirst() const {
    std::vector<double> out(data_.size());
    for (std::size_t m = 0; m < data_.size(); ++m)
      out[m] = data_[(next_ + m) % data_.size()];
    return out;
  }

 private:
  std::vector<double> data_;
  std::size_t next_ = 0;
};

TEST(OscillationObserver, SinusoidOf3NewtonAt5_86HzGivesAmplitudeTimesNOver4) {
  OscillationObserver observer{OscillationObserverParams()};
  EXPECT_DOUBLE_EQ(observer.binFrequencyHz(), 5.859375);
  const Eigen::Vector3d amplitude(3.0, 0.0, 0.0);
  for (long t = 0; t < 3 * kN; ++t)
    observer.update(sinusoid(amplitude, binHz(3), t));
  // Constant over the phase of the oscillation.
  for (long t = 3 * kN; t < 3 * kN + 200; ++t) {
    observer.update(sinusoid(amplitude, binHz(3), t));
    ASSERT_NEAR(observer.binAmplitudes()[0], 3.0 * kN / 4.0, 1e-9) << t;
  }
  EXPECT_NEAR(observer.binAmplitudes()[1], 0.0, 1e-9);
  EXPECT_NEAR(observer.amplitudeNorm(), 384.0, 1e-9);
  EXPECT_NEAR(observer.equivalentAmplitudeN(), 3.0, 1e-12);
  EXPECT_NEAR(observer.v(), (384.0 - 163.0) / (500.0 - 163.0), 1e-12);
}

TEST(OscillationObserver, NormCombinesAxesAndClampsMatch1_27And3_91Newton) {
  OscillationObserver observer{OscillationObserverParams()};
  // 163 / 128 N spread over the three axes: exactly at the lower clamp.
  const Eigen::Vector3d at_min = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0 * (163.0 / 128.0);
  for (long t = 0; t < 2 * kN; ++t)
    observer.update(sinusoid(at_min, binHz(3), t));
  EXPECT_NEAR(observer.amplitudeNorm(), 163.0, 1e-9);
  EXPECT_NEAR(observer.v(), 0.0, 1e-9);
  EXPECT_NEAR(observer.equivalentAmplitudeN(), 1.2734375, 1e-12);
  observer.reset();
  const Eigen::Vector3d at_max = Eigen::Vector3d(0.0, 0.6, 0.8) * (500.0 / 128.0);
  for (long t = 0; t < 2 * kN; ++t)
    observer.update(sinusoid(at_max, binHz(3), t));
  EXPECT_NEAR(observer.amplitudeNorm(), 500.0, 1e-9);
  EXPECT_NEAR(observer.v(), 1.0, 1e-9);
}

TEST(OscillationObserver, HannWindowHalvesTheNeighbourBinAndRejectsFurtherBinsAndGravity) {
  OscillationObserver observer{OscillationObserverParams()};
  // A constant 20 N (gravity of a held object) and a sinusoid two bins away: nothing at bin 3.
  for (long t = 0; t < 2 * kN; ++t) {
    observer.update(Eigen::Vector3d(0.0, 0.0, -20.0) + sinusoid({5.0, 5.0, 5.0}, binHz(5), t));
  }
  EXPECT_LT(observer.amplitudeNorm(), 1e-9);
  observer.reset();
  // A sinusoid in the neighbour bin: Hann leakage of exactly -1/4 * A N / 2 = A N / 8.
  for (long t = 0; t < 2 * kN; ++t)
    observer.update(sinusoid({2.0, 0.0, 0.0}, binHz(4), t));
  EXPECT_NEAR(observer.binAmplitudes()[0], 2.0 * kN / 8.0, 1e-9);
}

TEST(OscillationObserver, SlidingDftEqualsDirectDftAfterTenMillionUpdates) {
  OscillationObserver observer{OscillationObserverParams()};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> noise(-1.7, 1.7);  // [N], about 1 N rms
  std::vector<History> history(3, History(kN));
  const long kUpdates = 10'000'000;
  double max_abs_x = 0.0;
  double worst_relative = 0.0;
  auto check = [&](long t) {
    for (int axis = 0; axis < 3; ++axis) {
      const std::vector<double> window = history[axis].oldestFirst();
      const std::complex<long double> direct = directWindowedBin(window, 3);
      const std::complex<double> sliding = observer.windowedBin(axis);
      const double error =
          std::abs(std::complex<long double>(sliding.real(), sliding.imag()) - direct);
      worst_relative = std::max(worst_relative, error / (kN * max_abs_x));
      ASSERT_LE(error, 1e-9 * kN * max_abs_x) << "axis " << axis << " after " << t << " updates";
    }
  };
  // Oscillations tabulated over their periods (the test's cost is then the observer's): one at
  // the bin (period N) and one at 9.09 Hz (period 110 ticks), off the bin.
  std::vector<double> at_bin(kN), off_bin(110);
  for (int i = 0; i < kN; ++i)
    at_bin[i] = std::sin(2.0 * M_PI * 3.0 * i / kN + 0.3);
  for (int i = 0; i < 110; ++i)
    off_bin[i] = std::sin(2.0 * M_PI * i / 110.0 + 1.1);
  for (long t = 0; t < kUpdates; ++t) {
    // Gravity offset, a 3 N oscillation at the bin, a 1.7 N one off the bin, and noise.
    const double a = at_bin[t % kN];
    const double b = off_bin[t % 110];
    const Eigen::Vector3d x(4.0 + 3.0 * a + noise(rng), -7.0 + 1.7 * b + noise(rng),
                            -20.0 + 1.0 * a + noise(rng));
    max_abs_x = std::max(max_abs_x, x.cwiseAbs().maxCoeff());
    observer.update(x);
    for (int axis = 0; axis < 3; ++axis) {
      history[axis].push(x[axis]);
    }
    // Checkpoints at several ring phases: 1'000'447 is the last slot of a block (just
    // resynchronised), 5'000'702 the one before it (the most running updates since the last).
    if (t == 1000 || t == 1'000'447 || t == 5'000'702 || t == kUpdates - 1) {
      check(t);
    }
  }
  EXPECT_EQ(observer.updates(), static_cast<std::uint64_t>(kUpdates));
  // The bound asked for is 1e-9; the error here stays at rounding level whatever the running
  // time. For comparison, on this signal after 1e7 updates: the textbook recursion
  // X <- (X - x_old + x_new) e^(j2pi k/N) is at 6e-11 and grows in proportion to the updates;
  // the absolute-phase sum without the block resynchronisation is at 4e-15, a random walk.
  EXPECT_LE(worst_relative, 1e-15);
  RecordProperty("worst_relative_error", std::to_string(worst_relative));
  std::printf("[ figures  ] worst |sliding - direct| / (N max|x|) = %.3g after 1e7 updates\n",
              worst_relative);
}

TEST(OscillationObserver, BetaFallsInExactly800TicksAndRisesInExactly1700) {
  // Fill the window with a 10 N oscillation while the clamps keep v at 0 ...
  OscillationObserverParams quiet;
  quiet.amplitude_min = 1e6;
  quiet.amplitude_max = 2e6;
  OscillationObserver observer(quiet);
  long t = 0;
  for (; t < 2 * kN; ++t)
    observer.update(sinusoid({10.0, 0.0, 0.0}, binHz(3), t));
  EXPECT_EQ(observer.beta(), 1.0);
  // ... then the paper's clamps: v = 1 at once (1280 > 500), beta falls at its limited rate.
  observer.setParams(OscillationObserverParams());
  int ticks = 0;
  while (observer.beta() > 0.0 && ticks < 5000) {
    observer.update(sinusoid({10.0, 0.0, 0.0}, binHz(3), t++));
    ASSERT_EQ(observer.v(), 1.0);
    ++ticks;
    if (ticks == 400) {
      EXPECT_NEAR(observer.beta(), 0.5, 1e-12);
    }
  }
  EXPECT_EQ(ticks, 800);
  // Clamps out of reach again: v = 0, beta rises back.
  observer.setParams(quiet);
  ticks = 0;
  while (observer.beta() < 1.0 && ticks < 5000) {
    observer.update(sinusoid({10.0, 0.0, 0.0}, binHz(3), t++));
    ++ticks;
  }
  EXPECT_EQ(ticks, 1700);
}

TEST(OscillationObserver, OscillationOnsetRemovesFeedbackWithinOneSecond) {
  OscillationObserver observer{OscillationObserverParams()};
  long t = 0;
  for (; t < 2000; ++t)
    observer.update(Eigen::Vector3d(0.0, 0.0, -15.0));
  EXPECT_EQ(observer.beta(), 1.0);
  // A 5 N oscillation starts (as when the vase hits the table, Fig. 10).
  int ticks_to_point_one = -1;
  for (int k = 1; k <= 3000; ++k, ++t) {
    observer.update(Eigen::Vector3d(0.0, 0.0, -15.0) + sinusoid({2.0, 2.0, 4.0}, 5.8, t));
    if (ticks_to_point_one < 0 && observer.beta() <= 0.1)
      ticks_to_point_one = k;
  }
  EXPECT_GT(ticks_to_point_one, 720);   // never faster than the rate limit allows
  EXPECT_LT(ticks_to_point_one, 1000);  // the window fills in 512 ticks, the fall takes 800
  EXPECT_EQ(observer.beta(), 0.0);
  std::printf("[ figures  ] beta <= 0.1 after %d ms of a 4.9 N oscillation\n", ticks_to_point_one);
  // The oscillation stops: feedback returns after the window empties and 1.7 s of rise.
  int ticks_to_one = -1;
  for (int k = 1; k <= 4000; ++k) {
    observer.update(Eigen::Vector3d(0.0, 0.0, -15.0));
    if (ticks_to_one < 0 && observer.beta() == 1.0)
      ticks_to_one = k;
  }
  EXPECT_GE(ticks_to_one, 1700);
  EXPECT_LE(ticks_to_one, 1700 + kN);
}

TEST(OscillationObserver, NonFiniteSamplesRepeatTheLastValidValueAndAreCounted) {
  OscillationObserver observer{OscillationObserverParams()};
  OscillationObserver reference{OscillationObserverParams()};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  int bad = 0;
  for (long t = 0; t < 3 * kN; ++t) {
    Eigen::Vector3d x = sinusoid({3.0, 2.0, 1.0}, binHz(3), t);
    Eigen::Vector3d held = x;
    if (t % 97 == 5) {
      x[t % 3] = (t % 2) ? nan : inf;
      held[t % 3] = last[t % 3];
      ++bad;
    } else if (t == 700) {
      x[1] = 1e300;  // finite, but no sensor reads this: would overflow the sums
      held[1] = last[1];
      ++bad;
    }
    last = held;
    const double beta = observer.update(x);
    reference.update(held);
    ASSERT_TRUE(std::isfinite(beta));
    ASSERT_TRUE(observer.binAmplitudes().allFinite());
  }
  EXPECT_EQ(observer.rejectedSamples(), static_cast<std::uint64_t>(bad));
  EXPECT_NEAR(observer.amplitudeNorm(), reference.amplitudeNorm(), 1e-9);
  EXPECT_EQ(observer.beta(), reference.beta());
}

TEST(OscillationObserver, BinChangeRecomputesFromStoredSamplesWithoutAllocating) {
  OscillationObserver observer{OscillationObserverParams()};
  for (long t = 0; t < 2 * kN + 123; ++t)
    observer.update(sinusoid({2.5, 0.0, 0.0}, binHz(4), t));
  EXPECT_NEAR(observer.binAmplitudes()[0], 2.5 * kN / 8.0, 1e-9);  // neighbour of bin 3
  OscillationObserverParams p;
  p.bin = 4;
  test::AllocationCounter counter;
  observer.setParams(p);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_NEAR(observer.binAmplitudes()[0], 2.5 * kN / 4.0, 1e-9);  // at once, no refill
  EXPECT_NEAR(observer.binFrequencyHz(), 7.8125, 1e-12);
  for (long t = 2 * kN + 123; t < 4 * kN; ++t) {
    observer.update(sinusoid({2.5, 0.0, 0.0}, binHz(4), t));
    ASSERT_NEAR(observer.binAmplitudes()[0], 2.5 * kN / 4.0, 1e-9) << t;
  }
}

TEST(OscillationObserver, UpdateAllocatesNothing) {
  OscillationObserver observer{OscillationObserverParams()};
  test::AllocationCounter counter;
  for (long t = 0; t < 5 * kN; ++t)
    observer.update(sinusoid({1.0, 2.0, 3.0}, 5.0, t));
  OscillationObserverParams p;
  p.amplitude_max = 800.0;
  p.fall_time_s = 0.5;
  observer.setParams(p);
  EXPECT_EQ(counter.count(), 0);
}

TEST(OscillationObserver, InvalidParametersThrowNamingTheParameter) {
  auto message = [](const OscillationObserverParams& p) {
    try {
      p.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  OscillationObserverParams p;
  p.bin = 256;
  EXPECT_NE(message(p).find("bin"), std::string::npos);
  p = OscillationObserverParams();
  p.amplitude_max = 100.0;  // below amplitude_min
  EXPECT_NE(message(p).find("amplitude_max"), std::string::npos);
  p = OscillationObserverParams();
  p.fall_time_s = 0.0;
  EXPECT_NE(message(p).find("fall_time_s"), std::string::npos);
  p = OscillationObserverParams();
  p.dft_size = 4;
  EXPECT_NE(message(p).find("dft_size"), std::string::npos);
  EXPECT_EQ(message(OscillationObserverParams()), "");
  // A refused setParams changes nothing.
  OscillationObserver observer{OscillationObserverParams()};
  p = OscillationObserverParams();
  p.rise_time_s = -1.0;
  EXPECT_THROW(observer.setParams(p), std::invalid_argument);
  EXPECT_EQ(observer.params().rise_time_s, 1.7);
}

TEST(OscillationObserver, DftSizeChangeReallocatesAndStillMeasuresAmplitudeTimesNOver4) {
  OscillationObserverParams p;
  p.dft_size = 256;
  p.bin = 3;  // 11.72 Hz at 1 kHz
  OscillationObserver observer{OscillationObserverParams()};
  observer.setParams(p);
  for (long t = 0; t < 3 * 256; ++t)
    observer.update(sinusoid({1.0, 0.0, 0.0}, 3.0 / 0.256, t));
  EXPECT_NEAR(observer.binAmplitudes()[0], 256.0 / 4.0, 1e-9);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
