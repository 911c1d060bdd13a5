// The daemons' shell: monotonic time, stop signals, real-time setup and a fixed-rate
// loop sleeping to absolute deadlines while it dispatches LCM messages. Only the
// executables include this; the core and the nodes never read a clock.
#pragma once

#include <alloca.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <linux/capability.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "tturt/node/signing.hpp"

namespace tturt::apps {

inline std::int64_t MonotonicNanos() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

inline std::int64_t MonotonicMicros() { return MonotonicNanos() / 1000; }

/// The wall clock, us: the time base of message signatures (hosts agree on it, not on
/// their monotonic clocks).
inline std::int64_t RealtimeMicros() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000LL + ts.tv_nsec / 1000;
}

/// Set by SIGINT / SIGTERM.
// Lockstep: the plant waits for the answer to each state, so a message dropped from a
// full LCM queue (a flood of refused forgeries) would stall the run. Both daemons queue
// this many in lockstep, about 200 bytes each: a flood costs memory while it lasts.
constexpr int kLockstepQueueCapacity = 1 << 18;

inline volatile std::sig_atomic_t g_stop = 0;
/// The signal mask to wait with: SIGINT and SIGTERM are blocked everywhere else, so
/// they arrive only inside the loop's ppoll, never between its g_stop check and the wait.
inline sigset_t g_wait_mask;

/// Call first, before any thread exists (LCM starts one): threads inherit the mask.
inline void InstallStopHandlers() {
  struct sigaction action {};
  action.sa_handler = [](int) { g_stop = 1; };
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, &g_wait_mask);
  sigdelset(&g_wait_mask, SIGINT);
  sigdelset(&g_wait_mask, SIGTERM);
}

/// Ends this process with SIGTERM (its orderly stop) when the parent dies, however it
/// dies: for daemons started by a harness such as tturt sil. Returns false when the
/// parent is already gone.
inline bool StopWithParent() {
  const pid_t parent = getppid();
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  return getppid() == parent;  // it died before the prctl took effect
}

/// Asks for SCHED_FIFO for the calling thread only; says once if it is not permitted and
/// runs anyway. Call after creating lcm::LCM and subscribing: its receive thread then
/// stays at normal priority, so a flood of foreign packets cannot starve the loop.
inline void SetUpRealtimeScheduling(const char* name, bool wanted, int priority, bool quiet) {
  prctl(PR_SET_TIMERSLACK, 1UL);  // wake at the deadline, not up to 50 us after it
  if (!wanted) return;
  sched_param param{};
  param.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (error == 0) {
    if (!quiet) std::fprintf(stderr, "%s: SCHED_FIFO priority %d (the control loop's thread)\n", name, priority);
  } else {
    std::fprintf(stderr, "%s: real-time scheduling not permitted (%s), running at normal priority\n", name,
                 std::strerror(error));
  }
}

/// Pins the calling thread (the loop's) to `cpu` (-1: nothing); says so, or why not.
inline void PinToCpu(const char* name, int cpu, bool quiet) {
  if (cpu < 0) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int error = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (error != 0) std::fprintf(stderr, "%s: cannot pin the loop to core %d (%s)\n", name, cpu, std::strerror(error));
  else if (!quiet) std::fprintf(stderr, "%s: loop pinned to core %d\n", name, cpu);
}

/// Touches `bytes` of stack now, so that the loop's deepest calls do not fault pages in
/// later (they are locked by LockMemory's MCL_CURRENT).
inline void PrefaultStack(std::size_t bytes = 256 * 1024) {
  volatile unsigned char* block = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) block[i] = 0;
}

/// True when locking all present and future memory cannot starve later allocations: an
/// unlimited RLIMIT_MEMLOCK, or CAP_IPC_LOCK in the effective set.
inline bool CanLockAllMemory() {
  rlimit limit{};
  if (getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur == RLIM_INFINITY) return true;
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &header, data) != 0) return false;
  return (data[CAP_IPC_LOCK / 32].effective & (1U << (CAP_IPC_LOCK % 32))) != 0;
}

/// Locks the memory mapped now (MCL_CURRENT: code, data, the prefaulted stack, what the
/// set-up allocated) where that is permitted; says once if it is not. Future mappings
/// are not locked: a foreign packet that makes LCM allocate (a huge declared fragmented
/// message) must neither grow locked memory nor fault it all in (with MCL_FUTURE every
/// such buffer was committed: 145 MB resident under a fragment-header flood).
inline void LockMemory(const char* name, bool wanted, bool quiet) {
  if (!wanted) return;
  PrefaultStack();
  if (!CanLockAllMemory()) {
    std::fprintf(stderr, "%s: memory locking not permitted (no CAP_IPC_LOCK, finite RLIMIT_MEMLOCK), not locked\n",
                 name);
  } else if (mlockall(MCL_CURRENT) != 0) {
    std::fprintf(stderr, "%s: memory locking failed (%s), not locked\n", name, std::strerror(errno));
  } else if (!quiet) {
    std::fprintf(stderr, "%s: memory locked (what is mapped at start)\n", name);
  }
}

