#include "avatar_telemanip/station/thread_scheduling.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "avatar_telemanip/plant/enum_names.h"

namespace avatar_telemanip {
namespace station {
namespace {

constexpr int kCapIpcLock = 14;  // linux/capability.h
constexpr int kCapSysNice = 23;

/// Whether the calling process holds the capability in its effective set (/proc/self/status).
bool hasCapability(int capability) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("CapEff:", 0) != 0)
      continue;
    const std::uint64_t mask = std::stoull(line.substr(7), nullptr, 16);
    return (mask >> capability) & 1U;
  }
  return false;
}

std::string rlimitText(int resource) {
  rlimit limit{};
  if (getrlimit(resource, &limit) != 0)
    return "unknown";
  if (limit.rlim_cur == RLIM_INFINITY)
    return "unlimited";
  return std::to_string(limit.rlim_cur);
}

int toNative(SchedulingPolicy policy) {
  switch (policy) {
    case SchedulingPolicy::kFifo:
      return SCHED_FIFO;
    case SchedulingPolicy::kRoundRobin:
      return SCHED_RR;
    case SchedulingPolicy::kOther:
      break;
  }
  return SCHED_OTHER;
}

std::string cpuList(const std::vector<int>& cpus) {
  std::ostringstream out;
  for (std::size_t i = 0; i < cpus.size(); ++i)
    out << (i ? "," : "") << cpus[i];
  return out.str();
}

}  // namespace

SchedulingPolicy parseSchedulingPolicy(const std::string& name) {
  if (name == "other")
    return SchedulingPolicy::kOther;
  if (name == "fifo")
    return SchedulingPolicy::kFifo;
  if (name == "rr")
    return SchedulingPolicy::kRoundRobin;
  throw std::invalid_argument("scheduling policy '" + name + "' is none of other, fifo, rr");
}

const char* toString(SchedulingPolicy policy) {
  static constexpr EnumName<SchedulingPolicy> kNames[] = {
      {SchedulingPolicy::kOther, "SCHED_OTHER"},
      {SchedulingPolicy::kFifo, "SCHED_FIFO"},
      {SchedulingPolicy::kRoundRobin, "SCHED_RR"},
  };
  return nameOf(policy, kNames);
}

void ThreadScheduling::check() const {
  if (policy == SchedulingPolicy::kOther) {
    if (priority != 0)
      throw std::invalid_argument("priority " + std::to_string(priority) +
                                  " with policy other (which takes 0)");
  } else if (priority < 1 || priority > 98) {
    throw std::invalid_argument("priority " + std::to_string(priority) + " outside 1..98 for " +
                                toString(policy) + " (99 is the kernel's own threads')");
  }
  for (std::size_t i = 0; i < cpus.size(); ++i) {
    if (cpus[i] < 0 || cpus[i] >= CPU_SETSIZE)
      throw std::invalid_argument("CPU " + std::to_string(cpus[i]) + " is not a CPU number");
    if (std::count(cpus.begin(), cpus.end(), cpus[i]) > 1)
      throw std::invalid_argument("CPU " + std::to_string(cpus[i]) + " is listed twice");
  }
}

