// TickCostHistogram: the window's median, p99 and max from 1 us buckets, windows that restart
// at each read, the overflow bucket, and a record() that allocates nothing.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "../control/allocation_counter.h"
#include "avatar_telemanip/station/tick_cost_histogram.h"

namespace avatar_telemanip {
namespace station {
namespace {

TEST(TickCostHistogram, WindowGivesMedianP99AndMaxToOneMicrosecond) {
  auto h = std::make_unique<TickCostHistogram>();
  // 1000 updates: 980 of 10.2 us, 15 of 40.5 us, 5 of 250.7 us.
  for (int i = 0; i < 980; ++i)
    h->record(10200);
  for (int i = 0; i < 15; ++i)
    h->record(40500);
  for (int i = 0; i < 5; ++i)
    h->record(250700);
  const TickCostHistogram::Window w = h->takeWindow();
  EXPECT_EQ(w.samples, 1000u);
  EXPECT_DOUBLE_EQ(w.median_us, 11.0);  // upper edge of the [10, 11) us bucket
  EXPECT_DOUBLE_EQ(w.p99_us, 41.0);     // rank 990 lies in the 40 us bucket
  EXPECT_NEAR(w.max_us, 250.7, 1e-9);
  EXPECT_NEAR(w.max_since_start_us, 250.7, 1e-9);
}

TEST(TickCostHistogram, EachReadStartsANewWindowButKeepsTheMaxSinceStart) {
  auto h = std::make_unique<TickCostHistogram>();
  for (int i = 0; i < 100; ++i)
    h->record(900000);  // 900 us
  h->takeWindow();
  for (int i = 0; i < 100; ++i)
    h->record(3000);
  const TickCostHistogram::Window w = h->takeWindow();
  EXPECT_EQ(w.samples, 100u);
  EXPECT_DOUBLE_EQ(w.median_us, 4.0);
  EXPECT_DOUBLE_EQ(w.p99_us, 4.0);
  EXPECT_NEAR(w.max_us, 3.0, 1e-9);
  EXPECT_NEAR(w.max_since_start_us, 900.0, 1e-9);
  const TickCostHistogram::Window empty = h->takeWindow();
  EXPECT_EQ(empty.samples, 0u);
  EXPECT_DOUBLE_EQ(empty.max_us, 0.0);
}

TEST(TickCostHistogram, PercentileBeyondTheBucketsIsTheExactMax) {
  auto h = std::make_unique<TickCostHistogram>();
  for (int i = 0; i < 10; ++i)
    h->record(7654321);  // 7.65 ms, past the 5 ms of buckets
  const TickCostHistogram::Window w = h->takeWindow();
  EXPECT_NEAR(w.median_us, 7654.321, 1e-6);
  EXPECT_NEAR(w.p99_us, 7654.321, 1e-6);
}

TEST(TickCostHistogram, RecordAllocatesNothing) {
  auto h = std::make_unique<TickCostHistogram>();
  const test::AllocationCounter allocations;
  for (int i = 0; i < 100000; ++i)
    h->record((i * 7919) % 6000000);
  EXPECT_EQ(allocations.count(), 0);
  EXPECT_EQ(h->takeWindow().samples, 100000u);
}

TEST(TickCostHistogram, AddsTheDiagnosticsKeys) {
  struct Status {
    std::map<std::string, double> values;
    void add(const std::string& key, double v) { values[key] = v; }
  } status;
  TickCostHistogram h;
  h.record(12000);
  addWindow(status, "update cost", h.takeWindow());
  EXPECT_DOUBLE_EQ(status.values.at("update cost median [us]"), 13.0);
  EXPECT_DOUBLE_EQ(status.values.at("update cost p99 [us]"), 13.0);
  EXPECT_DOUBLE_EQ(status.values.at("update cost max [us]"), 12.0);
  EXPECT_DOUBLE_EQ(status.values.at("update cost samples"), 1.0);
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
