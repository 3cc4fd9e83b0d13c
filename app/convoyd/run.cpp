// convoyd's life: init, the threads of the schedule, the switch to run, waiting for
// signals, the controlled stop, the join, and the report.
#include "convoyd/run.hpp"

#include <sys/resource.h>
#include <unistd.h>
#include <systemd/sd-daemon.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <thread>
#include <vector>

#include "convoy/runtime/alloc_hook.hpp"
#include "convoyd/report.hpp"

namespace convoy::convoyd {

namespace {

// Signals are taken synchronously by the main thread only (sigtimedwait); every thread
// started later inherits the mask, and Cyclone's threads block all signals themselves.
// Linux queues a blocked signal even when its disposition is SIG_IGN (as for a job a
// shell starts in the background), so sigtimedwait still sees it. Blocked before
// start-up: a stop asked for while DDS comes up is kept and honoured on the first wait.
sigset_t block_signals() {
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  return sigs;
}

// Start-up stays stoppable: while init runs (files, DDS, the HAL's devices, any of which
// can be slow or hang in the kernel), a watcher thread takes the blocked signals. A stop
// asked for then ends the process at once with 128 + the signal's number: nothing has
// been commanded yet (the backend is activated only after init), and the kernel closes
// what init opened. Once init is done the watcher hands over; a signal it took in that
// instant is sent again, to be taken by wait_for_stop.
class StartupWatch {
 public:
  explicit StartupWatch(const sigset_t& sigs) : sigs_(sigs), thread_([this] { watch(); }) {}
  ~StartupWatch() { hand_over(); }
  StartupWatch(const StartupWatch&) = delete;
  StartupWatch& operator=(const StartupWatch&) = delete;

  void hand_over() {
    int expected = kStarting;
    if (!phase_.compare_exchange_strong(expected, kHandedOver) && expected == kAborting) {
      for (;;) pause();  // the watcher is ending the process
    }
    if (thread_.joinable()) thread_.join();
  }

 private:
  static constexpr int kStarting = 0, kHandedOver = 1, kAborting = 2;

  void watch() {
    pthread_setname_np(pthread_self(), "startup_watch");
    while (phase_.load(std::memory_order_acquire) == kStarting) {
      timespec wait{0, 20'000'000};
      const int s = sigtimedwait(&sigs_, nullptr, &wait);
      if (s != SIGINT && s != SIGTERM) continue;  // SIGUSR1 (reset) means nothing before the run
      int expected = kStarting;
      if (phase_.compare_exchange_strong(expected, kAborting)) {
        char msg[96];
        const int n = std::snprintf(msg, sizeof msg, "convoyd: start-up interrupted by %s; nothing was commanded\n",
                                    s == SIGINT ? "SIGINT" : "SIGTERM");
        (void)!write(STDERR_FILENO, msg, static_cast<std::size_t>(n));
        _exit(128 + s);
      }
      kill(getpid(), s);  // handed over meanwhile: the main thread's wait takes it
    }
  }

  sigset_t sigs_;
  std::atomic<int> phase_{kStarting};
  std::thread thread_;
};

void warn_scheduling(const std::array<runtime::ThreadSetup, kTaskCount>& threads) {
  bool any_rt_refused = false;
  for (std::size_t k = 0; k < kTaskCount; ++k) {
    if (threads[k].warning.empty()) continue;
    const auto& spec = kSchedule[k].spec;
    std::fprintf(stderr, "convoyd: warning: task %.*s: %s\n", static_cast<int>(spec.name.size()), spec.name.data(),
                 threads[k].warning.c_str());
    any_rt_refused = any_rt_refused || (spec.priority > 0 && !threads[k].realtime);
  }
  if (any_rt_refused) {
    std::fprintf(stderr, "convoyd: warning: real-time scheduling refused; running SCHED_OTHER without timing "
                         "guarantees (grant CAP_SYS_NICE / LimitRTPRIO, or an RT budget under cgroup v1)\n");
  }
}

// SIGINT/SIGTERM or the end of --profile; SIGUSR1 asks for a reset out of SAFE_STOP.
int wait_for_stop(Process& p, const sigset_t& sigs, double profile_s) {
  const std::int64_t end_ns = profile_s > 0.0 ? p.t0_ns + static_cast<std::int64_t>(profile_s * 1e9) : 0;
  for (;;) {
    timespec wait{0, 100'000'000};
    const int s = sigtimedwait(&sigs, nullptr, &wait);
    if (s == SIGINT || s == SIGTERM) return s;
    if (s == SIGUSR1) p.ch.reset_generation.fetch_add(1, std::memory_order_acq_rel);
    if (end_ns && runtime::now_ns() >= end_ns) return 0;
  }
}

// The stop command is repeated for shutdown_stop_s, so a lost frame does not leave the
// truck running on its last setpoint.
void hold_stop(const Process& p) {
  const auto hold = static_cast<long>(p.setup.cfg.runtime.shutdown_stop_s * 1e9);
  timespec ts{hold / 1'000'000'000, hold % 1'000'000'000};
  while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
  }
}

// Close DDS before reading what its listener wrote (the table, the latency histogram):
// deleting the link waits for a listener call in progress.
void close_link(Setup& su, RunFacts& f) {
  if (!su.link) return;
  for (std::size_t i = 0; i <= static_cast<std::size_t>(comms::kMaxTrucks); ++i) {
    f.deadline_missed[i] = su.link->events().deadline_missed[i].load();
    f.liveliness_lost[i] = su.link->events().liveliness_lost[i].load();
  }
  f.dds_write_errors = su.link->write_errors();
  const int self = su.cfg.runtime.truck_index;
  f.clocks[0] = su.link->clock_report(self - 1, runtime::now_ns());
  f.clocks[1] = su.link->clock_report(self + 1, runtime::now_ns());
  f.clock_rejected = su.link->events().clock_rejected.load();
  f.clock_replies_sent = su.link->events().clock_replies_sent.load();
  su.link.reset();
}

class Threads {
 public:
  Threads(Process& p, RunFacts& f) {
    threads_.reserve(kTaskCount);
    for (const Task& t : kSchedule) {
      threads_.emplace_back([&p, &f, &t] {
        f.threads[static_cast<std::size_t>(t.id)] = runtime::prepare_thread(t.spec);
        t.run(p);  // sets itself up, then waits in periodic() for the run switch
      });
    }
    while (p.tasks_ready.load(std::memory_order_acquire) < static_cast<int>(kTaskCount)) {
      timespec ts{0, 1'000'000};
      nanosleep(&ts, nullptr);
    }
  }
  void join() {
    for (auto& th : threads_) th.join();
    threads_.clear();
  }