SchedulingOutcome applyToThisThread(const ThreadScheduling& scheduling) {
  SchedulingOutcome outcome;
  int inherited_policy = SCHED_OTHER;
  sched_param inherited{};
  pthread_getschedparam(pthread_self(), &inherited_policy, &inherited);
  const bool inherited_rt = inherited_policy == SCHED_FIFO || inherited_policy == SCHED_RR;
  const int requested = scheduling.policy == SchedulingPolicy::kOther ? 0 : scheduling.priority;
  sched_param param{};
  param.sched_priority = scheduling.priority;
  int policy = toNative(scheduling.policy);
  if (inherited_rt && inherited.sched_priority > requested) {
    policy = inherited_policy;
    param = inherited;
    std::ostringstream n;
    n << "kept the inherited " << (inherited_policy == SCHED_FIFO ? "SCHED_FIFO " : "SCHED_RR ")
      << inherited.sched_priority << " (above the requested " << toString(scheduling.policy)
      << " " << requested << "): the process was started at a real-time priority";
    outcome.note = n.str();
  }
  const int policy_error = pthread_setschedparam(pthread_self(), policy, &param);
  outcome.policy_applied = policy_error == 0;
  if (!outcome.policy_applied) {
    std::ostringstream p;
    p << toString(scheduling.policy) << " " << scheduling.priority << " refused ("
      << std::strerror(policy_error) << ")";
    if (policy_error == EPERM) {
      p << ": the process has no CAP_SYS_NICE"
        << (hasCapability(kCapSysNice) ? " in effect" : "") << " and RLIMIT_RTPRIO is "
        << rlimitText(RLIMIT_RTPRIO) << "; to permit it, add the line '<user> - rtprio 98' to "
        << "/etc/security/limits.d/99-realtime.conf and log in again (or run the station as a "
        << "user of a group given that limit)";
    }
    outcome.problem = p.str();
  }
  outcome.affinity_applied = true;
  if (!scheduling.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : scheduling.cpus)
      CPU_SET(cpu, &set);
    const int affinity_error = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    outcome.affinity_applied = affinity_error == 0;
    if (!outcome.affinity_applied) {
      if (!outcome.problem.empty())
        outcome.problem += "; ";
      outcome.problem += "CPU affinity " + cpuList(scheduling.cpus) + " refused (" +
                         std::strerror(affinity_error) + "; this machine has " +
                         std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " CPUs online)";
    }
  }
  return outcome;
}

MemoryLockOutcome lockMemoryOnce() {
  static std::once_flag once;
  static MemoryLockOutcome outcome;
  std::call_once(once, [] {
    rlimit limit{};
    const bool unlimited = getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur == RLIM_INFINITY;
    if (!unlimited && !hasCapability(kCapIpcLock)) {
      outcome.problem = "memory not locked: no CAP_IPC_LOCK and RLIMIT_MEMLOCK is " +
                        rlimitText(RLIMIT_MEMLOCK) +
                        " bytes (a limited lock would make later allocations fail); to permit "
                        "it, add the line '<user> - memlock unlimited' to "
                        "/etc/security/limits.d/99-realtime.conf and log in again";
      return;
    }
    // MCL_ONFAULT: a page is locked once it is touched, so the process does not fault in every
    // mapping it has (each thread's 8 MiB stack: a station manager went from 35 to 300 MiB
    // resident without it); the 1 kHz threads prefault what they use (prefaultStack()).
    if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) != 0) {
      outcome.problem = std::string("mlockall failed: ") + std::strerror(errno);
      return;
    }
    outcome.locked = true;
  });
  return outcome;
}

__attribute__((noinline)) void prefaultStack(std::size_t bytes) {
  // Frames of a fixed 16 KiB each, one byte written per page; the compiler barriers keep the
  // writes and keep this frame alive across the recursive call (no tail call reusing it).
  constexpr std::size_t kChunk = 16 * 1024;
  unsigned char chunk[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 4096)
    chunk[i] = 0;
  asm volatile("" : : "r"(chunk) : "memory");
  if (bytes > kChunk)
    prefaultStack(bytes - kChunk);
  asm volatile("" : : "r"(chunk) : "memory");
}

std::string describeThisThread() {
  int policy = 0;
  sched_param param{};
  std::ostringstream out;
  if (pthread_getschedparam(pthread_self(), &policy, &param) != 0)
    return "unknown";
  out << (policy == SCHED_FIFO ? "SCHED_FIFO" : policy == SCHED_RR ? "SCHED_RR" : "SCHED_OTHER");
  if (policy != SCHED_OTHER)
    out << " " << param.sched_priority;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) == 0) {
    std::vector<int> cpus;
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set))
        cpus.push_back(c);
    out << " on CPUs " << cpuList(cpus);
  }
  return out.str();
}

}  // namespace station
}  // namespace avatar_telemanip
