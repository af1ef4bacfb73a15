#include "avatar_telemanip/system/step_worker.h"

#include <stdexcept>
#include <utility>

namespace avatar_telemanip {
namespace system {

StepWorker::StepWorker(std::function<void()> job) : job_(std::move(job)) {
  if (!job_)
    throw std::invalid_argument("StepWorker: empty job");
  thread_ = std::thread([this] { loop(); });
}

StepWorker::~StepWorker() {
  // A job still running finishes first (its kDone would otherwise overwrite the quit).
  if (state_.load(std::memory_order_acquire) == kRequested)
    awaitChange(kRequested);
  publish(kQuit);
  thread_.join();
}

void StepWorker::publish(int state) {
  {
    // The lock orders the store against a waiter that is about to block.
    std::lock_guard<std::mutex> lock(mutex_);
    state_.store(state, std::memory_order_release);
  }
  changed_.notify_all();
}

int StepWorker::awaitChange(int from) {
  for (int i = 0; i < kSpinIterations; ++i) {
    const int s = state_.load(std::memory_order_acquire);
    if (s != from)
      return s;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return state_.load(std::memory_order_acquire) != from; });
  return state_.load(std::memory_order_acquire);
}

void StepWorker::loop() {
  for (;;) {
    const int s = awaitChange(kIdle);
    if (s == kQuit)
      return;
    if (s != kRequested)
      continue;
    try {
      job_();
    } catch (...) {
      error_ = std::current_exception();
    }
    jobs_.fetch_add(1, std::memory_order_relaxed);
    publish(kDone);
    // The owner resets to kIdle in wait(); a quit may come instead.
    if (awaitChange(kDone) == kQuit)
      return;
  }
}

void StepWorker::run() {
  if (state_.load(std::memory_order_acquire) != kIdle)
    throw std::logic_error("StepWorker::run: the previous job was not waited for");
  publish(kRequested);
}

void StepWorker::wait() {
  if (state_.load(std::memory_order_acquire) == kIdle)
    throw std::logic_error("StepWorker::wait: no job was started");
  awaitChange(kRequested);
  std::exception_ptr error = std::exchange(error_, nullptr);
  publish(kIdle);
  if (error)
    std::rethrow_exception(error);
}

}  // namespace system
}  // namespace avatar_telemanip
