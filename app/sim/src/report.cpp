#include "convoy/sim/report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include "convoy/plot/svg_plot.hpp"

namespace convoy::sim {

nlohmann::ordered_json to_json(const RunResult& r, bool timing) {
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario;
  j["controller"] = r.controller;
  j["trucks"] = r.trucks;
  j["seed"] = r.seed;
  j["target_speed"] = r.target_speed;
  j["sim_seconds"] = r.sim_seconds;
  j["em1_mean"] = r.em1_mean;
  j["em2_mean"] = r.em2_mean;
  j["desired_gap_m"] = r.desired_gap;
  j["min_gap_m"] = r.min_gap_m;
  j["collisions"] = r.collisions;
  j["collision_log"] = r.collision_log;
  j["settle_time_s"] = r.settle_time_s >= 0 ? nlohmann::ordered_json(r.settle_time_s) : nlohmann::ordered_json(nullptr);
  j["mean_speed"] = r.mean_speed;
  auto number_or_null = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr); };
  j["string_gain_max"] = number_or_null(r.string_gain_max);
  j["speed_gain_max"] = number_or_null(r.speed_gain_max);
  j["leader_amplitude_ratio"] = number_or_null(r.leader_amplitude_ratio);
  j["excitation_hz"] = number_or_null(r.excitation_hz);
  j["excitation_amplitude"] = number_or_null(r.excitation_amplitude);
  j["string_gains"] = nlohmann::ordered_json::array();
  for (double g : r.string_gains) j["string_gains"].push_back(number_or_null(g));
  j["speed_gains"] = nlohmann::ordered_json::array();
  for (double g : r.speed_gains) j["speed_gains"].push_back(number_or_null(g));
  j["fallbacks"] = r.fallbacks;
  j["planner_s"] = r.planner_s;
  j["planner_switches"] = r.planner_switches;
  j["planner_stop_periods"] = r.planner_stops;
  j["iterations_mean"] = r.iterations_mean;
  j["nonfinite_commands"] = r.nonfinite_commands;
  j["messages_sent"] = r.link.sent;
  j["messages_lost"] = r.link.dropped + r.link.outage;
  if (r.perception.scans > 0) {  // scenarios with `lidar: true`
    j["perception"] = {{"scans", r.perception.scans},
                       {"points", r.perception.points},
                       {"points_masked", r.perception.points_masked},
                       {"agreements", r.perception.agreements},
                       {"disagreements", r.perception.disagreements},
                       {"untrusted_events", r.perception.untrusted_events}};
  }
  j["solve_us_p50"] = timing ? nlohmann::ordered_json(r.solve_us_p50) : nlohmann::ordered_json(nullptr);
  j["solve_us_p99"] = timing ? nlohmann::ordered_json(r.solve_us_p99) : nlohmann::ordered_json(nullptr);
  j["wall_seconds"] = timing ? nlohmann::ordered_json(r.wall_seconds) : nlohmann::ordered_json(nullptr);
  return j;
}

namespace {


const char* colour(std::size_t truck) { return plot::truck_colour(truck); }

const char* ground_fill(world::Ground g) {
  switch (g) {
    case world::Ground::kPuddle: return "#9ecae1";
    case world::Ground::kCarpet: return "#fdd0a2";
    case world::Ground::kStones: return "#bdbdbd";
    default: return "#d9c2a7";
  }
}

std::string truck_label(std::size_t i) { return "truck " + std::to_string(i + 1); }

// The trucks' paths over the scenario's walls, columns and ground zones, each ending in a dot.
void write_map(const std::string& file, const Scenario& sc, const RunResult& r) {
  plot::MapFigure m;
  m.title = sc.name + " - " + r.controller + " controller, " + std::to_string(r.trucks) + " trucks, " +
            plot::round_for_title(r.target_speed) + " m/s; collisions " + std::to_string(r.collisions) + ", min gap " +
            plot::round_for_title(r.min_gap_m) + " m";
  for (const auto& z : sc.ground) {
    m.rects.push_back({z.min.x(), z.min.y(), z.max.x(), z.max.y(), ground_fill(z.kind), world::to_string(z.kind), 0.7});
  }
  for (const auto& w : sc.walls) m.segments.push_back({w.a.x(), w.a.y(), w.b.x(), w.b.y(), "black", 3.0});
  for (const auto& c : sc.columns) m.discs.push_back({c.c.x(), c.c.y(), c.r, "#555"});
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    plot::Series path{truck_label(i), colour(i), {}, {}, i == 0 ? 2.5 : 1.5, false, false};
    for (const auto& s : r.series[i]) {
      path.x.push_back(s.px);
      path.y.push_back(s.py);
    }
    if (!r.series[i].empty()) m.markers.push_back({r.series[i].back().px, r.series[i].back().py, colour(i), 4.0});
    m.paths.push_back(std::move(path));
  }
  plot::write_file(file, plot::render_map(m));
}