/// The stop notice of a daemon with signing: what its signature checks refused.
inline void PrintSignatureRefusals(const char* name, const node::SignatureCounts& c) {
  std::fprintf(stderr, "%s: refused by signature: %lld unsigned, %lld bad, %lld replayed, %lld old\n", name,
               static_cast<long long>(c.unsigned_messages), static_cast<long long>(c.bad_signature),
               static_cast<long long>(c.replayed), static_cast<long long>(c.old));
}

/// Opens LCM or explains why not (a malformed URL, or udpm without a multicast route).
inline bool OpenLcm(lcm::LCM& lc, const char* name, const std::string& url) {
  if (lc.good()) return true;
  std::fprintf(stderr,
               "%s: cannot open LCM at '%s' (see LCM's message above). Check the URL; for udpm:// the "
               "host needs a multicast route, e.g. as root: ip route add 224.0.0.0/4 dev lo\n",
               name, url.c_str());
  return false;
}

/// Handles LCM messages until g_stop (the triggered, lockstep mode: the handlers do the
/// work), waking at least every 100 ms to check it.
inline void RunTriggered(lcm::LCM& lc) {
  const int fd = lc.getFileno();
  while (!g_stop) {
    timespec ts{0, 100000000L};
    pollfd p{fd, POLLIN, 0};
    if (ppoll(&p, 1, &ts, &g_wait_mask) > 0 && (p.revents & POLLIN)) lc.handleTimeout(0);
  }
}

/// The state-triggered loop (loop.tick_on_state): the handlers tick on each new state
/// and return the time of that tick through `last_tick_ns`; when no tick has happened
/// for `quiet_ns`, `clock_tick(now_ns)` runs one from the clock. spin_ns > 0: from
/// spin_ns before the next state is expected (one period after the last tick) on, poll
/// without sleeping (the wake-up latency of a sleeping thread off the state's answer, a
/// core's time for it).
template <typename ClockTick>
void RunStateTriggered(lcm::LCM& lc, const std::int64_t& last_tick_ns, std::int64_t period_ns, std::int64_t quiet_ns,
                       std::int64_t spin_ns, ClockTick&& clock_tick) {
  const int fd = lc.getFileno();
  while (!g_stop) {
    const std::int64_t due = last_tick_ns + quiet_ns, now = MonotonicNanos();
    if (now >= due) {
      clock_tick(now);
      continue;
    }
    const std::int64_t spin_from = last_tick_ns + period_ns - spin_ns;
    const std::int64_t wait = spin_ns > 0 ? std::max<std::int64_t>(0, std::min(due, spin_from) - now) : due - now;
    timespec ts{static_cast<time_t>(wait / 1000000000LL), static_cast<long>(wait % 1000000000LL)};
    pollfd p{fd, POLLIN, 0};
    if (ppoll(&p, 1, &ts, &g_wait_mask) > 0 && (p.revents & POLLIN)) lc.handleTimeout(0);
  }
}

/// What the loop measured for the tick it is about to run.
struct TickTiming {
  std::int64_t now_us;           ///< wake-up time, monotonic
  double period_error_us;        ///< |wake-up - deadline|
  std::int64_t missed_deadlines; ///< deadlines skipped since the previous tick
};

/// Runs tick(TickTiming) at absolute deadlines k * period from the start until
/// g_stop, handling every LCM message that arrives in between. A tick that overruns
/// skips the deadlines already past (they are counted, not run late in a burst).
/// spin_us > 0: sleep only until spin_us before each deadline, then poll without
/// sleeping until it (less wake-up jitter, a core's time).
template <typename Tick>
void RunFixedRate(lcm::LCM& lc, double rate_hz, Tick&& tick, double spin_us = 0.0) {
  const std::int64_t period = static_cast<std::int64_t>(1e9 / rate_hz + 0.5);
  const std::int64_t spin = static_cast<std::int64_t>(spin_us * 1e3);
  const int fd = lc.getFileno();
  std::int64_t deadline = MonotonicNanos() + period;
  std::int64_t missed = 0;
  while (!g_stop) {
    std::int64_t now = MonotonicNanos();
    while (now < deadline && !g_stop) {
      const std::int64_t wait = std::max<std::int64_t>(0, deadline - now - spin);
      timespec ts{static_cast<time_t>(wait / 1000000000LL), static_cast<long>(wait % 1000000000LL)};
      pollfd p{fd, POLLIN, 0};
      if (ppoll(&p, 1, &ts, &g_wait_mask) > 0 && (p.revents & POLLIN)) lc.handleTimeout(0);
      now = MonotonicNanos();
    }
    if (g_stop) break;
    tick(TickTiming{now / 1000, static_cast<double>(now - deadline) / 1e3, missed});
    deadline += period;
    missed = 0;
    const std::int64_t after = MonotonicNanos();
    while (deadline <= after) {
      deadline += period;
      ++missed;
    }
  }
}

}  // namespace tturt::apps
