// The station's real-time scheduling, read once per thread role from the station namespace and
// applied by each 1 kHz thread to itself at its start (station/thread_scheduling.h):
//
//   real_time/policy       other | fifo | rr   (fifo)
//   real_time/cpus         [int]               ([]: any CPU) affinity of the station's 1 kHz threads
//   real_time/lock_memory  bool                (true) mlockall once per process, where unlimited
//   real_time/priority/<role>  int, 1..98      loop 80 (the plant's loop, as a robot driver's),
//                                              transport 79 (roscpp's poll thread, below),
//                                              inputs 79 (each controller's input thread: a
//                                              command or sample is in its buffer before the
//                                              next state takes it),
//                                              state 78 (each controller's robot-state thread),
//                                              publisher 77 (the deferred publishers' thread)
//
// The transport thread: roscpp does every TCP read and write of a process on one poll thread
// (a message published to the other station is written there, and what arrives from it is read
// there before a subscriber's queue gets it), so the link between the stations is only as
// timely as that thread. roscpp lets a process hook it (ros::PollManager's poll thread listener,
// called on that thread each time round its loop): the first call raises the thread and
// disconnects itself. Once per process, by the first nodelet that asks.
//
// A bad value stops start-up naming the key. Where the process may not raise a thread (no
// CAP_SYS_NICE, RLIMIT_RTPRIO too low), the thread runs at SCHED_OTHER as before: the process
// logs one warning with the line that would permit it, and every nodelet's diagnostics carry the
// outcome of its threads ("real-time scheduling" and, while refused, a WARN summary).
//
// Everything here runs at a thread's start or in diagnostics, never on the 1 kHz path.
#pragma once

#include <array>
#include <atomic>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/console.h>
#include <ros/node_handle.h>
#include <ros/poll_manager.h>

#include "avatar_telemanip/nodelets/params.h"
#include "avatar_telemanip/station/thread_scheduling.h"

namespace avatar_telemanip {
namespace nodelets {

enum class ThreadRole { kLoop, kState, kInputs, kPublisher, kTransport };

/// Each role's parameter key and default priority (the shipped config/nodelets/*.yaml's).
struct ThreadRoleSpec {
  ThreadRole role;
  const char* key;
  int default_priority;
};
constexpr ThreadRoleSpec kThreadRoles[] = {
    {ThreadRole::kLoop, "loop", 80},           {ThreadRole::kState, "state", 79},
    {ThreadRole::kInputs, "inputs", 79},       {ThreadRole::kPublisher, "publisher", 79},
    {ThreadRole::kTransport, "transport", 79},
};

inline const ThreadRoleSpec& roleSpec(ThreadRole role) {
  for (const ThreadRoleSpec& spec : kThreadRoles) {
    if (spec.role == role)
      return spec;
  }
  return kThreadRoles[0];  // every enumerator is in the table
}

inline const char* roleKey(ThreadRole role) { return roleSpec(role).key; }

/// A thread role's scheduling from the station namespace `station_nh` (throws ParameterError
/// naming the key).
inline station::ThreadScheduling readThreadScheduling(const ros::NodeHandle& station_nh,
                                                      ThreadRole role) {
  station::ThreadScheduling s;
  std::string policy = "fifo";
  readOptional(station_nh, "real_time/policy", policy);
  try {
    s.policy = station::parseSchedulingPolicy(policy);
  } catch (const std::invalid_argument& e) {
    throw ParameterError("parameter '" + qualified(station_nh, "real_time/policy") + "': " +
                         e.what());
  }
  const std::string priority_key = std::string("real_time/priority/") + roleKey(role);
  s.priority =
      s.policy == station::SchedulingPolicy::kOther ? 0 : roleSpec(role).default_priority;
  if (s.policy != station::SchedulingPolicy::kOther)
    readOptional(station_nh, priority_key, s.priority);
  readOptional(station_nh, "real_time/cpus", s.cpus);
  try {
    s.check();
  } catch (const std::invalid_argument& e) {
    throw ParameterError("parameter '" + qualified(station_nh, "real_time") + "' (" +
                         roleKey(role) + " threads): " + e.what());
  }
  return s;
}

inline bool readLockMemory(const ros::NodeHandle& station_nh) {
  bool lock = true;
  readOptional(station_nh, "real_time/lock_memory", lock);
  return lock;
}

/// The outcome of one thread's scheduling, written once by that thread, read by diagnostics.
class RealTimeStatus {
 public:
  /// On the thread itself, at its start: applies `scheduling` (and the memory lock), prefaults
  /// its stack, records the outcome. The process's first refusal is logged as a warning (the
  /// permission is the process's, so one line says it for every thread); each thread's outcome
  /// is logged at debug level.
  void applyOnThisThread(const station::ThreadScheduling& scheduling, bool lock_memory,
                         const std::string& who) {
    const station::SchedulingOutcome outcome = station::applyToThisThread(scheduling);
    std::string problem = outcome.problem;
    if (lock_memory) {
      const station::MemoryLockOutcome memory = station::lockMemoryOnce();
      if (!memory.locked)
        problem += (problem.empty() ? "" : "; ") + memory.problem;
    }
    station::prefaultStack();
    std::string text = station::describeThisThread();
    if (!outcome.note.empty())
      text += " (" + outcome.note + ")";
    {
      std::lock_guard<std::mutex> lock(mutex_);
      applied_ = text;
      problem_ = problem;
      requested_ = scheduling.policy != station::SchedulingPolicy::kOther;
      done_ = true;
    }
    if (!problem.empty()) {
      static std::once_flag warned;
      std::call_once(warned, [&] {
        ROS_WARN("%s: real-time scheduling not in effect, the 1 kHz threads run as %s: %s "
                 "(every nodelet's diagnostics say so)",
                 who.c_str(), text.c_str(), problem.c_str());
      });
    }
    ROS_DEBUG("%s: thread runs %s%s%s", who.c_str(), text.c_str(), problem.empty() ? "" : ": ",
              problem.c_str());
  }

