#include "convoy/sim/faults.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "convoy/control/path.hpp"

namespace convoy::sim {
namespace {

// v with `digits` decimals.
std::string fmt(int digits, double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// Largest distance of any recorded rear axle from the mission path. Each truck is
// followed along the path from where it started (start_poses), so a path that crosses
// itself (the figure eight) is not read at its other branch.
double max_offset(const Scenario& sc, const RunResult& r) {
  auto path = std::make_unique<control::Path>();
  control::build_path(sc.path, *path);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    double s_hint = sc.start_s + static_cast<double>(r.series.size() - 1 - i) * sc.start_gap;
    for (const Sample& x : r.series[i]) {
      const control::PathProjection pr = path->project(control::Vec2(x.px, x.py), s_hint, 15.0);
      if (!pr.valid) continue;
      s_hint = pr.s;
      worst = std::max(worst, std::abs(pr.lateral));
    }
  }
  return worst;
}

StopFigure stop_figure(const StopCheck& c, const std::vector<Sample>& tr, int truck, double decel) {
  StopFigure f;
  f.truck = truck;
  std::size_t k = 0;
  while (k < tr.size() && tr[k].t < c.from_s - 1e-9) ++k;
  if (k == tr.size()) return f;
  f.v0 = tr[k].v;
  f.bound_m = f.v0 * f.v0 / (2.0 * decel) + c.allowance_m;
  for (; k < tr.size(); ++k) {
    if (tr[k].v < kStoppedSpeed) {
      f.stopped_at_s = tr[k].t;
      break;
    }
    if (k + 1 < tr.size()) f.distance_m += std::hypot(tr[k + 1].px - tr[k].px, tr[k + 1].py - tr[k].py);
  }
  f.pass = f.stopped_at_s >= 0.0 && f.stopped_at_s <= c.by_s + 1e-9 && f.distance_m <= f.bound_m;
  return f;
}

// "truck 2 stands", "trucks 2,3 stand".
std::string trucks_text(const std::vector<int>& t, const char* one = "stands", const char* many = "stand") {
  std::string s = t.size() == 1 ? "truck " : "trucks ";
  for (std::size_t i = 0; i < t.size(); ++i) s += (i ? "," : "") + std::to_string(t[i]);
  return s + " " + (t.size() == 1 ? one : many);
}

// The way a truck's rear axle went between from_s and to_s [m], from its recorded ticks.
double distance_driven(const std::vector<Sample>& series, double from_s, double to_s) {
  double m = 0.0;
  for (std::size_t k = 1; k < series.size(); ++k) {
    if (series[k].t <= from_s || series[k].t > to_s) continue;
    m += std::hypot(series[k].px - series[k - 1].px, series[k].py - series[k - 1].py);
  }
  return m;
}

}  // namespace

CheckResult evaluate(const Scenario& sc, const RunResult& r, double vehicle_decel) {
  if (!sc.check) throw ScenarioError(sc.file + ": no 'check' section: a fault scenario says what it must pass");
  const Check& c = *sc.check;
  CheckResult out;
  out.name = sc.name;
  out.file = sc.file;
  out.injects = sc.description;
  out.min_gap_m = r.min_gap_m;
  out.collisions = r.collisions;
  out.nonfinite_commands = r.nonfinite_commands;
  const std::uint64_t lost = r.link.dropped + r.link.outage;
  out.loss = r.link.sent ? static_cast<double>(lost) / static_cast<double>(r.link.sent) : 0.0;
  out.max_offset_m = max_offset(sc, r);

  out.criterion = "no collision; min gap > " + fmt(2, c.min_gap_m) + " m; no non-finite command";
  out.figure = std::to_string(r.collisions) + " collisions; min gap " + fmt(2, r.min_gap_m) + " m; " +
               std::to_string(r.nonfinite_commands) + " non-finite; loss " + fmt(1, 100.0 * out.loss) +
               " %; offset " + fmt(2, out.max_offset_m) + " m";
  if (r.collisions > 0) {
    out.failures.push_back(std::to_string(r.collisions) + " collision(s), the first " + r.collision_log.front());
  }
  if (!(r.min_gap_m > c.min_gap_m)) {
    out.failures.push_back("min gap " + fmt(3, r.min_gap_m) + " m is not above " + fmt(3, c.min_gap_m) + " m");
  }
  if (r.nonfinite_commands > 0) out.failures.push_back(std::to_string(r.nonfinite_commands) + " non-finite command(s)");
  if (c.max_offset_m >= 0.0) {
    out.criterion += "; path offset < " + fmt(2, c.max_offset_m) + " m";
    if (!(out.max_offset_m < c.max_offset_m)) {
      out.failures.push_back("path offset " + fmt(3, out.max_offset_m) + " m is not below " +
                             fmt(3, c.max_offset_m) + " m");
    }
  }
  for (const StopCheck& s : c.stops) {
    const double decel = s.decel > 0.0 ? s.decel : vehicle_decel;
    out.criterion += "; " + trucks_text(s.trucks) + " by " + fmt(1, s.by_s) + " s within v0^2/(2*" +
                     fmt(1, decel) + ") + " + fmt(1, s.allowance_m) + " m from " + fmt(1, s.from_s) + " s";
    for (int t : s.trucks) {
      if (t > r.trucks || r.series.size() < static_cast<std::size_t>(t)) continue;
      StopFigure f = stop_figure(s, r.series[static_cast<std::size_t>(t - 1)], t, decel);
      f.decel = decel;
      out.stops.push_back(f);
      out.figure += "; truck " + std::to_string(t) + " " + fmt(1, f.distance_m) + "/" + fmt(1, f.bound_m) + " m";
      out.figure += f.stopped_at_s >= 0.0 ? " at " + fmt(1, f.stopped_at_s) + " s" : " never stood";
      if (!f.pass) {
        out.failures.push_back("truck " + std::to_string(t) + ": " +
                               (f.stopped_at_s < 0.0 ? std::string("never stood") : "stood at " + fmt(2, f.stopped_at_s) + " s") +
                               " after " + fmt(2, f.distance_m) + " m from " + fmt(1, f.v0) +
                               " m/s; allowed by " + fmt(1, s.by_s) + " s within " + fmt(2, f.bound_m) + " m");
      }
    }
  }
  for (const DriveCheck& d : c.drives) {
    out.criterion += "; " + trucks_text(d.trucks, "drives", "drive") + " at least " + fmt(1, d.min_distance_m) +
                     " m from " + fmt(1, d.from_s) + " to " + fmt(1, d.to_s) + " s";
    for (int t : d.trucks) {
      if (t > r.trucks || r.series.size() < static_cast<std::size_t>(t)) continue;
      const double m = distance_driven(r.series[static_cast<std::size_t>(t - 1)], d.from_s, d.to_s);
      out.drives.push_back({t, d.from_s, d.to_s, m, d.min_distance_m, m >= d.min_distance_m});
      out.figure += "; truck " + std::to_string(t) + " drove " + fmt(1, m) + " m";
      if (!(m >= d.min_distance_m)) {
        out.failures.push_back("truck " + std::to_string(t) + ": drove " + fmt(2, m) + " m from " + fmt(1, d.from_s) +
                               " to " + fmt(1, d.to_s) + " s, not " + fmt(1, d.min_distance_m));
      }
    }
  }
  if (c.rejoined) {
    out.criterion += "; every truck ends in CONVOY or PLANNER";
    for (std::size_t i = 0; i < r.final_modes.size(); ++i) {
      const stack::RunMode m = r.final_modes[i];
      if (m != stack::RunMode::kConvoy && m != stack::RunMode::kPlanner) {
        out.failures.push_back("truck " + std::to_string(i + 1) + " ends in " + stack::to_string(m));
      }
    }
  }
  out.pass = out.failures.empty();
  return out;
}

std::vector<std::string> fault_scenario_files(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") files.push_back(e.path().string());
  }
  if (ec) throw ScenarioError(dir + ": cannot read the folder (" + ec.message() + ")");
  if (files.empty()) throw ScenarioError(dir + ": no fault scenarios (*.yaml) in the folder");
  std::sort(files.begin(), files.end());
  return files;
}

