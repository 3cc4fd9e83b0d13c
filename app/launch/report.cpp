#include "report.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <algorithm>
#include <optional>
#include <vector>

namespace convoy::launch {
namespace {

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

nlohmann::json number_or_null(const std::optional<double>& x) {
  return x ? nlohmann::json(*x) : nlohmann::json(nullptr);
}

nlohmann::json silences_json(const std::vector<Silence>& silences) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : silences) {
    a.push_back({{"truck", s.truck},
                 {"from_s", s.from_s},
                 {"to_s", number_or_null(s.to_s)},
                 {"model_error_m", number_or_null(s.model_error_m)},
                 {"samples_compared", s.samples_compared},
                 {"min_gap_m", number_or_null(s.min_gap_m)}});
  }
  return a;
}

void add_mode_changes(nlohmann::json& report, int truck, std::int64_t start_real, nlohmann::json& mode_changes) {
  for (const auto& m : report["mode_changes"]) {
    mode_changes.push_back({{"truck", truck},
                            {"t", static_cast<double>(m["t_real_s"].get<double>()) - seconds(start_real)},
                            {"from", m["from"]},
                            {"to", m["to"]},
                            {"reason", m["reason"]}});
  }
}

// Adds one truck's report to the convoy's. Throws on a report without the keys every
// convoyd writes; what was added before stays.
void add_report(nlohmann::json report, int truck, std::int64_t start_real, nlohmann::json& info, TruckReports& all) {
  all.by_truck[truck] = report;
  // A copy: items() of the temporary value() returns would not outlive the loop.
  const nlohmann::json rejected = report.value("rejected", nlohmann::json::object());
  for (const auto& [reason, n] : rejected.items()) {
    all.rejected[reason] = all.rejected.value(reason, 0) + n.get<int>();
  }
  add_mode_changes(report, truck, start_real, all.mode_changes);
  info["rt_allocations_after_init"] = report["rt_allocations_after_init"];
  // Where its log's time 0 lies on the launch clock: log t + log_t0_s = launch t.
  info["log_t0_s"] = report["t0_real_s"].get<double>() - seconds(start_real);
  info["final_mode"] = report["final_mode"];
  info["final_speed"] = report["vehicle"]["speed"];
  info["dds_receive_thread"] = report.value("dds_receive_thread", "");
  info["not_neighbour_samples"] = report.value("not_neighbour_samples", 0);
  // Its LiDAR and the check of its neighbours (perception on): scans, packets, and per
  // side how often the LiDAR saw the neighbour where it said it was.
  if (report.contains("perception")) {
    const nlohmann::json& p = report["perception"];
    nlohmann::json sides = nlohmann::json::object();
    for (const auto& [side, v] : p["neighbours"].items()) {
      sides[side] = {{"agrees", v["agrees"]}, {"disagrees", v["disagrees"]}, {"unknown", v["unknown"]},
                     {"points_masked", v["points_masked"]}, {"untrusted", v["untrusted"]}};
    }
    info["perception"] = {{"scans", p["scans_processed"]},
                          {"packets", p["lidar"]["packets"]},
                          {"malformed", p["lidar"]["malformed"]},
                          {"packets_lost", p["lidar"]["packets_lost"]},
                          {"clouds_published", p.contains("cloud") ? p["cloud"]["written"] : nlohmann::json(0)},
                          {"neighbours", sides}};
  }
  all.collisions += report["vehicle"]["collisions"].get<int>();
  for (const auto& task : report["tasks"]) {
    if (task["name"] == "control") {
      info["control_missed_deadlines"] = task["missed_deadlines"];
      info["control_policy"] = task["policy"];
    }
  }
}

// The first mode change for a lost neighbour at or after `since_real`, in ms after it.
nlohmann::json first_loss_after(nlohmann::json& mode_changes, std::int64_t since_real) {
  for (const auto& m : mode_changes) {
    const double t_real = m["t_real_s"].get<double>();
    const std::string reason = m["reason"];
    if (t_real * 1e9 >= static_cast<double>(since_real) && (reason == "lead_lost" || reason == "follower_lost")) {
      return (t_real - seconds(since_real)) * 1000.0;
    }
  }
  return nullptr;
}

}  // namespace

TruckReports gather_truck_reports(const std::vector<TruckProcess>& trucks, const std::vector<double>& max_speed_mps,
                                  std::int64_t start_real) {
  TruckReports all;
  for (const auto& tr : trucks) {
    const bool clean = tr.exited && WIFEXITED(tr.status) && WEXITSTATUS(tr.status) == 0;
    nlohmann::json info = {{"truck", tr.index}, {"killed", tr.killed_by_us}, {"clean_exit", clean},
                           {"max_speed_mps", max_speed_mps[static_cast<std::size_t>(tr.index)]}};
    if (!tr.killed_by_us && !clean) all.failed = true;
    std::ifstream f(tr.json);
    if (f) {
      try {
        add_report(nlohmann::json::parse(f), tr.index, start_real, info, all);
      } catch (const std::exception& e) {
        info["report_error"] = e.what();
        if (!tr.killed_by_us) all.failed = true;
      }
    } else if (!tr.killed_by_us) {
      info["report_error"] = "no report";
      all.failed = true;
    }
    all.per_truck.push_back(info);
  }
  return all;
}

