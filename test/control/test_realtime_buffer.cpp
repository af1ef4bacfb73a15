// RealtimeBuffer: latest-value semantics, no torn values across threads, no allocation.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <thread>

#include <Eigen/Core>

#include "avatar_telemanip/control/realtime_buffer.h"

// Counts every global allocation of this test program, so a test can prove that a code path
// allocates nothing.
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace avatar_telemanip {
namespace control {
namespace {

// A payload whose every element carries the same sequence number: a torn copy (half old, half
// new) shows as elements that differ.
struct Payload {
  std::uint64_t sequence = 0;
  Eigen::Matrix<double, 32, 1> values = Eigen::Matrix<double, 32, 1>::Zero();

  void fill(std::uint64_t s) {
    sequence = s;
    values.setConstant(static_cast<double>(s));
  }
  bool consistent() const { return (values.array() == static_cast<double>(sequence)).all(); }
};

TEST(RealtimeBuffer, NothingToReadBeforeTheFirstWrite) {
  RealtimeBuffer<int> buffer(7);
  int value = -1;
  EXPECT_FALSE(buffer.read(value));
  EXPECT_EQ(value, -1);
  EXPECT_EQ(buffer.latest(), 7);
}

TEST(RealtimeBuffer, AWrittenValueIsReadExactlyOnce) {
  RealtimeBuffer<int> buffer;
  buffer.write(42);
  int value = 0;
  ASSERT_TRUE(buffer.read(value));
  EXPECT_EQ(value, 42);
  value = 0;
  EXPECT_FALSE(buffer.read(value));
  EXPECT_EQ(value, 0);
  EXPECT_EQ(buffer.latest(), 42);
}

TEST(RealtimeBuffer, OnlyTheLatestOfSeveralWritesIsRead) {
  RealtimeBuffer<int> buffer;
  for (int i = 1; i <= 5; ++i) {
    buffer.write(i);
  }
  int value = 0;
  ASSERT_TRUE(buffer.read(value));
  EXPECT_EQ(value, 5);
  EXPECT_FALSE(buffer.read(value));
  // Interleaved: each read sees the write just before it.
  for (int i = 10; i < 20; ++i) {
    buffer.write(i);
    ASSERT_TRUE(buffer.pull());
    EXPECT_EQ(buffer.latest(), i);
  }
}

TEST(RealtimeBuffer, WriteAndReadAllocateNothing) {
  RealtimeBuffer<Payload> buffer;
  Payload in;
  Payload out;
  const std::uint64_t before = g_allocations.load();
  for (std::uint64_t i = 1; i <= 100000; ++i) {
    in.fill(i);
    buffer.write(in);
    if (i % 3 == 0) {
      ASSERT_TRUE(buffer.read(out));
      ASSERT_EQ(out.sequence, i);
    }
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
}

// One producer thread writes increasing payloads as fast as it can (yielding after every 8th,
// so the two threads interleave even on a busy machine) while the consumer reads as fast as it
// can, until the consumer has seen 20,000 distinct values: every value read is whole (never
// torn), sequences never go back, and the last value written is the last one read.
TEST(RealtimeBuffer, ConcurrentProducerAndConsumerNeverSeeATornOrOlderValue) {
  RealtimeBuffer<Payload> buffer;
  constexpr std::uint64_t kDistinctReads = 20000;
  constexpr std::uint64_t kMaxWrites = 20000000;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};
  std::thread producer([&] {
    Payload p;
    std::uint64_t s = 0;
    while (!stop.load(std::memory_order_acquire) && s < kMaxWrites) {
      p.fill(++s);
      buffer.write(p);
      if (s % 8 == 0)
        std::this_thread::yield();
    }
    written.store(s, std::memory_order_release);
  });
  Payload got;
  std::uint64_t last = 0;
  std::uint64_t reads = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  const auto check = [&] {
    ++reads;
    if (!got.consistent())
      ++torn;
    if (got.sequence <= last)
      ++backwards;
    last = got.sequence;
  };
  while (reads < kDistinctReads && written.load(std::memory_order_acquire) == 0) {
    if (buffer.read(got)) {
      check();
    } else {
      std::this_thread::yield();
    }
  }
  stop.store(true, std::memory_order_release);
  producer.join();
  // Every write happened before join(): the last one is read now unless it was already.
  if (buffer.read(got))
    check();
  std::printf("[ figures  ] %llu writes, %llu distinct values read\n",
              static_cast<unsigned long long>(written.load()),
              static_cast<unsigned long long>(reads));
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last, written.load());
  EXPECT_GE(reads, kDistinctReads);
}

}  // namespace
}  // namespace control
}  // namespace avatar_telemanip