nlohmann::ordered_json to_json(const CheckResult& c) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  j["file"] = c.file;
  j["injects"] = c.injects;
  j["criterion"] = c.criterion;
  j["figure"] = c.figure;
  j["pass"] = c.pass;
  j["failures"] = c.failures;
  j["collisions"] = c.collisions;
  j["min_gap_m"] = c.min_gap_m;
  j["nonfinite_commands"] = c.nonfinite_commands;
  j["loss"] = c.loss;
  j["max_offset_m"] = c.max_offset_m;
  nlohmann::ordered_json stops = nlohmann::ordered_json::array();
  for (const StopFigure& f : c.stops) {
    nlohmann::ordered_json s;
    s["truck"] = f.truck;
    s["v0"] = f.v0;
    s["decel"] = f.decel;
    s["distance_m"] = f.distance_m;
    s["bound_m"] = f.bound_m;
    s["stopped_at_s"] = f.stopped_at_s >= 0.0 ? nlohmann::ordered_json(f.stopped_at_s) : nlohmann::ordered_json(nullptr);
    s["pass"] = f.pass;
    stops.push_back(s);
  }
  j["stops"] = stops;
  nlohmann::ordered_json drives = nlohmann::ordered_json::array();
  for (const DriveFigure& f : c.drives) {
    drives.push_back({{"truck", f.truck}, {"from_s", f.from_s}, {"to_s", f.to_s}, {"distance_m", f.distance_m},
                      {"min_distance_m", f.min_distance_m}, {"pass", f.pass}});
  }
  j["drives"] = drives;
  return j;
}

}  // namespace convoy::sim
