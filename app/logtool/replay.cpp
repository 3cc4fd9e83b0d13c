#include "replay.hpp"

#include <sys/utsname.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>

#include "convoy/config/truck_config.hpp"
#include "convoy/control/path_spec.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/stack/truck_config.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "convoy/stack/truck_record.hpp"

namespace convoy::logtool {

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

const std::string& config_text(const fieldlog::LogFile& f, const std::string& name) {
  const auto it = f.config.find(name);
  if (it == f.config.end() || it->second.empty()) {
    throw std::runtime_error(f.path + ": the log holds no " + name + " (convoy.config metadata): cannot rebuild the truck");
  }
  return it->second;
}

int run_int(const fieldlog::LogFile& f, const std::string& key) {
  const std::string v = fieldlog::run_value(f, key);
  try {
    return std::stoi(v);
  } catch (const std::exception&) {
    throw std::runtime_error(f.path + ": run metadata '" + key + "' is '" + v + "', not a number");
  }
}

// The grids a run's periods name, densified one at a time as a period asks.
class Grids {
 public:
  void add(const fieldlog::Grid& g) { by_seq_[g.seq] = &g; }
  // The view of grid `seq`, or an invalid view when the log does not hold it.
  control::OccupancyView view(std::uint64_t seq) {
    const auto it = by_seq_.find(seq);
    if (it == by_seq_.end()) return {};
    const fieldlog::Grid& g = *it->second;
    if (seq != dense_seq_ || !have_) {
      dense_.assign(static_cast<std::size_t>(g.cells_x) * static_cast<std::size_t>(g.cells_y), 0);
      for (std::size_t k = 0; k < g.cell.size() && k < g.count.size(); ++k) {
        if (g.cell[k] < dense_.size()) dense_[g.cell[k]] = g.count[k];
      }
      dense_seq_ = seq;
      have_ = true;
    }
    return {dense_.data(), g.cells_x, g.cells_y, g.resolution, g.min_points, g.px, g.py, g.yaw};
  }

 private:
  std::map<std::uint64_t, const fieldlog::Grid*> by_seq_;
  std::vector<std::uint8_t> dense_;
  std::uint64_t dense_seq_ = 0;
  bool have_ = false;
};

// A station's mission rebuilt as the comms task built it: the waypoints through the
// same spline.
std::unique_ptr<stack::Mission> rebuild_mission(const fieldlog::Mission& m) {
  auto out = std::make_unique<stack::Mission>();
  control::PathSpec spec;
  spec.kind = control::PathSpec::Kind::kWaypoints;
  for (std::size_t k = 0; k < m.x.size() && k < m.y.size(); ++k) (void)spec.waypoints.push({m.x[k], m.y[k]});
  if (!control::build_path(spec, out->path).ok() || !out->path.usable()) return nullptr;
  out->seq = m.seq;
  return out;
}

}  // namespace

