#pragma once
// periodic(): the loop every convoyd task runs (declared in process.hpp).
#include <time.h>

#include "convoy/runtime/alloc_hook.hpp"
#include "convoy/runtime/realtime.hpp"

namespace convoy::convoyd {

template <class Body>
void periodic(Process& p, TaskId id, std::int64_t period_ns, Body&& body) {
  const auto k = static_cast<std::size_t>(id);
  runtime::TaskStats& stats = p.tasks.stats[k];
  const runtime::TaskSpec& spec = task(id).spec;
  // Set-up done: everything the task allocated for itself lies before the baseline.
  p.tasks_ready.fetch_add(1, std::memory_order_acq_rel);
  while (p.lifecycle() == Lifecycle::kStarting) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  if (p.lifecycle() == Lifecycle::kAborted) return;
  // wait() adds one period before the first release.
  runtime::PeriodicRelease rel(p.t0_ns + spec.offset_ns - period_ns, period_ns);
  const std::int64_t allocs0 = runtime::alloc::thread_count();
  while (p.lifecycle() < Lifecycle::kStopped) {
    const std::int64_t release = rel.wait(stats);
    const std::int64_t start = runtime::now_ns();
    body(release);
    rel.finish(stats, release, start, runtime::now_ns(), spec.budget_ns);
    // Every activation, so that the log's profile sees them as they happen.
    p.tasks.allocations[k].store(runtime::alloc::thread_count() - allocs0, std::memory_order_relaxed);
  }
  p.tasks.allocations[k].store(runtime::alloc::thread_count() - allocs0, std::memory_order_relaxed);
  p.tasks_finished.fetch_add(1, std::memory_order_acq_rel);
}

}  // namespace convoy::convoyd