nlohmann::json restart_rejoins(const std::vector<FaultEvent>& faults, const nlohmann::json& mode_changes, int trucks) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& e : faults) {
    if (e.kind != FaultEvent::kRestart || !e.ended) continue;
    // Truck j's mode at launch time t: its last change by then (the run's final stop
    // aside); the restarted truck's from its new process only.
    const auto mode_at = [&](int j, double t) {
      std::string mode;
      for (const auto& m : mode_changes) {
        const double at = m["t"].get<double>();
        if (m["truck"] != j || at > t || m["reason"] == "stop_request" || (j == e.truck && at < e.t1)) continue;
        mode = m["to"].get<std::string>();
      }
      return mode;
    };
    const auto driving = [](const std::string& m) { return m == "CONVOY" || m == "PLANNER"; };
    std::vector<double> candidates{e.t1};
    for (const auto& m : mode_changes) {
      if (m["t"].get<double>() >= e.t1) candidates.push_back(m["t"].get<double>());
    }
    std::sort(candidates.begin(), candidates.end());
    nlohmann::json own = nullptr, back = nullptr, rejoin = nullptr;
    for (const double c : candidates) {
      if (own.is_null() && mode_at(e.truck, c) == "CONVOY") own = c;
      bool all = true;
      for (int j = 1; j <= trucks; ++j) all = all && driving(mode_at(j, c));
      if (all && !own.is_null()) {
        back = c;
        rejoin = c - e.t1;
        break;
      }
    }
    out.push_back({{"event", std::string(fault_name(e.kind)) + " " + e.text},
                   {"truck", e.truck},
                   {"killed_at_s", e.t0},
                   {"started_at_s", e.t1},
                   {"convoy_at_s", own},
                   {"all_convoy_at_s", back},
                   {"rejoin_s", rejoin}});
  }
  return out;
}

nlohmann::json detection_delays(const std::vector<FaultEvent>& faults, std::map<int, nlohmann::json>& reports,
                                int trucks) {
  nlohmann::json delays = nlohmann::json::array();
  for (const auto& e : faults) {
    if (!e.started) continue;
    std::vector<int> watchers = {e.truck - 1, e.truck + 1};
    if (e.kind == FaultEvent::kCut) watchers.push_back(e.truck);
    for (int w : watchers) {
      if (w < 1 || w > trucks || !reports.count(w)) continue;
      const nlohmann::json ms = first_loss_after(reports[w]["mode_changes"], e.real_at);
      delays.push_back({{"event", std::string(fault_name(e.kind)) + " " + e.text}, {"truck", w}, {"ms", ms}});
    }
  }
  return delays;
}

nlohmann::json result_object(const RunFacts& run, const CheckSummary& check, const TruckReports& trucks,
                             const nlohmann::json& detection) {
  return {{"trucks", run.trucks},
          {"scenario", run.scenario},
          {"duration_s", run.duration_s},
          {"netns", run.netns},
          {"domain", run.domain},
          {"convoy_id", run.convoy_id},
          {"collisions", check.collisions + trucks.collisions},
          {"collision_log", check.collision_log},
          {"min_gap_m", number_or_null(check.min_gap_m)},
          {"em1_mean", number_or_null(check.em1_mean)},
          {"em2_mean", number_or_null(check.em2_mean)},
          {"silences", silences_json(check.silences)},
          {"silences_dropped", check.silences_dropped},
          {"silent_model_error_m", number_or_null(check.silent_model_error_m)},
          {"deadline_ms", run.deadline_ms},
          {"stale_detect_ms", detection},
          {"rejected", trucks.rejected},
          {"mode_changes", trucks.mode_changes},
          {"per_truck", trucks.per_truck},
          {"out_dir", run.out_dir}};
}

void print_result(const nlohmann::json& result, bool json) {
  if (json) {
    std::printf("%s\n", result.dump().c_str());
    return;
  }
  std::printf("%d trucks, %s, %.0f s%s: collisions %d, min gap %s m, e_m1 %s m, e_m2 %s m\n",
              result["trucks"].get<int>(), result["scenario"].get<std::string>().c_str(),
              result["duration_s"].get<double>(), result["netns"].get<bool>() ? " (netns)" : "",
              result["collisions"].get<int>(), result["min_gap_m"].dump().c_str(), result["em1_mean"].dump().c_str(),
              result["em2_mean"].dump().c_str());
  for (const auto& s : result["silences"]) {
    std::printf("  truck %d silent from %.2f s to %s s: modelled, min gap %s m, model error %s m (%d samples)\n",
                s["truck"].get<int>(), s["from_s"].get<double>(), s["to_s"].dump().c_str(),
                s["min_gap_m"].dump().c_str(), s["model_error_m"].dump().c_str(), s["samples_compared"].get<int>());
  }
  for (const auto& s : result["stale_detect_ms"]) {
    std::printf("  %s: truck %d detected after %s ms\n", s["event"].get<std::string>().c_str(), s["truck"].get<int>(),
                s["ms"].dump().c_str());
  }
  for (const auto& m : result["mode_changes"]) {
    std::printf("  %7.2f s  truck %d  %s -> %s (%s)\n", m["t"].get<double>(), m["truck"].get<int>(),
                m["from"].get<std::string>().c_str(), m["to"].get<std::string>().c_str(),
                m["reason"].get<std::string>().c_str());
  }
  std::printf("  rejected: %s; reports in %s\n", result["rejected"].dump().c_str(),
              result["out_dir"].get<std::string>().c_str());
}

}  // namespace convoy::launch
