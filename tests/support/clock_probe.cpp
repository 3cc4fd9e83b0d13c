// clock_probe: reads every wall clock and the monotonic ones, for test_clock_shift (run
// with tests/support/clock_shift.c preloaded). `clock_probe T...`: at each T seconds of
// CLOCK_MONOTONIC after its start, one line of
//   realtime realtime_coarse system_clock gettimeofday timespec_get time monotonic boottime
// in ns (time() in s), read in that order. std::chrono::system_clock is libstdc++'s
// (it calls clock_gettime from libstdc++.so, through the dynamic linker).
//
// `clock_probe wait`: how long [ns of CLOCK_MONOTONIC] a pthread_cond_timedwait on a
// default (CLOCK_REALTIME) condition variable with a deadline 0.2 s after a
// clock_gettime(CLOCK_REALTIME) took, as Cyclone DDS waits, and a
// std::condition_variable::wait_until(system_clock::now() + 0.2 s), and on a CLOCK_MONOTONIC
// condition variable with a deadline 0.2 s ahead on that clock: one line of three.
#include <sys/time.h>
#include <time.h>

#include <pthread.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

namespace {

std::int64_t ns(const timespec& ts) { return std::int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec; }

std::int64_t read(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return ns(ts);
}

// 0.2 s from now on `clock`, as a deadline.
timespec in_200ms(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  t.tv_nsec += 200000000;
  if (t.tv_nsec >= 1000000000) {
    t.tv_nsec -= 1000000000;
    ++t.tv_sec;
  }
  return t;
}

int waits() {
  pthread_mutex_t m = PTHREAD_MUTEX_INITIALIZER;
  pthread_cond_t c = PTHREAD_COND_INITIALIZER;
  const timespec deadline = in_200ms(CLOCK_REALTIME);
  std::int64_t t0 = read(CLOCK_MONOTONIC);
  pthread_mutex_lock(&m);
  while (pthread_cond_timedwait(&c, &m, &deadline) == 0) {
  }
  pthread_mutex_unlock(&m);
  const std::int64_t cond_ns = read(CLOCK_MONOTONIC) - t0;

  std::mutex mutex;
  std::condition_variable cv;
  std::unique_lock<std::mutex> lock(mutex);
  const auto until = std::chrono::system_clock::now() + std::chrono::milliseconds(200);
  t0 = read(CLOCK_MONOTONIC);
  while (cv.wait_until(lock, until) != std::cv_status::timeout) {
  }
  const std::int64_t cv_ns = read(CLOCK_MONOTONIC) - t0;

  // A CLOCK_MONOTONIC condition variable (pthread_condattr_setclock): its deadline is not shifted.
  pthread_condattr_t attr;
  pthread_condattr_init(&attr);
  pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
  pthread_cond_t mc;
  pthread_cond_init(&mc, &attr);
  pthread_condattr_destroy(&attr);
  const timespec mono_deadline = in_200ms(CLOCK_MONOTONIC);
  t0 = read(CLOCK_MONOTONIC);
  pthread_mutex_lock(&m);
  while (pthread_cond_timedwait(&mc, &m, &mono_deadline) == 0) {
  }
  pthread_mutex_unlock(&m);
  const std::int64_t mono_ns = read(CLOCK_MONOTONIC) - t0;
  pthread_cond_destroy(&mc);
  std::printf("%lld %lld %lld\n", static_cast<long long>(cond_ns), static_cast<long long>(cv_ns),
              static_cast<long long>(mono_ns));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "wait") == 0) return waits();
  const std::int64_t start = read(CLOCK_MONOTONIC);
  for (int k = 1; k < argc; ++k) {
    char* end = nullptr;
    const double at_s = std::strtod(argv[k], &end);
    if (end == argv[k] || *end != '\0' || !(at_s >= 0 && at_s < 3600)) {
      std::fprintf(stderr, "clock_probe: '%s' is not a time in [0, 3600) s\n", argv[k]);
      return 2;
    }
    const std::int64_t at = start + static_cast<std::int64_t>(at_s * 1e9);
    for (std::int64_t now = read(CLOCK_MONOTONIC); now < at; now = read(CLOCK_MONOTONIC)) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(at - now));
    }
    const std::int64_t realtime = read(CLOCK_REALTIME);
    const std::int64_t coarse = read(CLOCK_REALTIME_COARSE);
    const std::int64_t system =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    timeval tv{};
    gettimeofday(&tv, nullptr);
    timespec ts{};
    timespec_get(&ts, TIME_UTC);
    const std::int64_t seconds = time(nullptr);
    const std::int64_t monotonic = read(CLOCK_MONOTONIC);
    const std::int64_t boottime = read(CLOCK_BOOTTIME);
    std::printf("%lld %lld %lld %lld %lld %lld %lld %lld\n", static_cast<long long>(realtime),
                static_cast<long long>(coarse), static_cast<long long>(system),
                static_cast<long long>(std::int64_t{tv.tv_sec} * 1000000000 + std::int64_t{tv.tv_usec} * 1000),
                static_cast<long long>(ns(ts)), static_cast<long long>(seconds), static_cast<long long>(monotonic),
                static_cast<long long>(boottime));
  }
  return 0;
}
