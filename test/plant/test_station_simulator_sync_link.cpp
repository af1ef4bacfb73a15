// SyncLink, the deterministic link between the stations in synchronized mode.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "avatar_telemanip/plant/sync_link.h"

namespace avatar_telemanip {
namespace plant {
namespace {

TEST(SyncLink, DeliversEachMessageExactlyDelayTicksLaterInOrder) {
  SyncLinkParameters p;
  p.delay_ticks = 30;
  SyncLink<int> link(p);
  std::vector<std::pair<std::int64_t, int>> received;
  for (std::int64_t tick = 0; tick < 200; ++tick) {
    if (tick < 100) {
      ASSERT_TRUE(link.send(tick, static_cast<int>(tick) * 10));
    }
    int message = 0;
    while (link.receive(tick, &message))
      received.push_back({tick, message});
  }
  ASSERT_EQ(received.size(), 100u);
  for (std::size_t i = 0; i < received.size(); ++i) {
    EXPECT_EQ(received[i].second, static_cast<int>(i) * 10);
    EXPECT_EQ(received[i].first, static_cast<std::int64_t>(i) + 30);  // exactly 30 ticks late
  }
  EXPECT_EQ(link.counters().delivered, 100u);
}

TEST(SyncLink, DropsExactlyTheMessagesItIsToldToDrop) {
  SyncLinkParameters p;
  p.delay_ticks = 2;
  SyncLink<int> link(p);
  link.dropRange(5, 3);   // messages 5, 6, 7
  link.dropRange(20, 1);  // message 20
  std::vector<int> received;
  for (int tick = 0; tick < 40; ++tick) {
    const bool kept = link.send(tick, tick);
    EXPECT_EQ(kept, !((tick >= 5 && tick <= 7) || tick == 20)) << tick;
    int message = 0;
    while (link.receive(tick, &message))
      received.push_back(message);
  }
  for (int tick = 40; tick < 45; ++tick) {
    int message = 0;
    while (link.receive(tick, &message))
      received.push_back(message);
  }
  ASSERT_EQ(received.size(), 36u);
  for (int m : received)
    EXPECT_TRUE(!((m >= 5 && m <= 7) || m == 20)) << m;
  EXPECT_EQ(link.counters().dropped, 4u);
}

TEST(SyncLink, ZeroDelayDeliversOnTheSendingTickAndAFullLinkRefuses) {
  SyncLinkParameters p;
  p.capacity = 3;
  p.delay_ticks = 0;
  SyncLink<int> link(p);
  EXPECT_TRUE(link.send(0, 1));
  int message = 0;
  EXPECT_TRUE(link.receive(0, &message));
  EXPECT_EQ(message, 1);
  p.delay_ticks = 10;
  SyncLink<int> slow(p);
  EXPECT_TRUE(slow.send(0, 1));
  EXPECT_TRUE(slow.send(0, 2));
  EXPECT_TRUE(slow.send(1, 3));
  EXPECT_FALSE(slow.send(1, 4));  // full: refused, counted, never delivered
  EXPECT_EQ(slow.counters().overflow, 1u);
  EXPECT_FALSE(slow.receive(9, &message));
  std::int64_t next = 0;
  ASSERT_TRUE(slow.nextArrivalTick(&next));
  EXPECT_EQ(next, 10);
  EXPECT_THROW(slow.send(0, 5), std::logic_error);  // time does not run backwards
  SyncLinkParameters bad;
  bad.delay_ticks = -1;
  EXPECT_THROW(SyncLink<int>{bad}, std::invalid_argument);
}

TEST(SyncLink, TwoRunsWithTheSameSendsGiveTheSameDeliveries) {
  auto run = [](std::vector<std::pair<std::int64_t, int>>& out) {
    SyncLinkParameters p;
    p.delay_ticks = 7;
    SyncLink<int> link(p);
    link.dropRange(13, 5);
    for (std::int64_t tick = 0; tick < 300; ++tick) {
      if (tick % 3 != 0)
        link.send(tick, static_cast<int>(tick * tick % 97));
      int message = 0;
      while (link.receive(tick, &message))
        out.push_back({tick, message});
    }
  };
  std::vector<std::pair<std::int64_t, int>> a, b;
  run(a);
  run(b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.size(), 190u);  // 200 sent, 5 dropped, 5 still in flight at the end
}

}  // namespace
}  // namespace plant
}  // namespace avatar_telemanip