// Over time, for trucks 2..L: the gap to the truck ahead (desired gap dashed), e_m1, e_m2.
void write_metrics(const std::string& file, const RunResult& r) {
  const bool em1_defined = r.trucks >= 3;  // e_m1 needs a truck two ahead
  struct Quantity {
    std::string title, name;
    double Sample::*value;
    double cap;  // [m]: a y axis beyond this (a lost truck, a run that fell apart) stops here
  };
  const Quantity quantities[] = {
      {"gap to the truck ahead, rear axle to rear axle (smallest footprint gap " + plot::round_for_title(r.min_gap_m) +
           " m)",
       "gap", &Sample::gap_lead, 60.0},
      {"e_m1 = |d(i-1,i+1)/2 - d(i-1,i)|, mean " + (em1_defined ? plot::round_for_title(r.em1_mean) + " m" : "n/a"),
       "e_m1", &Sample::em1, 30.0},
      {"e_m2 = |d(i-1,i) - d_desired|, mean " + plot::round_for_title(r.em2_mean) + " m", "e_m2", &Sample::em2, 30.0},
  };
  std::vector<plot::Panel> panels;
  for (const auto& q : quantities) {
    plot::Panel p;
    p.title = q.title;
    p.x = {"t", "s", 0.0, std::max(r.sim_seconds, 1.0)};
    p.y = {q.name, "m", 0.0, std::nullopt};
    double top = 0.0;
    for (std::size_t i = 1; i < r.series.size(); ++i) {
      plot::Series s{truck_label(i), colour(i), {}, {}, 1.2, false, false};
      for (const auto& sm : r.series[i]) {
        s.x.push_back(sm.t);
        s.y.push_back(sm.*q.value);
        if (std::isfinite(sm.*q.value)) top = std::max(top, sm.*q.value);
      }
      p.series.push_back(std::move(s));
    }
    if (top > q.cap) p.y.max = q.cap;
    panels.push_back(std::move(p));
  }
  panels[0].hlines.push_back({r.desired_gap, "desired " + plot::round_for_title(r.desired_gap) + " m", "black"});
  plot::write_file(file, plot::render_panels(panels, 1000.0));
}

}  // namespace

std::vector<std::string> write_outputs(const std::string& dir, const Scenario& sc, const RunResult& r) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    const std::string f = dir + "/truck" + std::to_string(i + 1) + ".csv";
    std::ofstream o(f);
    o << "t_s,px_m,py_m,yaw_rad,v_mps,steer_rad,cmd_speed_mps,cmd_steer_rad,gap_to_lead_m,em1_m,em2_m,mode\n";
    for (const auto& s : r.series[i]) {
      o << s.t << ',' << s.px << ',' << s.py << ',' << s.yaw << ',' << s.v << ',' << s.steer << ',' << s.cmd_speed << ','
        << s.cmd_steer << ',' << s.gap_lead << ',' << s.em1 << ',' << s.em2 << ','
        << stack::to_string(static_cast<stack::RunMode>(s.mode)) << '\n';
    }
    files.push_back(f);
  }
  write_map(dir + "/map.svg", sc, r);
  write_metrics(dir + "/metrics.svg", r);
  files.push_back(dir + "/map.svg");
  files.push_back(dir + "/metrics.svg");
  return files;
}

}  // namespace convoy::sim