 private:
  std::vector<std::thread> threads_;
};

}  // namespace

int run(const Options& o) {
  const sigset_t sigs = block_signals();
  Setup su;
  StartupWatch watch(sigs);
  try {
    su = init(o);
    watch.hand_over();
  } catch (const StartupError& e) {
    std::fprintf(stderr, "convoyd: start-up failed: %s\n", e.message.c_str());
    return kExitStartup;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoyd: start-up failed: %s\n", e.what());
    return kExitStartup;
  }
  const runtime::ProcessSetup ps = runtime::prepare_process();
  for (const auto& w : ps.warnings) std::fprintf(stderr, "convoyd: warning: %s\n", w.c_str());

  auto process = std::make_unique<Process>(su);
  Process& p = *process;
  // The masked clouds' points, reserved before any thread runs: the perception task
  // fills them and never allocates.
  if (su.lidar) p.ch.cloud.prepare_slots([](MaskedCloud& m) { perception::reserve_cloud(m.cloud); });
  // The link goes before the process it writes into (Cyclone waits for a running
  // listener when the link is deleted).
  struct LinkCloser {
    Setup& su;
    ~LinkCloser() { su.link.reset(); }
  } link_closer{su};
  su.receive->process.store(&p, std::memory_order_release);
  if (su.can_tap) su.can_tap->process.store(&p, std::memory_order_release);
  RunFacts f;
  f.memory_locked = ps.memory_locked;
  Threads threads(p, f);
  warn_scheduling(f.threads);

  // The allocation counter proves itself before it is trusted.
  f.counter_ok = runtime::alloc::self_test();
  p.t0_ns = runtime::now_ns() + 2'000'000;
  p.t0_real_ns = runtime::realtime_ns() + 2'000'000;
  if (su.link) su.link->set_wire_clock(p.t0_real_ns - p.t0_ns);  // the clock our sample times are on
  p.ch.hb_release_ns = p.t0_ns + task(TaskId::kControl).spec.offset_ns - su.control_period_ns;
  p.ch.hb_end_ns = p.t0_ns + task(TaskId::kControl).spec.offset_ns;
  const bool refuse = runtime::alloc::available() && !f.counter_ok;
  if (refuse || su.backend->activate(p.t0_ns) != hal::ReturnType::kOk) {
    std::fprintf(stderr, "convoyd: %s\n", refuse ? "allocation counter self-test failed; refusing to run unverified"
                                                 : su.backend->error().c_str());
    p.life.store(Lifecycle::kAborted, std::memory_order_release);
    threads.join();
    if (su.can_tap) su.can_tap->process.store(nullptr, std::memory_order_release);
    (void)su.backend->deactivate();
    return refuse ? kExitInternal : kExitStartup;
  }

  // ---- the switch to run: nothing below allocates until the tasks are joined. ----
  rusage ru0{};
  getrusage(RUSAGE_SELF, &ru0);
  const std::int64_t allocs0 = runtime::alloc::process_count();
  p.life.store(Lifecycle::kRunning, std::memory_order_release);
  sd_notify(0, "READY=1");
  f.stop_signal = wait_for_stop(p, sigs, o.profile_s);
  p.life.store(Lifecycle::kStopping, std::memory_order_release);
  hold_stop(p);
  f.run_end_ns = runtime::now_ns();
  p.life.store(Lifecycle::kStopped, std::memory_order_release);
  threads.join();
  if (su.can_tap) su.can_tap->process.store(nullptr, std::memory_order_release);  // frames after this: not logged
  (void)su.backend->deactivate();
  f.allocations = runtime::alloc::process_count() - allocs0;
  close_link(su, f);
  rusage ru1{};
  getrusage(RUSAGE_SELF, &ru1);
  f.major_faults = ru1.ru_majflt - ru0.ru_majflt;
  f.minor_faults = ru1.ru_minflt - ru0.ru_minflt;
  // ---- report (allocates freely from here) ----
  return report(p, f, o.profile_s, o.profile_json) == 0 ? kExitOk : kExitInternal;
}

}  // namespace convoy::convoyd
