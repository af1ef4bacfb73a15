// Scheduling of the threads that carry the 1 kHz path, set by each thread for itself (as a robot
// driver raises its control thread), so that no launch prefix is needed and roscpp's own threads
// (the spinner, the network poll thread, the manager's main thread) stay at SCHED_OTHER.
//
//  - ThreadScheduling: policy (SCHED_OTHER, SCHED_FIFO, SCHED_RR), priority, CPU affinity;
//  - applyToThisThread(): sets them on the calling thread; where the process may not (no
//    CAP_SYS_NICE and an RLIMIT_RTPRIO below the priority), it changes nothing and says what is
//    missing and the one line that would permit it. A thread never goes below the real-time
//    priority it inherited (a launch prefix such as `chrt -r 80` raised the whole process):
//    below its manager's main thread on the same core it could be starved for good, which hung
//    roscpp's shutdown (the main thread waiting by spinning for the thread it joins);
//  - lockMemoryOnce(): mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) once per process (pages
//    stay resident once touched; nothing is faulted in ahead), only where the lock is unlimited
//    (CAP_IPC_LOCK or RLIMIT_MEMLOCK unlimited): a limited MCL_FUTURE would make later
//    allocations beyond the limit fail, which is worse than paging;
//  - prefaultStack(): touches the calling thread's next stack pages, so the first deep call on the
//    1 kHz path does not page-fault.
//
// ROS-free (nodelets/real_time_thread.h reads the parameters and reports the outcome).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace avatar_telemanip {
namespace station {

enum class SchedulingPolicy { kOther, kFifo, kRoundRobin };

/// "other" | "fifo" | "rr"; throws std::invalid_argument naming the value otherwise.
SchedulingPolicy parseSchedulingPolicy(const std::string& name);
const char* toString(SchedulingPolicy policy);

struct ThreadScheduling {
  SchedulingPolicy policy = SchedulingPolicy::kOther;
  int priority = 0;       ///< 1..98 for fifo / rr (99 is the kernel's watchdog and migration); 0 for other
  std::vector<int> cpus;  ///< affinity; empty: any CPU

  /// Throws std::invalid_argument naming what is wrong (priority out of range for the policy, a
  /// negative or repeated CPU).
  void check() const;
};

struct SchedulingOutcome {
  bool policy_applied = false;    ///< the thread runs at the requested policy and priority
  bool affinity_applied = false;  ///< the thread runs on the requested CPUs (true when none asked)
  std::string problem;            ///< empty when both applied: what failed and how to permit it
  std::string note;               ///< e.g. the inherited priority kept
};

/// Sets the calling thread's policy, priority and affinity. Never throws; what could not be set
/// is in the outcome (the thread keeps its previous scheduling for that part).
SchedulingOutcome applyToThisThread(const ThreadScheduling& scheduling);

struct MemoryLockOutcome {
  bool locked = false;
  std::string problem;  ///< empty when locked: why not and how to permit it
};

/// mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) at the first call of the process
/// (thread-safe); later calls
/// return the first call's outcome.
MemoryLockOutcome lockMemoryOnce();

/// Writes to `bytes` of the calling thread's stack below the caller's frame.
void prefaultStack(std::size_t bytes = 256 * 1024);

/// The calling thread's scheduling as the kernel reports it, e.g. "SCHED_FIFO 80 on CPUs 0-1".
std::string describeThisThread();

}  // namespace station
}  // namespace avatar_telemanip
