// A second thread that runs one fixed job per request, for stepping two independent stations of
// the synchronized simulation at the same time (ROS-free).
//
// run() hands the job to the worker and returns at once; wait() returns when the job has run and
// rethrows what it threw. The hand-over spins for a short while (a tick's other half usually
// finishes within it) and then blocks on a condition variable, so an idle worker costs no CPU
// and a loaded machine is not starved by spinning. No allocation after construction.
//
// Threading: run() and wait() are called by one owner thread, alternately.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace avatar_telemanip {
namespace system {

class StepWorker {
 public:
  /// The job runs on the worker thread, once per run().
  explicit StepWorker(std::function<void()> job);
  ~StepWorker();
  StepWorker(const StepWorker&) = delete;
  StepWorker& operator=(const StepWorker&) = delete;

  void run();
  /// Waits for the job started by the last run(); rethrows the exception it threw.
  void wait();

  /// Jobs run so far.
  std::uint64_t jobs() const { return jobs_.load(std::memory_order_relaxed); }

 private:
  enum : int { kIdle = 0, kRequested = 1, kDone = 2, kQuit = 3 };
  static constexpr int kSpinIterations = 20000;

  void loop();
  /// Spins, then blocks, until state_ leaves `from`; returns the new state.
  int awaitChange(int from);
  void publish(int state);

  std::function<void()> job_;
  std::atomic<int> state_{kIdle};
  std::atomic<std::uint64_t> jobs_{0};
  std::mutex mutex_;
  std::condition_variable changed_;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace system
}  // namespace avatar_telemanip
