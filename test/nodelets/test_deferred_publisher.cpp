// DeferredPublisher and PublishingThread (nodelets/deferred_publisher.h): messages handed over on
// one thread are published on the publishing thread, in order; a publishing thread that is
// stuck costs the 1 kHz thread dropped (and counted) messages, never a wait; the hand-over
// allocates nothing; stop() publishes what was queued; direct mode publishes on the caller.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/shared_ptr.hpp>

#include "../control/allocation_counter.h"
#include "avatar_telemanip/nodelets/deferred_publisher.h"

namespace avatar_telemanip {
namespace nodelets {
namespace {

struct Sample {
  int value = 0;
  std::array<double, 16> payload{};
};

/// What the publisher saw, and a gate that can hold the publishing thread inside publish().
struct Sink {
  std::mutex mutex;
  std::condition_variable opened;
  bool gate_open = true;
  std::atomic<int> entered{0};
  std::vector<int> values;
  std::vector<std::thread::id> threads;
  std::atomic<int> count{0};
};

struct FakePublisher {
  Sink* sink = nullptr;
  void publish(const boost::shared_ptr<const Sample>& message) const {
    sink->entered.fetch_add(1);
    std::unique_lock<std::mutex> lock(sink->mutex);
    sink->opened.wait(lock, [this] { return sink->gate_open; });
    sink->values.push_back(message->value);
    sink->threads.push_back(std::this_thread::get_id());
    sink->count.fetch_add(1);
  }
};

using Stream = DeferredPublisher<Sample, FakePublisher>;

bool handOver(Stream& stream, int value) {
  boost::shared_ptr<Sample> m = stream.acquire();
  m->value = value;
  return stream.publish(std::move(m));
}

void waitFor(const std::atomic<int>& counter, int value) {
  while (counter.load() < value)
    std::this_thread::yield();
}

class DeferredPublisherTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sink.values.reserve(4096);
    sink.threads.reserve(4096);
  }
  /// `stream` through the publishing thread, which is started.
  void startThreaded(Stream& stream) {
    stream.init(FakePublisher{&sink}, 8, Sample{}, thread, false);
    thread.start(plan, ThreadRole::kPublisher, "test");
  }

  Sink sink;
  ThreadPlan plan;  // default scheduling (SCHED_OTHER): nothing read from a parameter server
  PublishingThread thread;
};

TEST_F(DeferredPublisherTest, MessagesArePublishedInOrderOnThePublishingThread) {
  Stream stream;
  startThreaded(stream);
  for (int i = 0; i < 50; ++i)
    ASSERT_TRUE(handOver(stream, i));
  waitFor(sink.count, 50);
  thread.stop();
  ASSERT_EQ(sink.values.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(sink.values[i], i);
    EXPECT_NE(sink.threads[i], std::this_thread::get_id());
  }
  EXPECT_EQ(stream.dropped(), 0u);
  EXPECT_EQ(stream.published(), 50u);
}

TEST_F(DeferredPublisherTest, AStuckPublishingThreadCostsDroppedMessagesNotAWait) {
  Stream stream;
  startThreaded(stream);
  {
    std::lock_guard<std::mutex> lock(sink.mutex);
    sink.gate_open = false;
  }
  ASSERT_TRUE(handOver(stream, 0));
  waitFor(sink.entered, 1);  // the publishing thread holds message 0 inside publish()
  int accepted = 0;
  for (int i = 1; i <= 200; ++i)
    accepted += handOver(stream, i) ? 1 : 0;  // returns at once: the thread is stuck
  EXPECT_EQ(accepted, static_cast<int>(Stream::kCapacity));
  EXPECT_EQ(stream.dropped(), 200u - Stream::kCapacity);
  {
    std::lock_guard<std::mutex> lock(sink.mutex);
    sink.gate_open = true;
  }
  sink.opened.notify_all();
  waitFor(sink.count, 1 + accepted);
  thread.stop();
  ASSERT_EQ(sink.values.size(), static_cast<std::size_t>(1 + accepted));
  for (int i = 0; i <= accepted; ++i)
    EXPECT_EQ(sink.values[i], i) << "the first messages are kept, in order";
}

TEST_F(DeferredPublisherTest, TheHandOverAllocatesNothing) {
  Stream stream;
  startThreaded(stream);
  handOver(stream, -1);  // the publishing thread's first round
  waitFor(sink.count, 1);
  long allocations = 0;
  {
    test::AllocationCounter counter;
    for (int i = 0; i < 2000; ++i) {
      handOver(stream, i);
      waitFor(sink.count, i + 2);  // a 1 kHz thread's pace: the thread keeps up
    }
    allocations = counter.count();
  }
  thread.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(stream.poolMisses(), 0u);
  EXPECT_EQ(stream.dropped(), 0u);
}

TEST_F(DeferredPublisherTest, StopPublishesWhatWasQueued) {
  Stream stream;
  startThreaded(stream);
  for (int i = 0; i < 10; ++i)
    handOver(stream, i);
  thread.stop();
  EXPECT_EQ(sink.values.size(), 10u);
}

TEST_F(DeferredPublisherTest, DirectStreamsPublishOnTheCallingThread) {
  Stream stream;
  stream.init(FakePublisher{&sink}, 8, Sample{}, thread, true);  // the synchronized simulation
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(handOver(stream, i));
    EXPECT_EQ(sink.count.load(), i + 1) << "published before publish() returned";
  }
  for (const std::thread::id& id : sink.threads)
    EXPECT_EQ(id, std::this_thread::get_id());
}

TEST_F(DeferredPublisherTest, AStreamAddedAfterTheStartIsPublishedThere) {
  // A component that registers its stream once the thread runs (the diagnostics).
  Stream first, second;
  startThreaded(first);
  second.init(FakePublisher{&sink}, 8, Sample{}, thread, false);
  ASSERT_TRUE(handOver(second, 7));
  waitFor(sink.count, 1);
  ASSERT_TRUE(handOver(first, 8));
  waitFor(sink.count, 2);
  EXPECT_EQ(sink.values, (std::vector<int>{7, 8}));
  for (const std::thread::id& id : sink.threads)
    EXPECT_NE(id, std::this_thread::get_id());
  EXPECT_EQ(second.published(), 1u);
  thread.stop();  // before the streams it drains go out of scope
}

TEST_F(DeferredPublisherTest, MoreStreamsThanTheThreadHoldsAreRefusedByName) {
  std::vector<Stream> streams(PublishingThread::kMaxStreams + 1);
  for (int i = 0; i < PublishingThread::kMaxStreams; ++i)
    streams[static_cast<std::size_t>(i)].init(FakePublisher{&sink}, 1, Sample{}, thread, false);
  try {
    streams.back().init(FakePublisher{&sink}, 1, Sample{}, thread, false);
    FAIL() << "a stream beyond kMaxStreams was taken";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 16 streams"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nodelets
}  // namespace avatar_telemanip
