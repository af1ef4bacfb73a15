// station/thread_scheduling: the values a station may ask for, a thread that gets them, a process
// that may not (a child without CAP_SYS_NICE and with RLIMIT_RTPRIO 0, as an unprivileged user
// runs) and the line that would permit it, the memory lock refused where it is limited, and a
// prefaulted stack that a deep call no longer faults in.
#include <gtest/gtest.h>

#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "avatar_telemanip/station/thread_scheduling.h"

namespace avatar_telemanip {
namespace station {
namespace {

TEST(ThreadScheduling, PoliciesParseAndAWrongNameIsRefusedNamingIt) {
  EXPECT_EQ(parseSchedulingPolicy("fifo"), SchedulingPolicy::kFifo);
  EXPECT_EQ(parseSchedulingPolicy("rr"), SchedulingPolicy::kRoundRobin);
  EXPECT_EQ(parseSchedulingPolicy("other"), SchedulingPolicy::kOther);
  try {
    parseSchedulingPolicy("FIFO");
    FAIL() << "FIFO accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'FIFO'"), std::string::npos) << e.what();
  }
}

TEST(ThreadScheduling, PrioritiesAndCpusOutsideTheirRangeAreRefused) {
  ThreadScheduling s;
  s.policy = SchedulingPolicy::kFifo;
  s.priority = 80;
  EXPECT_NO_THROW(s.check());
  for (int bad : {0, 99, -3}) {
    s.priority = bad;
    EXPECT_THROW(s.check(), std::invalid_argument) << bad;
  }
  s.policy = SchedulingPolicy::kOther;
  s.priority = 5;
  EXPECT_THROW(s.check(), std::invalid_argument);
  s.priority = 0;
  s.cpus = {0, 0};
  EXPECT_THROW(s.check(), std::invalid_argument);
  s.cpus = {-1};
  EXPECT_THROW(s.check(), std::invalid_argument);
}

TEST(ThreadScheduling, AThreadRunsOnTheCpuItAskedFor) {
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  const int last = static_cast<int>(cpus) - 1;
  int ran_on = -1;
  SchedulingOutcome outcome;
  std::thread t([&] {
    ThreadScheduling s;
    s.cpus = {last};
    outcome = applyToThisThread(s);
    sched_yield();
    ran_on = sched_getcpu();
  });
  t.join();
  EXPECT_TRUE(outcome.policy_applied) << outcome.problem;
  EXPECT_TRUE(outcome.affinity_applied) << outcome.problem;
  EXPECT_EQ(ran_on, last);
}

TEST(ThreadScheduling, ACpuThatIsNotThereIsReportedAndNothingElseChanges) {
  SchedulingOutcome outcome;
  std::string described;
  std::thread t([&] {
    ThreadScheduling s;
    s.cpus = {static_cast<int>(sysconf(_SC_NPROCESSORS_CONF)) + 7};
    outcome = applyToThisThread(s);
    described = describeThisThread();
  });
  t.join();
  EXPECT_FALSE(outcome.affinity_applied);
  EXPECT_NE(outcome.problem.find("CPU affinity"), std::string::npos) << outcome.problem;
  EXPECT_EQ(described.rfind("SCHED_OTHER", 0), 0u) << described;
}

/// In a child process: drops CAP_SYS_NICE and CAP_IPC_LOCK from every capability set, sets
/// RLIMIT_RTPRIO to 0 and RLIMIT_MEMLOCK to 64 KiB (an unprivileged user's), then runs `body`;
/// the child's exit status is body's result (0 passes). Returns the status.
template <typename Body>
int inUnprivilegedChild(Body&& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[2]{};
    if (syscall(SYS_capget, &header, data) != 0)
      _exit(90);
    for (int cap : {CAP_SYS_NICE, CAP_IPC_LOCK}) {
      data[cap / 32].effective &= ~(1U << (cap % 32));
      data[cap / 32].permitted &= ~(1U << (cap % 32));
      data[cap / 32].inheritable &= ~(1U << (cap % 32));
    }
    if (syscall(SYS_capset, &header, data) != 0)
      _exit(91);
    const rlimit rtprio{0, 0};
    const rlimit memlock{64 * 1024, 64 * 1024};
    if (setrlimit(RLIMIT_RTPRIO, &rtprio) != 0 || setrlimit(RLIMIT_MEMLOCK, &memlock) != 0)
      _exit(92);
    _exit(body());
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

TEST(ThreadScheduling, WhereTheProcessMayNotItKeepsSchedOtherAndSaysWhatWouldPermitIt) {
  const int status = inUnprivilegedChild([] {
    ThreadScheduling s;
    s.policy = SchedulingPolicy::kFifo;
    s.priority = 80;
    const SchedulingOutcome outcome = applyToThisThread(s);
    if (outcome.policy_applied)
      return 1;
    if (outcome.problem.find("RLIMIT_RTPRIO is 0") == std::string::npos)
      return 2;
    if (outcome.problem.find("rtprio 98") == std::string::npos ||
        outcome.problem.find("/etc/security/limits.d/") == std::string::npos)
      return 3;
    if (describeThisThread().rfind("SCHED_OTHER", 0) != 0)
      return 4;
    const MemoryLockOutcome memory = lockMemoryOnce();
    if (memory.locked)
      return 5;
    if (memory.problem.find("memlock unlimited") == std::string::npos)
      return 6;
    return 0;
  });
  EXPECT_EQ(status, 0) << "1: raised anyway; 2-3: the problem does not name the limit and the "
                          "line; 4: the thread left SCHED_OTHER; 5-6: memory locked under a "
                          "limit or not said why; 9x: the child could not drop its privileges";
}

TEST(ThreadScheduling, WithThePermissionTheThreadRunsSchedFifoAtItsPriority) {
  // As root (or with CAP_SYS_NICE / an rtprio limit) the thread is raised; without, the refusal
  // names the limit. Either way the outcome agrees with what the kernel reports.
  SchedulingOutcome outcome;
  std::string described;
  std::thread t([&] {
    ThreadScheduling s;
    s.policy = SchedulingPolicy::kFifo;
    s.priority = 11;
    outcome = applyToThisThread(s);
    described = describeThisThread();
  });
  t.join();
  if (outcome.policy_applied) {
    EXPECT_EQ(described.rfind("SCHED_FIFO 11", 0), 0u) << described;
    EXPECT_TRUE(outcome.problem.empty()) << outcome.problem;
  } else {
    EXPECT_EQ(described.rfind("SCHED_OTHER", 0), 0u) << described;
    EXPECT_NE(outcome.problem.find("RLIMIT_RTPRIO"), std::string::npos) << outcome.problem;
  }
}

TEST(ThreadScheduling, AThreadNeverGoesBelowTheRealTimePriorityItInherited) {
  // The process raised by a launch prefix (here: this test thread at SCHED_RR 30 where
  // permitted): a thread asking for less keeps what it inherited, so it cannot be starved by
  // its manager's main thread.
  SchedulingOutcome raised;
  SchedulingOutcome lowered;
  std::string described;
  std::thread t([&] {
    ThreadScheduling high;
    high.policy = SchedulingPolicy::kRoundRobin;
    high.priority = 30;
    raised = applyToThisThread(high);
    std::thread inner([&] {
      ThreadScheduling low;
      low.policy = SchedulingPolicy::kFifo;
      low.priority = 20;
      lowered = applyToThisThread(low);
      described = describeThisThread();
    });
    inner.join();
  });
  t.join();
  if (!raised.policy_applied) {
    // Unprivileged: nothing is inherited, and the request is refused as in the test above.
    EXPECT_FALSE(lowered.policy_applied);
    EXPECT_TRUE(lowered.note.empty()) << lowered.note;
    return;
  }
  EXPECT_TRUE(lowered.policy_applied) << lowered.problem;
  EXPECT_EQ(described.rfind("SCHED_RR 30", 0), 0u) << described;
  EXPECT_NE(lowered.note.find("kept the inherited SCHED_RR 30"), std::string::npos) << lowered.note;
}

/// Minor page faults of the calling thread.
long minorFaults() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

__attribute__((noinline)) void useStack(std::size_t bytes) {
  unsigned char chunk[8192];
  for (std::size_t i = 0; i < sizeof(chunk); i += 512)
    chunk[i] = static_cast<unsigned char>(i);
  asm volatile("" : : "r"(chunk) : "memory");
  if (bytes > sizeof(chunk))
    useStack(bytes - sizeof(chunk));
  asm volatile("" : : "r"(chunk) : "memory");
}

/// Runs `body` on a thread whose stack is freshly mapped memory (glibc would otherwise hand a new
/// thread the cached, already faulted-in stack of one that ended).
template <typename Body>
void onFreshStack(Body body) {
  constexpr std::size_t kStack = 1024 * 1024;
  void* stack = mmap(nullptr, kStack, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(stack, MAP_FAILED);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstack(&attr, stack, kStack);
  pthread_t thread;
  auto trampoline = [](void* arg) -> void* {
    (*static_cast<Body*>(arg))();
    return nullptr;
  };
  ASSERT_EQ(pthread_create(&thread, &attr, trampoline, &body), 0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  munmap(stack, kStack);
}

TEST(ThreadScheduling, APrefaultedStackTakesADeepCallWithoutPageFaults) {
  constexpr std::size_t kDepth = 192 * 1024;  // below the 256 KiB prefaulted
  long cold = 0, warm = 0;
  onFreshStack([&] {
    const long before = minorFaults();
    useStack(kDepth);
    cold = minorFaults() - before;
  });
  onFreshStack([&] {
    prefaultStack();
    const long before = minorFaults();
    useStack(kDepth);
    warm = minorFaults() - before;
  });
  EXPECT_GE(cold, 24) << "a fresh stack faults a page in per 4 KiB";
  EXPECT_LE(warm, 2) << "cold " << cold;
}

}  // namespace
}  // namespace station
}  // namespace avatar_telemanip
