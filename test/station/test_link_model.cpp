// The link between the stations: the delay line of the synchronized mode (SyncLink) and the loss
// model every link uses (LinkModel: drop fraction with a seed, cut windows).
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "avatar_telemanip/station/link_model.h"
#include "avatar_telemanip/station/sync_link.h"

namespace avatar_telemanip {
namespace station {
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

TEST(LinkModel, LosesTheGivenFractionPerStreamAndSideAndTheSameMessagesEveryTime) {
  LinkModelParameters p;
  p.drop = 0.02;
  p.drop_seed = 7;
  const LinkModel link(p);
  const LinkModel again(p);
  p.drop_seed = 8;
  const LinkModel other_seed(p);
  int lost = 0, same = 0, differs_by_seed = 0, differs_by_stream = 0;
  constexpr int kTicks = 200000;
  for (std::int64_t tick = 0; tick < kTicks; ++tick) {
    const bool arrives = link.delivers(tick, LinkStream::kArm, 1);
    lost += arrives ? 0 : 1;
    same += arrives == again.delivers(tick, LinkStream::kArm, 1) ? 1 : 0;
    differs_by_seed += arrives != other_seed.delivers(tick, LinkStream::kArm, 1) ? 1 : 0;
    differs_by_stream += arrives != link.delivers(tick, LinkStream::kHand, 1) ? 1 : 0;
  }
  // 2 % of 200,000: 4000, binomial sd 63.
  EXPECT_NEAR(lost, 4000, 300);
  EXPECT_EQ(same, kTicks);
  // Independent draws: about 2 * 0.02 * 0.98 of the ticks differ.
  EXPECT_NEAR(differs_by_seed, 7840, 600);
  EXPECT_NEAR(differs_by_stream, 7840, 600);
}

TEST(LinkModel, NothingArrivesInACutAndEverythingOutsideIt) {
  LinkModelParameters p;
  p.cuts = {{100, 150}, {400, 401}};
  const LinkModel link(p);
  for (std::int64_t tick = 0; tick < 500; ++tick) {
    const bool in_cut = (tick >= 100 && tick < 150) || tick == 400;
    EXPECT_EQ(link.delivers(tick, LinkStream::kArm, 0), !in_cut) << tick;
    EXPECT_EQ(link.delivers(tick, LinkStream::kHand, 1), !in_cut) << tick;
  }
  EXPECT_EQ(LinkModel::tickOfStampNs(41499999), 41);
  EXPECT_EQ(LinkModel::tickOfStampNs(41500000), 42);
  LinkModelParameters bad;
  bad.cuts = {{50, 50}};
  EXPECT_THROW(LinkModel{bad}, std::invalid_argument);
  bad = LinkModelParameters();
  bad.drop = 1.5;
  EXPECT_THROW(LinkModel{bad}, std::invalid_argument);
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
    for (std::int64_t tick = 0; tick < 300; ++tick) {
      if (tick % 3 != 0 && (tick < 13 || tick >= 20))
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
  EXPECT_EQ(a.size(), 190u);  // 195 sent, 5 still in flight at the end
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
