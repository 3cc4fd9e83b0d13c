// The telemetry task, not real-time: prints the status line and pets the systemd
// watchdog while the control task is alive. (The log is the logger task's.)
#include <systemd/sd-daemon.h>

#include <cstdio>

#include "convoyd/process.hpp"

namespace convoy::convoyd {

namespace {

void print_status(Process& p, std::int64_t release, const PlanSnapshot* plan, bool new_plan) {
  EgoSample e;
  const bool have = p.ch.ego.load(e);
  const auto& cs = p.tasks.stats[static_cast<std::size_t>(TaskId::kControl)];
  const auto last = static_cast<std::size_t>(plan->n > 0 ? plan->n - 1 : 0);
  std::fprintf(stderr,
               "convoyd: t=%.1f s mode=%s v=%.2f m/s plan_end=(%.1f, %.1f)%s control wake p99=%lld us "
               "exec p99=%lld us missed=%llu\n",
               p.seconds_since_start(release), stack::to_string(static_cast<stack::RunMode>(p.ch.mode.load())),
               have ? e.odom.v : 0.0, plan->n ? plan->x[last](0) : 0.0, plan->n ? plan->x[last](1) : 0.0,
               new_plan ? "" : " (old)", static_cast<long long>(cs.wakeup.percentile_us(0.99)),
               static_cast<long long>(cs.exec.percentile_us(0.99)),
               static_cast<unsigned long long>(cs.missed_deadlines.load()));
  if (p.log.failed.load(std::memory_order_acquire)) {
    std::fprintf(stderr, "convoyd: field log STOPPED (%s); the truck drives on\n", p.log.error.data());
  } else if (p.setup.field_log) {
    std::fprintf(stderr, "convoyd: field log %llu records, %.1f MB in %u file(s), %llu dropped\n",
                 static_cast<unsigned long long>(p.log.records.load()), static_cast<double>(p.log.bytes.load()) * 1e-6,
                 p.log.files.load(), static_cast<unsigned long long>(p.log.dropped.load()));
  }
}

}  // namespace

void telemetry_task(Process& p) {
  std::int64_t last_status = 0;
  const bool watchdog = sd_watchdog_enabled(0, nullptr) > 0;
  periodic(p, TaskId::kTelemetry, task(TaskId::kTelemetry).spec.period_ns, [&](std::int64_t release) {
    if (watchdog && release - p.ch.hb_end_ns.load(std::memory_order_acquire) < 500'000'000) {
      sd_notify(0, "WATCHDOG=1");
    }
    const PlanSnapshot* plan = nullptr;
    const bool new_plan = p.ch.plan.read(plan);
    if (p.setup.status && release - last_status >= 1'000'000'000) {
      last_status = release;
      print_status(p, release, plan, new_plan);
    }
  });
}

}  // namespace convoy::convoyd
