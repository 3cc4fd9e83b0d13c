#include "convoyd/report.hpp"

#include <csignal>
#include <cstdio>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/runtime/alloc_hook.hpp"
#include "convoy/runtime/profile_report.hpp"
#include "convoy/runtime/stall_guard.hpp"

namespace convoy::convoyd {

namespace {

using nlohmann::json;

std::vector<runtime::TaskReport> task_reports(const Process& p, const RunFacts& f) {
  std::vector<runtime::TaskReport> reports;
  for (std::size_t k = 0; k < kTaskCount; ++k) {
    const Task& t = kSchedule[k];
    runtime::TaskReport r;
    r.spec = &t.spec;
    // control and comms run at the configured control period (0 in the table).
    r.period_ns = t.spec.period_ns == 0 ? p.setup.control_period_ns : t.spec.period_ns;
    r.budget_ns = t.spec.budget_ns;
    r.realtime = f.threads[k].realtime;
    r.pinned = f.threads[k].pinned;
    r.stats = &p.tasks.stats[k];
    reports.push_back(r);
  }
  return reports;
}

std::int64_t rt_allocations(const Process& p) {
  std::int64_t n = 0;
  for (std::size_t k = 0; k < kTaskCount; ++k) {
    if (kSchedule[k].realtime_path) n += p.tasks.allocations[k].load();
  }
  return n;
}

double diagnostic(const std::vector<std::pair<std::string, double>>& d, const char* name) {
  for (const auto& [k, v] : d) {
    if (k == name) return v;
  }
  return 0.0;
}

void print_summary(const Process& p, const RunFacts& f) {
  const bool counted = runtime::alloc::available();
  std::printf("after init: %lld heap allocations on the real-time tasks, %lld in the process (%s), %ld major and %ld "
              "minor page faults; memory %s\n",
              static_cast<long long>(rt_allocations(p)), static_cast<long long>(f.allocations),
              counted ? (f.counter_ok ? "counter self-test passed" : "counter self-test FAILED")
                      : "not counted in sanitizer builds",
              f.major_faults, f.minor_faults, f.memory_locked ? "locked" : "NOT locked");
  const auto diag = p.setup.backend->diagnostics();
  const std::size_t nchanges = p.ch.mode_change_count.load();
  std::printf("final mode %s; stall guard %s; %zu mode changes; vehicle %.2f m/s, %.0f collisions\n",
              stack::to_string(static_cast<stack::RunMode>(p.ch.mode.load())),
              runtime::to_string(static_cast<runtime::GuardTrip>(p.ch.guard_trip.load())), nchanges,
              diagnostic(diag, "speed"), diagnostic(diag, "collisions"));
  for (std::size_t k = 0; k < nchanges; ++k) {
    const ModeChange& m = p.ch.mode_changes[k];
    std::printf("  %8.3f s  %s -> %s (%s)\n", m.t, stack::to_string(m.from), stack::to_string(m.to),
                stack::to_string(m.reason));
  }
  if (p.setup.field_log) {
    const LogStatus& ls = p.log;
    const auto& files = p.setup.field_log->files();
    std::printf("field log: %llu records, %.2f MB in %zu file(s) from %s, %llu dropped%s%s\n",
                static_cast<unsigned long long>(ls.records.load()), static_cast<double>(ls.bytes.load()) * 1e-6,
                files.size(), files.empty() ? "-" : files.front().c_str(),
                static_cast<unsigned long long>(ls.dropped.load()), ls.failed.load() ? "; STOPPED: " : "",
                ls.failed.load() ? ls.error.data() : "");
  }
  if (p.setup.lidar) {
    const PerceptionCounters& c = p.perception;
    const hal::lidar::Vlp16Counts lc = p.setup.lidar->counts();
    std::printf("perception: %llu scans from %llu LiDAR packets (%llu malformed, %llu lost); masked %llu points on "
                "the lead, %llu on the follower; check lead %llu agree / %llu disagree%s, follower %llu / %llu%s\n",
                static_cast<unsigned long long>(c.scans.load()), static_cast<unsigned long long>(lc.packets),
                static_cast<unsigned long long>(lc.malformed_total()), static_cast<unsigned long long>(lc.packets_lost),
                static_cast<unsigned long long>(c.side[0].removed.load()),
                static_cast<unsigned long long>(c.side[1].removed.load()),
                static_cast<unsigned long long>(c.side[0].agrees.load()),
                static_cast<unsigned long long>(c.side[0].disagrees.load()),
                c.side[0].untrusted_now.load() ? " (UNTRUSTED)" : "",
                static_cast<unsigned long long>(c.side[1].agrees.load()),
                static_cast<unsigned long long>(c.side[1].disagrees.load()),
                c.side[1].untrusted_now.load() ? " (UNTRUSTED)" : "");
  }
  if (p.planner.periods_checked.load() > 0) {
    const PlannerCounters& pc = p.planner;
    std::printf("local planner: %.1f s driving, entered %llu times, %llu periods without a free path; truck step while "
                "it drove p50 %lld us, p99 %lld us\n",
                static_cast<double>(pc.periods_active.load()) * p.setup.cfg.controller.dt,
                static_cast<unsigned long long>(pc.entries.load()),
                static_cast<unsigned long long>(pc.periods_no_path.load()),
                static_cast<long long>(pc.step_ns.percentile_us(0.5)), static_cast<long long>(pc.step_ns.percentile_us(0.99)));
  }
  if (f.stop_signal) std::printf("stopped by %s\n", f.stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
}

json mode_changes(const Process& p) {
  json changes = json::array();
  const std::size_t n = p.ch.mode_change_count.load();
  for (std::size_t k = 0; k < n; ++k) {
    const ModeChange& m = p.ch.mode_changes[k];
    changes.push_back({{"t", m.t},
                       {"t_real_s", static_cast<double>(m.t_real_ns) * 1e-9},
                       {"from", stack::to_string(m.from)},
                       {"to", stack::to_string(m.to)},
                       {"reason", stack::to_string(m.reason)}});
  }
  return changes;
}

// A neighbour's clock as this truck estimates it. offset_s: its wire clock (its wall
// clock at its start plus its monotonic time since) minus ours, which is what the two wall
// clocks differed by when the trucks started; wall_offset_s: what they differ by now.
json clock_json(const comms::ClockReport& c, std::int64_t our_wire_offset_ns) {
  const bool known = c.view.state != comms::ClockState::kUnknown || c.exchanges > 0;
  return {{"state", comms::to_string(c.view.state)},
          {"offset_s", known ? json(static_cast<double>(c.view.offset_ns - our_wire_offset_ns) * 1e-9) : json(nullptr)},
          {"error_s", static_cast<double>(c.view.error_ns) * 1e-9},
          {"rtt_s", static_cast<double>(c.view.rtt_ns) * 1e-9},
          {"wall_offset_s", c.wall_offset_known ? json(static_cast<double>(c.wall_offset_ns) * 1e-9) : json(nullptr)},
          {"exchanges", c.exchanges},
          {"slow", c.slow},
          {"outliers", c.outliers},
          {"resets", c.resets}};
}

// The neighbour link's figures (DDS runs only).
void comms_json(const Process& p, const RunFacts& f, json& j) {
  const Setup& su = p.setup;
  const auto& rp = su.cfg.runtime;
  json rej = json::object();
  for (std::size_t r = 0; r < comms::kRejectReasons; ++r) {
    rej[comms::to_string(static_cast<comms::Reject>(r))] = su.table->rejected(static_cast<comms::Reject>(r));
  }
  j["rejected"] = rej;
  json nb = json::array();
  for (int idx : {rp.truck_index - 1, rp.truck_index + 1}) {
    if (idx < 1 || idx > rp.convoy_size) continue;
    const auto& slot = idx < rp.truck_index ? su.table->lead() : su.table->follow();
    const auto i = static_cast<std::size_t>(idx);
    nb.push_back({{"truck", idx},
                  {"accepted", slot.accepted},
                  {"seq_gaps", slot.seq_gaps},
                  {"restarts", slot.restarts},
                  {"deadline_missed", f.deadline_missed[i]},
                  {"liveliness_lost", f.liveliness_lost[i]},
                  {"clock", clock_json(f.clocks[idx < rp.truck_index ? 0 : 1], p.t0_real_ns - p.t0_ns)}});
  }
  j["neighbours"] = nb;
  j["dds_security"] = su.dds_security_dir.empty() ? json(nullptr) : json(su.dds_security_dir);
  j["clock_exchanges_rejected"] = f.clock_rejected;
  j["clock_replies_sent"] = f.clock_replies_sent;
  const auto& lat = p.faults.link_latency;
  j["link_latency_us"] = {{"p50", lat.percentile_us(0.5)},
                          {"p99", lat.percentile_us(0.99)},
                          {"max", static_cast<double>(lat.max_ns()) / 1000.0},
                          {"mean", lat.mean_us()},
                          {"samples", lat.count()}};
  j["not_neighbour_samples"] = su.table->not_neighbour();
  j["dds_receive_thread"] = su.dds_receive_sched;
  j["dds_write_errors"] = f.dds_write_errors;
  j["missions_received"] = p.faults.missions_received.load();
  j["missions_rejected"] = p.faults.missions_rejected.load();
  j["leader_commands_rejected"] = p.faults.leader_commands_rejected.load();
  json by_reason = json::object();
  for (std::size_t r = 0; r < comms::kCommandRejectReasons; ++r) {
    by_reason[comms::to_string(static_cast<comms::CommandReject>(r))] = p.faults.leader_command_rejections[r].load();
  }
  j["leader_command_rejections"] = by_reason;
  j["impostor_samples"] = p.faults.impostor_samples.load();
  j["leader_commands_clamped"] = p.faults.leader_commands_clamped.load();
  j["target_speed_max"] = su.truck->counters().target_speed_max;
}

// Perception's figures: the LiDAR driver's counters, the masks, the grid, the check.
json perception_json(const Process& p) {
  const Setup& su = p.setup;
  const PerceptionCounters& c = p.perception;
  json j;
  const hal::lidar::Vlp16Counts lc = su.lidar->counts();
  json malformed = json::object();
  for (std::size_t r = 1; r < hal::lidar::kDecodeErrorCount; ++r) {
    if (lc.malformed[r]) malformed[hal::lidar::to_string(static_cast<hal::lidar::DecodeError>(r))] = lc.malformed[r];
  }
  j["lidar"] = {{"port", su.lidar->bound_port()},
                {"datagrams", lc.datagrams},
                {"packets", lc.packets},
                {"malformed", lc.malformed_total()},
                {"malformed_by_reason", malformed},
                {"kernel_drops", lc.kernel_drops},
                {"packets_lost", lc.packets_lost},
                {"scans", lc.scans},
                {"points", lc.points}};
  j["scans_processed"] = c.scans.load();
  j["points_in"] = c.points_in.load();
  j["points_kept"] = c.points_kept.load();
  j["non_finite_points"] = c.non_finite.load();
  j["overflow_points"] = c.overflow.load();
  j["invalid_input_scans"] = c.invalid_input.load();
  j["imu_stale_scans"] = c.imu_stale.load();
  j["trust_stale_periods"] = c.trust_stale.load();
  j["occupied_cells"] = c.occupied_cells.load();
  j["grid_seq_taken_by_control"] = p.ch.grid_seq.load();
  json sides = json::object();
  const char* names[] = {"lead", "follower"};
  for (std::size_t s = 0; s < 2; ++s) {
    const auto& d = c.side[s];
    sides[names[s]] = {{"points_masked", d.removed.load()},
                       {"agrees", d.agrees.load()},
                       {"disagrees", d.disagrees.load()},
                       {"unknown", d.unknown.load()},
                       {"untrusted", d.untrusted_now.load()}};
  }
  j["neighbours"] = sides;
  if (su.cloud_writer) {
    const comms::PointCloudWriterCounts w = su.cloud_writer->counts();
    j["cloud"] = {{"topic", su.cloud_writer->dds_topic()},
                  {"written", w.written},
                  {"write_errors", w.write_errors},
                  {"truncated", w.truncated}};
  }
  return j;
}

json profile_json(const Process& p, const RunFacts& f, const std::vector<runtime::TaskReport>& reports) {
  const Setup& su = p.setup;
  const bool counted = runtime::alloc::available();
  json j;
  j["duration_s"] = static_cast<double>(f.run_end_ns - p.t0_ns) * 1e-9;
  j["control_rate_hz"] = 1.0 / su.cfg.controller.dt;
  j["tasks"] = runtime::profile_json(reports);
  j["allocations_after_init"] = counted ? json(f.allocations) : json(nullptr);
  j["alloc_counter_self_test"] = f.counter_ok;
  j["major_faults_after_init"] = f.major_faults;
  j["minor_faults_after_init"] = f.minor_faults;
  j["memory_locked"] = f.memory_locked;
  j["final_mode"] = stack::to_string(static_cast<stack::RunMode>(p.ch.mode.load()));
  j["guard_trip"] = runtime::to_string(static_cast<runtime::GuardTrip>(p.ch.guard_trip.load()));
  j["guard_trip_s"] = p.ch.guard_trip.load() ? json(p.seconds_since_start(p.ch.guard_trip_ns.load())) : json(nullptr);
  j["mode_changes"] = mode_changes(p);
  j["truck"] = su.cfg.runtime.truck_index;
  j["convoy_size"] = su.cfg.runtime.convoy_size;
  j["t0_real_s"] = static_cast<double>(p.t0_real_ns) * 1e-9;
  json per_task = json::object();
  for (std::size_t k = 0; k < kTaskCount; ++k) per_task[std::string(kSchedule[k].spec.name)] = p.tasks.allocations[k].load();
  j["allocations_by_task"] = per_task;
  j["rt_allocations_after_init"] = counted ? json(rt_allocations(p)) : json(nullptr);
  if (su.table) comms_json(p, f, j);
  if (su.lidar) j["perception"] = perception_json(p);
  {
    const PlannerCounters& pc = p.planner;
    const double dt = su.cfg.controller.dt;
    j["planner"] = {{"enabled", su.cfg.controller.planner.enabled},
                    {"periods_checked", pc.periods_checked.load()},
                    {"planner_s", static_cast<double>(pc.periods_active.load()) * dt},
                    {"planner_switches", pc.entries.load()},
                    {"no_path_periods", pc.periods_no_path.load()},
                    {"grid_stale_periods", pc.grid_stale.load()},
                    {"step_us", {{"p50", pc.step_ns.percentile_us(0.5)},
                                 {"p99", pc.step_ns.percentile_us(0.99)},
                                 {"max", static_cast<double>(pc.step_ns.max_ns()) / 1000.0},
                                 {"samples", pc.step_ns.count()}}}};
  }
  j["hal"] = su.backend->name();
  j["log_dropped"] = p.ch.log.dropped();
  if (su.field_log) {
    const LogStatus& ls = p.log;
    const bool failed = ls.failed.load();
    j["log"] = {{"format", "mcap"},
                {"files", su.field_log->files()},
                {"records", ls.records.load()},
                {"bytes", ls.bytes.load()},
                {"dropped", ls.dropped.load()},
                {"failed", failed},
                {"error", failed ? json(std::string(ls.error.data())) : json(nullptr)}};
  } else if (su.log) {
    j["log"] = {{"format", "csv"}, {"dropped", p.ch.log.dropped()}};
  }
  j["seqlock_misses"] = p.faults.seqlock_misses.load();  // ego reads that gave no consistent copy
  j["hal_send_errors"] = p.faults.hal_send_errors.load();
  j["nonfinite_commands"] = su.truck->counters().nonfinite_commands + p.faults.nonfinite_at_hal.load();
  j["shutdown_stop_commands"] = p.faults.shutdown_stops.load();
  json vehicle = json::object();
  for (const auto& [k, v] : su.backend->diagnostics()) vehicle[k] = v;
  j["vehicle"] = vehicle;
  j["stop_signal"] = f.stop_signal == SIGINT ? "SIGINT" : f.stop_signal == SIGTERM ? "SIGTERM" : "";
  return j;
}

}  // namespace

int report(const Process& p, const RunFacts& f, double profile_s, const std::string& profile_json_file) {
  const auto reports = task_reports(p, f);
  const double seconds = static_cast<double>(f.run_end_ns - p.t0_ns) * 1e-9;
  if (profile_s > 0.0 || !profile_json_file.empty()) print_profile_table(stdout, reports, seconds);
  print_summary(p, f);
  if (profile_json_file.empty()) return 0;
  std::ofstream out(profile_json_file);
  out << profile_json(p, f, reports).dump(2) << "\n";
  if (!out) {
    std::fprintf(stderr, "convoyd: %s: cannot write the profile JSON\n", profile_json_file.c_str());
    return 1;
  }
  return 0;
}

}  // namespace convoy::convoyd
