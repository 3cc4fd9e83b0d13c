#include "plot_log.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>

#include "convoy/plot/svg_plot.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "metrics.hpp"
#include "stats.hpp"

namespace convoy::logtool {

namespace {

struct Truck {
  int index = 0;
  const fieldlog::LogFile* log = nullptr;
};

std::string label(int index) { return "truck " + std::to_string(index); }

// The scenario the run drove, from the first log that carries one; none if it does not load.
std::optional<sim::Scenario> logged_scenario(const std::vector<Truck>& trucks, std::vector<std::string>& notes) {
  for (const auto& t : trucks) {
    const auto it = t.log->config.find("scenario.yaml");
    if (it == t.log->config.end() || it->second.empty()) continue;
    try {
      return sim::parse_scenario(it->second, fieldlog::run_value(*t.log, "scenario_file", "scenario.yaml"));
    } catch (const std::exception& e) {
      notes.push_back(std::string("the logged scenario does not load, the map has no walls: ") + e.what());
      return std::nullopt;
    }
  }
  return std::nullopt;
}

plot::Series series(const std::string& name, std::size_t k, double width = 1.5) {
  plot::Series s;
  s.label = name;
  s.colour = plot::truck_colour(k);
  s.width = width;
  return s;
}

}  // namespace

std::vector<std::string> plot_logs(const std::vector<fieldlog::LogFile>& logs, const std::string& dir) {
  if (logs.empty()) throw std::runtime_error("plot: no log file");
  std::vector<Truck> trucks;
  for (const auto& f : logs) {
    const auto index = parse_int(fieldlog::run_value(f, "truck_index"));
    if (!index) throw std::runtime_error("plot: " + f.path + " names no truck_index in its run metadata");
    trucks.push_back({static_cast<int>(*index), &f});
  }
  std::sort(trucks.begin(), trucks.end(), [](const Truck& a, const Truck& b) { return a.index < b.index; });
  // One time line: seconds from the earliest period of any log (CLOCK_REALTIME).
  std::int64_t t0 = std::numeric_limits<std::int64_t>::max();
  for (const auto& t : trucks) {
    if (!t.log->periods.empty()) t0 = std::min(t0, t.log->periods.front().t_real_ns);
  }
  if (t0 == std::numeric_limits<std::int64_t>::max()) throw std::runtime_error("plot: the logs hold no control period");
  auto at = [t0](const fieldlog::Period& p) { return static_cast<double>(p.t_real_ns - t0) * 1e-9; };
  const std::string convoy = fieldlog::run_value(*trucks.front().log, "convoy_id", "?");
  std::vector<std::string> notes;

  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  auto write = [&](const std::string& name, const std::string& svg) {
    const std::string path = dir + "/" + name;
    plot::write_file(path, svg);
    files.push_back(path);
  };

  // With two or more trucks: the gaps, time-aligned as convoy-log metrics aligns them.
  std::optional<Metrics> m;
  if (trucks.size() >= 2) {
    try {
      m = metrics(logs, true);
    } catch (const MetricsRefused& e) {
      notes.push_back(std::string("no gaps.svg: ") + e.what());
    }
  }

  // map.svg: the paths the trucks estimated, over the logged scenario's world.
  {
    plot::MapFigure map;
    map.title = "convoy " + convoy + ", " + std::to_string(trucks.size()) + " truck log(s)" +
                (m ? ", min gap " + plot::round_for_title(m->min_gap_m) + " m" : std::string()) +
                " (odometry estimates)";
    if (const auto sc = logged_scenario(trucks, notes)) {
      for (const auto& w : sc->walls) map.segments.push_back({w.a.x(), w.a.y(), w.b.x(), w.b.y(), "black", 3.0});
      for (const auto& c : sc->columns) map.discs.push_back({c.c.x(), c.c.y(), c.r, "#555"});
      for (const auto& z : sc->ground) {
        map.rects.push_back({z.min.x(), z.min.y(), z.max.x(), z.max.y(), "#d9c2a7", world::to_string(z.kind), 0.7});
      }
    }
    for (std::size_t k = 0; k < trucks.size(); ++k) {
      plot::Series s = series(label(trucks[k].index), static_cast<std::size_t>(trucks[k].index - 1), k == 0 ? 2.5 : 1.5);
      for (const auto& p : trucks[k].log->periods) {
        if (!p.ego_have) continue;
        s.x.push_back(p.odom_px);
        s.y.push_back(p.odom_py);
      }
      if (!s.x.empty()) map.markers.push_back({s.x.back(), s.y.back(), s.colour, 4.0});
      map.paths.push_back(std::move(s));
    }
    write("map.svg", plot::render_map(map));
  }

  if (m) {
    plot::Panel p;
    p.title = "gap to the truck ahead, rear axle to rear axle (estimates); e_m2 mean " +
              plot::round_for_title(m->em2_mean) + " m, smallest footprint gap " + plot::round_for_title(m->min_gap_m) +
              " m";
    p.x = {"t", "s", std::nullopt, std::nullopt};
    p.y = {"gap", "m", 0.0, std::nullopt};
    const double offset = static_cast<double>(m->start_ns - t0) * 1e-9;
    for (std::size_t i = 0; i < m->pairs.size(); ++i) {
      plot::Series s = series(label(m->pairs[i].lead) + " to " + std::to_string(m->pairs[i].follow),
                              static_cast<std::size_t>(m->pairs[i].follow - 1));
      for (std::size_t k = 0; k < m->series_t.size() && k < m->series_gap[i].size(); ++k) {
        s.x.push_back(m->series_t[k] + offset);
        s.y.push_back(m->series_gap[i][k]);
      }
      p.series.push_back(std::move(s));
    }
    plot::Series d;
    d.label = "d_desired";
    d.dashed = true;
    for (std::size_t k = 0; k < m->series_t.size() && k < m->series_desired.size(); ++k) {
      d.x.push_back(m->series_t[k] + offset);
      d.y.push_back(m->series_desired[k]);
    }
    p.series.push_back(std::move(d));
    write("gaps.svg", plot::render_panels({p}));
  }

  // speeds.svg: what each truck drove at, what it commanded, and v_t.
  {
    plot::Panel measured, commanded;
    measured.title = "speed, odometry estimate";
    commanded.title = "speed command (dashed: v_t)";
    for (auto* p : {&measured, &commanded}) {
      p->x = {"t", "s", std::nullopt, std::nullopt};
      p->y = {"v", "m/s", 0.0, std::nullopt};
    }
    double v_max = 0.0;
    for (const auto& t : trucks) {
      const auto c = static_cast<std::size_t>(t.index - 1);
      plot::Series v = series(label(t.index), c), cmd = series(label(t.index), c), vt = series("", c, 1.0);
      vt.dashed = true;
      vt.step = true;
      for (const auto& p : t.log->periods) {
        v.x.push_back(at(p));
        v.y.push_back(p.ego_have ? p.odom_v : std::numeric_limits<double>::quiet_NaN());
        cmd.x.push_back(at(p));
        cmd.y.push_back(p.cmd_speed);
        vt.x.push_back(at(p));
        vt.y.push_back(p.target_speed);
        v_max = std::max({v_max, p.odom_v, p.cmd_speed});
      }
      measured.series.push_back(std::move(v));
      commanded.series.push_back(std::move(cmd));
      commanded.series.push_back(std::move(vt));
    }
    measured.title += ", highest " + plot::round_for_title(v_max) + " m/s";
    write("speeds.svg", plot::render_panels({measured, commanded}));
  }

  // modes.svg: each truck's run mode over time, with the names of the modes.
  {
    plot::Panel p;
    p.title = "run mode";
    p.x = {"t", "s", std::nullopt, std::nullopt};
    p.y = {"mode", "", std::nullopt, std::nullopt};
    for (int k = 0; k <= static_cast<int>(stack::RunMode::kPlanner); ++k) {
      p.y_categories.emplace_back(k, stack::to_string(static_cast<stack::RunMode>(k)));
    }
    // Trucks a little apart, so lines on the same mode stay visible.
    const double spread = trucks.size() > 1 ? 0.3 / static_cast<double>(trucks.size() - 1) : 0.0;
    for (std::size_t k = 0; k < trucks.size(); ++k) {
      plot::Series s = series(label(trucks[k].index), static_cast<std::size_t>(trucks[k].index - 1));
      s.step = true;
      const double dy = -0.15 + spread * static_cast<double>(k);
      for (const auto& pr : trucks[k].log->periods) {
        s.x.push_back(at(pr));
        s.y.push_back(pr.mode + (trucks.size() > 1 ? dy : 0.0));
      }
      p.series.push_back(std::move(s));
    }
    p.height_px = 320.0;
    write("modes.svg", plot::render_panels({p}));
  }

  // solve.svg: the truck step's time (the solve and everything around it) and iterations.
  {
    plot::Panel time, iterations;
    time.x = iterations.x = {"t", "s", std::nullopt, std::nullopt};
    time.y = {"truck step", "us", 0.0, std::nullopt};
    iterations.y = {"iterations", "", 0.0, std::nullopt};
    std::vector<double> all;
    for (const auto& t : trucks) {
      const auto c = static_cast<std::size_t>(t.index - 1);
      plot::Series us = series(label(t.index), c, 1.0), it = series(label(t.index), c, 1.0);
      it.step = true;
      for (const auto& p : t.log->periods) {
        us.x.push_back(at(p));
        us.y.push_back(static_cast<double>(p.step_ns) * 1e-3);
        it.x.push_back(at(p));
        it.y.push_back(p.iterations);
        all.push_back(static_cast<double>(p.step_ns) * 1e-3);
      }
      time.series.push_back(std::move(us));
      iterations.series.push_back(std::move(it));
    }
    time.title = "truck step time (solve and all around it): p50 " + plot::round_for_title(percentile(all, 0.5)) +
                 " us, p99 " + plot::round_for_title(percentile(all, 0.99)) + " us";
    iterations.title = "iLQR iterations per period";
    write("solve.svg", plot::render_panels({time, iterations}));
  }
  for (const auto& n : notes) std::fprintf(stderr, "convoy-log plot: %s\n", n.c_str());
  return files;
}

}  // namespace convoy::logtool
