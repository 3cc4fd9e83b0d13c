#include "convoy/runtime/realtime.hpp"

#include <dirent.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <cstring>
#include <ctime>

namespace convoy::runtime {

ProcessSetup prepare_process() {
  ProcessSetup s;
  // Freed memory stays in the heap (no trim back to the kernel) and big blocks come from
  // the heap too (no mmap per allocation): both would page-fault again later.
  s.malloc_tuned = mallopt(M_TRIM_THRESHOLD, -1) == 1 && mallopt(M_MMAP_MAX, 0) == 1 &&
                   mallopt(M_ARENA_MAX, 1) == 1;
  if (!s.malloc_tuned) s.warnings.emplace_back("mallopt refused; the heap may trim or mmap after init");
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    s.memory_locked = true;
  } else {
    s.warnings.push_back(std::string("mlockall failed (") + std::strerror(errno) +
                         "): pages can be swapped out and fault back in; run as root or raise "
                         "LimitMEMLOCK (systemd) / memlock (limits.conf)");
  }
  return s;
}

namespace {
// Touches `bytes` of the calling thread's stack so its pages are resident (and, with
// mlockall, locked) before the first activation. noinline: the array must really live
// on this frame.
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kMax = 1024 * 1024;
  unsigned char buf[kMax];
  const std::size_t n = bytes < kMax ? bytes : kMax;
  std::memset(buf, 0, n);
  asm volatile("" : : "r"(buf) : "memory");  // the writes must happen
}
}  // namespace

ThreadSetup prepare_thread(const TaskSpec& spec, std::size_t stack_bytes) {
  ThreadSetup r;
  const std::string name(spec.name.substr(0, 15));
  pthread_setname_np(pthread_self(), name.c_str());

  if (spec.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(spec.cpu, &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (e == 0) {
      r.pinned = true;
    } else {
      r.warning = "CPU " + std::to_string(spec.cpu) + " refused (" + std::strerror(e) + ")";
    }
  }
  if (spec.priority > 0) {
    sched_param sp{};
    sp.sched_priority = spec.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (e == 0) {
      r.realtime = true;
    } else {
      if (!r.warning.empty()) r.warning += "; ";
      r.warning += "SCHED_FIFO " + std::to_string(spec.priority) + " refused (" + std::strerror(e) +
                   "), running SCHED_OTHER";
    }
  }
  // Timer slack (50 us by default for SCHED_OTHER) would be added to every wake-up.
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  prefault_stack(stack_bytes);
  return r;
}

namespace {

std::string thread_sched_once(const std::string& comm) {
  DIR* dir = opendir("/proc/self/task");
  if (!dir) return "";
  std::string found;
  while (const dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream f(std::string("/proc/self/task/") + e->d_name + "/comm");
    std::string name;
    if (!std::getline(f, name) || name != comm) continue;
    const pid_t tid = static_cast<pid_t>(std::atoi(e->d_name));
    sched_param sp{};
    const int policy = sched_getscheduler(tid);
    if (policy < 0 || sched_getparam(tid, &sp) != 0) continue;
    switch (policy) {
      case SCHED_FIFO: found = "SCHED_FIFO " + std::to_string(sp.sched_priority); break;
      case SCHED_RR: found = "SCHED_RR " + std::to_string(sp.sched_priority); break;
      case SCHED_OTHER: found = "SCHED_OTHER"; break;
      default: found = "policy " + std::to_string(policy); break;
    }
    break;
  }
  closedir(dir);
  return found;
}

}  // namespace

std::string thread_sched(const std::string& comm, std::int64_t wait_ns) {
  const std::int64_t until = now_ns() + wait_ns;
  for (;;) {
    std::string found = thread_sched_once(comm);
    if (!found.empty() || now_ns() >= until) return found;
    const timespec ms{0, 1'000'000};
    nanosleep(&ms, nullptr);
  }
}

bool fifo_permitted(int priority) {
  int policy = 0;
  sched_param old{};
  if (pthread_getschedparam(pthread_self(), &policy, &old) != 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) return false;
  (void)pthread_setschedparam(pthread_self(), policy, &old);
  return true;
}

std::int64_t PeriodicRelease::wait(TaskStats& stats) noexcept {
  next_ns_ += period_ns_;
  std::int64_t now = now_ns();
  // Releases that are wholly in the past are skipped, not run back to back.
  if (now >= next_ns_ + period_ns_) {
    const std::int64_t skip = (now - next_ns_) / period_ns_;
    next_ns_ += skip * period_ns_;
    stats.missed_deadlines.fetch_add(static_cast<std::uint64_t>(skip), std::memory_order_relaxed);
    stats.missed_in_a_row.fetch_add(static_cast<std::uint32_t>(skip), std::memory_order_relaxed);
  }
  if (now < next_ns_) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(next_ns_ / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(next_ns_ % 1'000'000'000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    now = now_ns();
  }
  stats.wakeup.record(now - next_ns_);
  return next_ns_;
}

void PeriodicRelease::finish(TaskStats& stats, std::int64_t release_ns, std::int64_t start_ns,
                             std::int64_t end_ns, std::int64_t budget_ns) const noexcept {
  const std::int64_t exec = end_ns - start_ns;
  stats.exec.record(exec);
  stats.activations.fetch_add(1, std::memory_order_relaxed);
  if (exec > (budget_ns > 0 ? budget_ns : period_ns_)) stats.overruns.fetch_add(1, std::memory_order_relaxed);
  // The implicit deadline of an activation is its next release.
  if (end_ns > release_ns + period_ns_) {
    stats.missed_deadlines.fetch_add(1, std::memory_order_relaxed);
    stats.missed_in_a_row.fetch_add(1, std::memory_order_relaxed);
  } else {
    stats.missed_in_a_row.store(0, std::memory_order_relaxed);
  }
}

}  // namespace convoy::runtime
