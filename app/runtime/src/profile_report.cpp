#include "convoy/runtime/profile_report.hpp"

namespace convoy::runtime {
namespace {
nlohmann::json figures(const LatencyHistogram& h) {
  return {{"p50", h.percentile_us(0.50)},
          {"p99", h.percentile_us(0.99)},
          {"p99_9", h.percentile_us(0.999)},
          {"max", static_cast<double>(h.max_ns()) / 1000.0},
          {"mean", h.mean_us()},
          {"samples", h.count()}};
}
}  // namespace

void print_profile_table(std::FILE* out, std::span<const TaskReport> tasks, double seconds) {
  std::fprintf(out, "convoyd profile over %.1f s (wake-up = actual - scheduled release; us)\n", seconds);
  std::fprintf(out, "%-10s %-6s %4s %3s %9s %8s | %-28s | %-28s | %8s %6s\n", "task", "policy", "prio", "cpu",
               "period_us", "count", "wake-up p50 p99 p99.9 max", "exec p50 p99 p99.9 max", "overruns", "missed");
  for (const TaskReport& t : tasks) {
    const TaskStats& s = *t.stats;
    char wake[64], exec[64];
    std::snprintf(wake, sizeof wake, "%5lld %5lld %6lld %8.1f", static_cast<long long>(s.wakeup.percentile_us(0.5)),
                  static_cast<long long>(s.wakeup.percentile_us(0.99)),
                  static_cast<long long>(s.wakeup.percentile_us(0.999)),
                  static_cast<double>(s.wakeup.max_ns()) / 1000.0);
    std::snprintf(exec, sizeof exec, "%5lld %5lld %6lld %8.1f", static_cast<long long>(s.exec.percentile_us(0.5)),
                  static_cast<long long>(s.exec.percentile_us(0.99)),
                  static_cast<long long>(s.exec.percentile_us(0.999)), static_cast<double>(s.exec.max_ns()) / 1000.0);
    std::fprintf(out, "%-10.*s %-6s %4d %3d %9lld %8llu | %-28s | %-28s | %8llu %6llu\n",
                 static_cast<int>(t.spec->name.size()), t.spec->name.data(), t.realtime ? "FIFO" : "OTHER",
                 t.realtime ? t.spec->priority : 0, t.pinned ? t.spec->cpu : -1,
                 static_cast<long long>(t.period_ns / 1000),
                 static_cast<unsigned long long>(s.activations.load()), wake, exec,
                 static_cast<unsigned long long>(s.overruns.load()),
                 static_cast<unsigned long long>(s.missed_deadlines.load()));
  }
}

nlohmann::json profile_json(std::span<const TaskReport> tasks) {
  nlohmann::json arr = nlohmann::json::array();
  for (const TaskReport& t : tasks) {
    const TaskStats& s = *t.stats;
    arr.push_back({{"name", std::string(t.spec->name)},
                   {"policy", t.realtime ? "SCHED_FIFO" : "SCHED_OTHER"},
                   {"priority", t.realtime ? t.spec->priority : 0},
                   {"priority_requested", t.spec->priority},
                   {"cpu", t.pinned ? t.spec->cpu : -1},
                   {"period_us", static_cast<double>(t.period_ns) / 1000.0},
                   {"budget_us", static_cast<double>(t.budget_ns) / 1000.0},
                   {"activations", s.activations.load()},
                   {"wakeup_us", figures(s.wakeup)},
                   {"exec_us", figures(s.exec)},
                   {"overruns", s.overruns.load()},
                   {"missed_deadlines", s.missed_deadlines.load()}});
  }
  return arr;
}

}  // namespace convoy::runtime