  /// Whether the thread asked for real-time scheduling and did not get all of it.
  bool refused() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return done_ && requested_ && !problem_.empty();
  }

  /// Adds "<label> scheduling" (and, when refused, "<label> scheduling problem") once the thread
  /// ran.
  void report(diagnostic_updater::DiagnosticStatusWrapper& status, const std::string& label) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!done_)
      return;  // the synchronized simulation (no thread of its own), or not started yet
    status.add(label + " scheduling", applied_);
    if (!problem_.empty())
      status.add(label + " scheduling problem", problem_);
  }

 private:
  mutable std::mutex mutex_;  // diagnostics and the thread's one write at its start
  std::string applied_, problem_;
  bool requested_ = false;
  bool done_ = false;
};

/// A nodelet's threads: the scheduling of each role it runs (read at configuration), each
/// thread's outcome, and their report in the nodelet's diagnostics.
class ThreadPlan {
 public:
  static constexpr int kRoles = 5;

  /// Reads the scheduling of `roles` from the station namespace (throws ParameterError).
  void read(const ros::NodeHandle& station_nh, std::initializer_list<ThreadRole> roles) {
    for (ThreadRole role : roles) {
      scheduling_[index(role)] = readThreadScheduling(station_nh, role);
      used_[index(role)] = true;
    }
    lock_memory_ = readLockMemory(station_nh);
  }

  /// Whether read() was given `role`.
  bool uses(ThreadRole role) const { return used_[index(role)]; }

  /// Raises roscpp's poll thread of this process to the scheduling of ThreadRole::kTransport
  /// (read() it first); once per process, the first plan that asks; every plan that asked
  /// reports it.
  void raiseTransportThread(const std::string& who) {
    static std::once_flag once;
    std::call_once(once, [&] {
      const station::ThreadScheduling scheduling = scheduling_[index(ThreadRole::kTransport)];
      const bool lock_memory = lock_memory_;
      auto connection = std::make_shared<boost::signals2::connection>();
      *connection = ros::PollManager::instance()->addPollThreadListener(
          [connection, scheduling, lock_memory, who] {
            transportStatus().applyOnThisThread(scheduling, lock_memory, who + " (roscpp poll)");
            connection->disconnect();  // once; signals2 allows it during the call
          });
    });
  }

  /// On the thread of `role`, at its start.
  void applyOnThisThread(ThreadRole role, const std::string& who) {
    status_[index(role)].applyOnThisThread(scheduling_[index(role)], lock_memory_, who);
  }

  /// "<role> thread scheduling" per role that runs.
  void report(diagnostic_updater::DiagnosticStatusWrapper& status) const {
    for (int r = 0; r < kRoles; ++r) {
      if (!used_[r])
        continue;
      const RealTimeStatus& s =
          r == index(ThreadRole::kTransport) ? transportStatus() : status_[r];
      s.report(status, std::string(roleKey(static_cast<ThreadRole>(r))) + " thread");
    }
  }

  /// Whether any thread asked for real-time scheduling and did not get it.
  bool refused() const {
    for (const RealTimeStatus& s : status_)
      if (s.refused())
        return true;
    return used_[index(ThreadRole::kTransport)] && transportStatus().refused();
  }

 private:
  static int index(ThreadRole role) { return static_cast<int>(role); }
  static RealTimeStatus& transportStatus() {
    static RealTimeStatus status;  // the process's one poll thread
    return status;
  }
  std::array<station::ThreadScheduling, kRoles> scheduling_;
  std::array<RealTimeStatus, kRoles> status_;
  std::array<bool, kRoles> used_{};
  bool lock_memory_ = false;  // read(): real_time/lock_memory, true by default
};

}  // namespace nodelets
}  // namespace avatar_telemanip
