// A wait-free histogram of a duration measured once per tick on the 1 kHz path (the cost of one
// controller update, the age of a sample), read by the diagnostics thread.
//
// The loop (one writer thread) calls record() with the duration of each update: one relaxed
// atomic increment of a fixed 1 us bucket (0 .. kBucketCount - 1 us, then one overflow bucket) and
// an update of the window's maximum. No allocation, no lock, no string.
//
// The reader (one thread, e.g. a diagnostics timer) calls takeWindow(): the median, 99th
// percentile and maximum of the updates recorded since its previous call (a sliding window of one
// reporting period), from the difference of the cumulative counters against the reader's own copy
// of them. A percentile is the upper edge of its 1 us bucket (a figure within 1 us above the true
// one); a percentile in the overflow bucket is reported as the window's maximum, which is exact.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

namespace avatar_telemanip {
namespace station {

class TickCostHistogram {
 public:
  static constexpr int kBucketCount = 5000;  // 1 us buckets up to 5 ms, then the overflow bucket

  struct Window {
    std::uint64_t samples = 0;
    double median_us = 0.0;           // [us]
    double p99_us = 0.0;              // [us]
    double max_us = 0.0;              // [us]
    double max_since_start_us = 0.0;  // [us]
  };

  TickCostHistogram() {
    for (auto& b : buckets_)
      b.store(0, std::memory_order_relaxed);
    previous_.fill(0);
  }

  /// The writer: one tick's duration `duration_ns` [ns]. Wait-free.
  /// record() of the steady-clock time since `start`.
  void recordSince(std::chrono::steady_clock::time_point start) {
    record(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                                start)
               .count());
  }

  void record(std::int64_t duration_ns) {
    if (duration_ns < 0)
      duration_ns = 0;
    const std::int64_t us = duration_ns / 1000;
    const int index = us < kBucketCount ? static_cast<int>(us) : kBucketCount;
    buckets_[index].fetch_add(1, std::memory_order_relaxed);
    // One writer: a plain load-compare-store suffices. A takeWindow() between the two may let one
    // sample count for the window it closes as well as for the next one.
    if (duration_ns > window_max_ns_.load(std::memory_order_relaxed))
      window_max_ns_.store(duration_ns, std::memory_order_relaxed);
    if (duration_ns > max_ns_.load(std::memory_order_relaxed))
      max_ns_.store(duration_ns, std::memory_order_relaxed);
  }

  /// The reader: the figures of the updates since the previous call (all zero when none).
  Window takeWindow() {
    Window w;
    const std::int64_t window_max_ns = window_max_ns_.exchange(0, std::memory_order_relaxed);
    std::uint64_t total = 0;
    for (int i = 0; i <= kBucketCount; ++i) {
      const std::uint64_t now = buckets_[i].load(std::memory_order_relaxed);
      delta_[i] = now - previous_[i];
      previous_[i] = now;
      total += delta_[i];
    }
    w.max_since_start_us = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) * 1e-3;
    if (total == 0)
      return w;
    w.samples = total;
    w.max_us = static_cast<double>(window_max_ns) * 1e-3;
    w.median_us = percentile(total, 0.5, w.max_us);
    w.p99_us = percentile(total, 0.99, w.max_us);
    return w;
  }

 private:
  /// The upper edge [us] of the bucket holding the q-quantile of the window's `total` samples.
  double percentile(std::uint64_t total, double q, double max_us) const {
    // The rank (1-based) of the q-quantile: ceil(q * total), at least 1.
    std::uint64_t rank = static_cast<std::uint64_t>(q * static_cast<double>(total));
    if (static_cast<double>(rank) < q * static_cast<double>(total))
      ++rank;
    if (rank < 1)
      rank = 1;
    std::uint64_t cumulative = 0;
    for (int i = 0; i < kBucketCount; ++i) {
      cumulative += delta_[i];
      if (cumulative >= rank)
        return static_cast<double>(i + 1);
    }
    return max_us;  // in the overflow bucket
  }

  std::array<std::atomic<std::uint64_t>, kBucketCount + 1> buckets_;  // cumulative counts
  std::atomic<std::int64_t> window_max_ns_{0};                        // [ns]
  std::atomic<std::int64_t> max_ns_{0};                               // [ns]
  // The reader's own.
  std::array<std::uint64_t, kBucketCount + 1> previous_;
  std::array<std::uint64_t, kBucketCount + 1> delta_{};
};

/// Adds a window's figures to a diagnostics status (anything with add(key, value), such as
/// diagnostic_updater::DiagnosticStatusWrapper) under the keys "<what> median [us]",
/// "<what> p99 [us]", "<what> max [us]" (the window since the previous report),
/// "<what> max since start [us]" and "<what> samples"; `what` is e.g. "update cost".
template <typename Status>
void addWindow(Status& status, const std::string& what, const TickCostHistogram::Window& w) {
  status.add(what + " median [us]", w.median_us);
  status.add(what + " p99 [us]", w.p99_us);
  status.add(what + " max [us]", w.max_us);
  status.add(what + " max since start [us]", w.max_since_start_us);
  status.add(what + " samples", w.samples);
}

}  // namespace station
}  // namespace avatar_telemanip