ReplayResult replay(const std::vector<fieldlog::LogFile>& files, const ReplayOptions& o) {
  if (files.empty()) throw std::runtime_error("replay: no log file");
  // A rotated log's files in their order (the segment numbers, not the command line's),
  // all of one run, none missing.
  std::vector<const fieldlog::LogFile*> order;
  for (const auto& f : files) order.push_back(&f);
  auto segment_of = [](const fieldlog::LogFile& f) {
    const std::string s = fieldlog::run_value(f, "segment", "0");
    try {
      return std::stoi(s);
    } catch (const std::exception&) {
      throw std::runtime_error(f.path + ": run metadata 'segment' is '" + s + "', not a number");
    }
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](const auto* a, const auto* b) { return segment_of(*a) < segment_of(*b); });
  for (std::size_t k = 0; k < order.size(); ++k) {
    const fieldlog::LogFile& f = *order[k];
    if (segment_of(f) != static_cast<int>(k)) {
      throw std::runtime_error(k == 0 ? f.path + " is segment " + std::to_string(segment_of(f)) +
                                            " of a rotated log: replay needs the run from its first file (the "
                                            "truck's state carries over from period to period)"
                                      : "replay: segment " + std::to_string(k) + " of the run is missing (" +
                                            f.path + " is segment " + std::to_string(segment_of(f)) + ")");
    }
    if (fieldlog::run_value(f, "started_utc_ns") != fieldlog::run_value(*order[0], "started_utc_ns")) {
      throw std::runtime_error("replay: " + f.path + " is from another run than " + order[0]->path +
                               " (started_utc_ns differs)");
    }
  }
  const fieldlog::LogFile& first = *order.front();
  ReplayResult res;
  res.recorded_version = fieldlog::run_value(first, "version", "unknown");
  utsname host{};
  (void)uname(&host);
  res.recorded_arch = fieldlog::run_value(first, "arch", "unknown");
  res.replaying_arch = host.machine;
  res.controller_source = o.controller_source;
  res.truck_source = o.truck_source;
  const std::string& controller = o.controller_text.empty() ? config_text(first, "controller.yaml") : o.controller_text;
  config::TruckConfig cfg;
  sim::Scenario scenario;
  try {
    const std::string& truck = o.truck_text.empty() ? config_text(first, "truck.yaml") : o.truck_text;
    cfg = config::parse_truck_config(truck, fieldlog::run_value(first, "truck_file", "truck.yaml"), &controller);
    scenario = sim::parse_scenario(config_text(first, "scenario.yaml"),
                                   fieldlog::run_value(first, "scenario_file", "scenario.yaml"));
  } catch (const std::exception& e) {
    throw std::runtime_error(first.path + ": the logged config does not load: " + e.what());
  }
  // convoyd's command line overrides, as it applied them.
  cfg.runtime.truck_index = run_int(first, "truck_index");
  cfg.runtime.convoy_size = run_int(first, "convoy_size");
  auto path = std::make_unique<control::Path>();
  control::build_path(scenario.path, *path);
  const auto truck = stack::make_truck(cfg, scenario.path_known_to_followers, path.get());

  Grids grids;
  std::map<std::uint32_t, const fieldlog::Mission*> missions;
  for (const auto* f : order) {
    for (const auto& g : f->grids) grids.add(g);
    for (const auto& m : f->missions) missions[m.seq] = &m;
  }
  std::unique_ptr<stack::Mission> mission;
  std::optional<std::uint64_t> last;
  for (const auto* f : order) {
    for (const fieldlog::Period& r : f->periods) {
      if (last && r.period <= *last) {
        throw std::runtime_error(f->path + ": period " + std::to_string(r.period) + " after period " +
                                 std::to_string(*last) + ": the records are not one run in order");
      }
      if (last && r.period > *last + 1) {
        res.gaps += r.period - *last - 1;
        if (!res.first_gap) res.first_gap = *last;
      }
      last = r.period;
      stack::TruckInputs in = stack::inputs_from(r);
      if (r.grid_used) {
        in.grid = grids.view(r.grid_seq);
        if (!control::view_valid(in.grid)) ++res.missing_grids;
      }
      if (r.mission_taken) {
        const auto it = missions.find(r.mission_seq);
        mission = it == missions.end() ? nullptr : rebuild_mission(*it->second);
        if (!mission) ++res.missing_missions;
        in.new_mission = mission.get();
      }
      const stack::TruckOutputs out = truck->step(in);
      ++res.records;
      const bool cmd_same = same_bits(out.cmd.speed, r.cmd_speed) && same_bits(out.cmd.steer, r.cmd_steer_out);
      const bool mode_same = static_cast<std::uint8_t>(out.mode) == r.mode;
      if (!mode_same) ++res.mode_mismatches;
      if (!cmd_same) ++res.mismatches;
      if ((!cmd_same || !mode_same) && !res.first_mismatch) {
        res.first_mismatch = ReplayMismatch{r.period,       r.t,       r.cmd_speed, r.cmd_steer_out, out.cmd.speed,
                                            out.cmd.steer, r.mode,    static_cast<std::uint8_t>(out.mode)};
      }
    }
  }
  return res;
}

nlohmann::ordered_json to_json(const ReplayResult& r) {
  nlohmann::ordered_json j;
  j["records"] = r.records;
  j["mismatches"] = r.mismatches;
  if (r.first_mismatch) {
    const ReplayMismatch& m = *r.first_mismatch;
    j["first_mismatch"] = {{"period", m.period},
                           {"t", m.t},
                           {"recorded", {{"speed", m.recorded_speed}, {"steer", m.recorded_steer},
                                         {"mode", stack::to_string(static_cast<stack::RunMode>(m.recorded_mode))}}},
                           {"replayed", {{"speed", m.replayed_speed}, {"steer", m.replayed_steer},
                                         {"mode", stack::to_string(static_cast<stack::RunMode>(m.replayed_mode))}}}};
  } else {
    j["first_mismatch"] = nullptr;
  }
  j["mode_mismatches"] = r.mode_mismatches;
  j["gaps"] = r.gaps;
  j["first_gap_after_period"] = r.first_gap ? nlohmann::ordered_json(*r.first_gap) : nlohmann::ordered_json(nullptr);
  j["missing_grids"] = r.missing_grids;
  j["missing_missions"] = r.missing_missions;
  j["recorded_version"] = r.recorded_version;
  j["recorded_arch"] = r.recorded_arch;
  j["replaying_arch"] = r.replaying_arch;
  j["controller"] = r.controller_source;
  j["truck_config"] = r.truck_source;
  return j;
}

}  // namespace convoy::logtool
