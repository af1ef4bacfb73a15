// SpscQueue: every value pushed is popped once and in order across two threads; a full queue
// refuses the newest and changes nothing; a popped slot keeps no reference to what it handed out.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <thread>

#include "avatar_telemanip/control/spsc_queue.h"

namespace avatar_telemanip {
namespace control {
namespace {

TEST(SpscQueue, EveryValueArrivesOnceAndInOrderAcrossTwoThreads) {
  SpscQueue<std::uint64_t, 16> queue;
  constexpr std::uint64_t kCount = 200000;
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount;) {
      if (queue.push(i))
        ++i;
      else
        ++refused;  // full: the producer would drop it; here it tries again
    }
  });
  std::uint64_t expected = 0, out_of_order = 0, value = 0;
  while (expected < kCount) {
    if (!queue.pop(value))
      continue;
    if (value != expected)
      ++out_of_order;
    ++expected;
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(queue.size(), 0u);
  std::printf("FIGURE: %llu values through a queue of 16, %llu pushes found it full\n",
              static_cast<unsigned long long>(kCount), static_cast<unsigned long long>(refused));
}

TEST(SpscQueue, AFullQueueRefusesTheNewestAndKeepsWhatItHolds) {
  SpscQueue<int, 4> queue;
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(queue.push(i));
  EXPECT_FALSE(queue.push(99));
  EXPECT_EQ(queue.size(), 4u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(queue.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(queue.pop(v));
  EXPECT_EQ(v, 3) << "an empty pop leaves the value alone";
}

TEST(SpscQueue, APoppedSlotHoldsNoReference) {
  SpscQueue<std::shared_ptr<int>, 4> queue;
  auto p = std::make_shared<int>(7);
  ASSERT_TRUE(queue.push(p));
  EXPECT_EQ(p.use_count(), 2);
  std::shared_ptr<int> out;
  ASSERT_TRUE(queue.pop(out));
  out.reset();
  EXPECT_EQ(p.use_count(), 1);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
