// convoy-sim: the deterministic lock-step simulator.
//
//   convoy-sim run SCENARIO.yaml [--controller convoy|base] [--trucks L] [--seed S]
//                  [--speed V] [--out DIR] [--json] [--no-timing] [--config FILE]
//   convoy-sim table [--json] [--out DIR] [--seed S] [--no-timing] [--config FILE]
//   convoy-sim sweep SCENARIO.yaml --speeds 4,5,6,7,8 [--trucks L] [--seed S] [--out DIR]
//                    [--json] [--no-timing]
//   convoy-sim faults [--json] [--seed S] [--no-timing] [--scenarios DIR]
//   (all also take --config FILE and --truck-config FILE: the truck policy,
//   config/truck.yaml by default)
//
// Exit codes: 0 ok (faults: every row passed), 1 a fault row failed, 2 bad input
// (scenario, config, options).
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "convoy/config/config_dir.hpp"
#include "convoy/runtime/cli_checks.hpp"

#include "convoy/config/controller_config.hpp"
#include "convoy/sim/faults.hpp"
#include "convoy/sim/report.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/sim/simulator.hpp"
#include "convoy/stack/truck_config.hpp"

namespace {

using namespace convoy;

struct PaperRow {
  const char* file;
  const char* title;
  double base_em1, ours_em1, base_em2, ours_em2;
};
// The paper's results table (section 6): average error metrics in metres.
constexpr PaperRow kPaper[] = {
    {"straight.yaml", "Straight line", 1.35, 0.31, 1.08, 0.44},
    {"sine.yaml", "Sine curve", 1.12, 0.30, 0.80, 0.47},
    {"infinity.yaml", "Infinity loop", 1.69, 0.32, 2.82, 0.73},
    {"tight_turns.yaml", "Tight turn", 0.72, 0.18, 0.65, 0.37},
    {"tunnel.yaml", "Tunnel", 10.20, 1.08, 10.94, 2.24},
    {"race_track.yaml", "Race track", 3.77, 1.45, 2.29, 1.02},
    {"column_room.yaml", "Column room", 1.91, 0.97, 5.61, 0.95},
    {"corridor.yaml", "Long corridor", 3.78, 0.89, 5.14, 0.68},
};
// Ours beyond the paper's table: Algorithm 1's environments, obstacles on the path.
struct PlannerRow {
  const char* file;
  const char* title;
};
constexpr PlannerRow kPlannerRows[] = {
    {"column_room_blocked.yaml", "Column room, blocked"},
    {"corridor_debris.yaml", "Corridor with debris"},
};

sim::SimParams sim_params(const std::string& config, const std::string& truck_config) {
  sim::SimParams p;
  p.controller = config::load_controller_config(config);
  // The truck policy (timeouts, stops) as the trucks run it; its controller file is not
  // used here, --config is.
  const config::TruckConfig tc = config::load_truck_config(truck_config);
  p.truck = stack::truck_params(tc.runtime);
  p.vehicle_command_timeout_s = tc.vesc.command_timeout_ms / 1000.0;
  p.base.wheelbase = p.controller.vehicle.wheelbase_m;
  p.base.steer_max = p.controller.vehicle.steer_max;
  p.base.min_gap = p.controller.gains.k_min_gap;
  p.base.headway = p.controller.gains.lambda1;
  return p;
}

void print_summary(const sim::RunResult& r, bool timing) {
  std::printf("%s, %s controller, %d trucks, %.1f m/s, seed %llu, %.1f s simulated\n", r.scenario.c_str(),
              r.controller.c_str(), r.trucks, r.target_speed, static_cast<unsigned long long>(r.seed), r.sim_seconds);
  std::printf("  e_m1 mean %.3f m   e_m2 mean %.3f m   (desired gap %.2f m)\n", r.em1_mean, r.em2_mean, r.desired_gap);
  std::printf("  min gap %.2f m   collisions %d   settle time %s   mean speed %.2f m/s   fallbacks %d\n", r.min_gap_m,
              r.collisions, r.settle_time_s >= 0 ? (std::to_string(r.settle_time_s) + " s").c_str() : "never",
              r.mean_speed, r.fallbacks);
  std::printf("  planner %.1f s over the trucks, entered %d times, %d periods without a free path\n", r.planner_s,
              r.planner_switches, r.planner_stops);
  for (const auto& c : r.collision_log) std::printf("  collision: %s\n", c.c_str());
  if (timing) {
    std::printf("  solve per truck and period: p50 %.1f us, p99 %.1f us; wall %.2f s (%.0fx real time)\n", r.solve_us_p50,
                r.solve_us_p99, r.wall_seconds, r.sim_seconds / std::max(r.wall_seconds, 1e-9));
  }
}

struct RunArgs {
  std::string scenario_file, controller = "convoy", out_dir;
  int trucks = 0;
  std::uint64_t seed = 1;
  double speed = -1.0;
  bool json = false, no_timing = false, no_planner = false;
};

void run_one(const RunArgs& a, const sim::SimParams& params) {
  const sim::Scenario sc = sim::load_scenario(a.scenario_file);
  sim::RunOptions o;
  o.controller = a.controller == "base" ? sim::ControllerKind::kBase : sim::ControllerKind::kConvoy;
  o.trucks = a.trucks;
  o.seed = a.seed;
  o.speed = a.speed;
  o.record = !a.out_dir.empty();
  const sim::RunResult r = sim::run(sc, params, o);
  if (a.json) {
    std::cout << sim::to_json(r, !a.no_timing).dump() << "\n";
  } else {
    print_summary(r, !a.no_timing);
  }
  if (!a.out_dir.empty()) {
    const auto files = sim::write_outputs(a.out_dir, sc, r);
    if (!a.json) {
      std::printf("  pictures: %s/map.svg, %s/metrics.svg (and %zu CSV files)\n", a.out_dir.c_str(), a.out_dir.c_str(),
                  files.size() - 2);
    }
  }
}

// One environment with both controllers, base first: each run into `all` (and its files
// under --out).
std::array<sim::RunResult, 2> run_both(const std::string& file, const RunArgs& a, const sim::SimParams& params,
                                       nlohmann::ordered_json& all) {
  const sim::Scenario sc = sim::load_scenario(file);
  std::array<sim::RunResult, 2> res;
  for (int c = 0; c < 2; ++c) {
    sim::RunOptions o;
    o.controller = c == 0 ? sim::ControllerKind::kBase : sim::ControllerKind::kConvoy;
    o.seed = a.seed;
    o.record = !a.out_dir.empty();
    res[c] = sim::run(sc, params, o);
    all.push_back(sim::to_json(res[c], !a.no_timing));
    if (!a.out_dir.empty()) (void)sim::write_outputs(a.out_dir + "/" + sc.name + "-" + res[c].controller, sc, res[c]);
  }
  return res;
}

void run_table(const std::string& scen_dir, const RunArgs& a, const sim::SimParams& params) {
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  std::vector<std::string> lines;
  lines.push_back("| Environment | e_m1 base (paper) | e_m1 ours (paper) | e_m1 base | e_m1 ours | e_m2 base (paper) | e_m2 ours (paper) | e_m2 base | e_m2 ours | collisions base/ours | min gap ours [m] |");
  lines.push_back("|---|---|---|---|---|---|---|---|---|---|---|");
  for (const PaperRow& row : kPaper) {
    const auto res = run_both(scen_dir + "/" + row.file, a, params, all);
    char buf[512];
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %d/%d | %.2f |", row.title,
                  row.base_em1, row.ours_em1, res[0].em1_mean, res[1].em1_mean, row.base_em2, row.ours_em2,
                  res[0].em2_mean, res[1].em2_mean, res[0].collisions, res[1].collisions, res[1].min_gap_m);
    lines.push_back(buf);
  }
  // Algorithm 1's rows: no figures in the paper; the planner's time and switches beside.
  lines.push_back("");
  lines.push_back("| Environment (not in the paper) | e_m1 base | e_m1 ours | e_m2 base | e_m2 ours | collisions base/ours | min gap ours [m] | planner s base/ours | planner switches base/ours |");
  lines.push_back("|---|---|---|---|---|---|---|---|---|");
  for (const PlannerRow& row : kPlannerRows) {
    const auto res = run_both(scen_dir + "/" + row.file, a, params, all);
    char buf[512];
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %.2f | %.2f | %d/%d | %.2f | %.1f/%.1f | %d/%d |", row.title,
                  res[0].em1_mean, res[1].em1_mean, res[0].em2_mean, res[1].em2_mean, res[0].collisions,
                  res[1].collisions, res[1].min_gap_m, res[0].planner_s, res[1].planner_s, res[0].planner_switches,
                  res[1].planner_switches);
    lines.push_back(buf);
  }
  if (a.json) {
    std::cout << all.dump() << "\n";
  } else {
    for (const auto& l : lines) std::printf("%s\n", l.c_str());
  }
}

// One scenario at several target speeds, both controllers (base first), each beside a
// single truck with the same controller on the same course at the same speed:
// speed_ratio = the convoy's mean speed over that truck's (the paper's average-speed
// comparison, section 6).
void run_sweep(const std::vector<double>& speeds, const RunArgs& a, const sim::SimParams& params) {
  const sim::Scenario sc = sim::load_scenario(a.scenario_file);
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  std::vector<std::string> lines;
  lines.push_back("| v_t [m/s] | controller | e_m1 [m] | e_m2 [m] | min gap [m] | collisions | mean speed [m/s] | single truck [m/s] | speed ratio |");
  lines.push_back("|---|---|---|---|---|---|---|---|---|");
  for (const double v : speeds) {
    for (int c = 0; c < 2; ++c) {
      sim::RunOptions o;
      o.controller = c == 0 ? sim::ControllerKind::kBase : sim::ControllerKind::kConvoy;
      o.seed = a.seed;
      o.speed = v;
      sim::RunOptions single = o;  // the same controller, alone on the course
      single.trucks = 1;
      const sim::RunResult alone = sim::run(sc, params, single);
      o.trucks = a.trucks;
      o.record = !a.out_dir.empty();
      const sim::RunResult r = sim::run(sc, params, o);
      const double ratio = alone.mean_speed > 0.0 ? r.mean_speed / alone.mean_speed : std::nan("");
      nlohmann::ordered_json j = sim::to_json(r, !a.no_timing);
      j["single_truck_mean_speed"] = alone.mean_speed;
      j["speed_ratio"] = std::isfinite(ratio) ? nlohmann::ordered_json(ratio) : nlohmann::ordered_json(nullptr);
      all.push_back(j);
      char buf[512];
      std::snprintf(buf, sizeof buf, "| %.1f | %s | %.3f | %.3f | %.2f | %d | %.2f | %.2f | %.3f |", v, r.controller.c_str(),
                    r.em1_mean, r.em2_mean, r.min_gap_m, r.collisions, r.mean_speed, alone.mean_speed, ratio);
      lines.push_back(buf);
      if (!a.out_dir.empty()) {
        char dir[64];
        std::snprintf(dir, sizeof dir, "/%s-%g", r.controller.c_str(), v);
        (void)sim::write_outputs(a.out_dir + dir, sc, r);
      }
    }
  }
  if (a.json) {
    std::cout << all.dump() << "\n";
  } else {
    std::printf("%s, %d trucks, seed %llu\n", sc.name.c_str(), a.trucks > 0 ? a.trucks : sc.trucks,
                static_cast<unsigned long long>(a.seed));
    for (const auto& l : lines) std::printf("%s\n", l.c_str());
  }
}

// The fault campaign: each scenario of the folder, run and checked. True when every row passed.
bool run_faults(const std::string& dir, const RunArgs& a, const sim::SimParams& params) {
  // Every file is read before the first run, so a bad one is exit code 2 at once.
  std::vector<sim::Scenario> scenarios;
  for (const std::string& f : sim::fault_scenario_files(dir)) {
    scenarios.push_back(sim::load_scenario(f));
    if (!scenarios.back().check) {
      throw sim::ScenarioError(f + ": no 'check' section; a fault scenario states what it must pass");
    }
  }
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  bool all_pass = true;
  std::vector<std::string> lines;
  lines.push_back("| Scenario | Injects | Pass criterion | Measured | Result |");
  lines.push_back("|---|---|---|---|---|");
  for (const sim::Scenario& sc : scenarios) {
    sim::RunOptions o;
    o.seed = a.seed;
    o.record = true;  // the stop and path checks read the ground-truth series
    const sim::RunResult r = sim::run(sc, params, o);
    const sim::CheckResult c = sim::evaluate(sc, r, -params.controller.vehicle.accel_min);
    all_pass = all_pass && c.pass;
    nlohmann::ordered_json j = sim::to_json(c);
    j["run"] = sim::to_json(r, !a.no_timing);
    all.push_back(j);
    std::string result = c.pass ? "PASS" : "FAIL";
    for (const auto& f : c.failures) result += "; " + f;
    lines.push_back("| " + c.name + " | " + c.injects + " | " + c.criterion + " | " + c.figure + " | " + result + " |");
  }
  if (a.json) {
    std::cout << all.dump() << "\n";
  } else {
    for (const auto& l : lines) std::printf("%s\n", l.c_str());
  }
  return all_pass;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"convoy-sim: the convoy in a simulated world, lock-step and deterministic"};
  app.require_subcommand(1);
  std::string config = config::default_config_dir() + "/controller.yaml";
  app.add_option("--config", config, "controller YAML")->check(CLI::ExistingFile);
  std::string truck_config = config::default_config_dir() + "/truck.yaml";
  app.add_option("--truck-config", truck_config, "truck YAML: the runtime.* policy every simulated truck runs")
      ->check(CLI::ExistingFile);

  auto* run = app.add_subcommand("run", "run one scenario");
  RunArgs args;
  run->add_option("scenario", args.scenario_file, "scenario YAML")->required();
  run->add_option("--controller", args.controller, "convoy or base")->check(CLI::IsMember({"convoy", "base"}));
  run->add_option("--trucks", args.trucks, "number of trucks (default: the scenario's)")->check(CLI::Range(1, 100));
  run->add_option("--seed", args.seed, "random seed")->check(runtime::whole_in(0, 1ull << 53));
  run->add_option("--speed", args.speed, "target speed [m/s] (default: the scenario's)")
      ->check(runtime::finite_in(0.0, 12.0, "m/s"));
  run->add_option("--out", args.out_dir, "write per-truck CSV and SVG pictures here")->check(runtime::writable_dir());
  run->add_flag("--json", args.json, "print one JSON object");
  run->add_flag("--no-planner", args.no_planner,
                "switch Algorithm 1's local planner off (planner.enabled 0): the convoy controller alone");
  run->add_flag("--no-timing", args.no_timing, "leave out wall-clock figures (byte-identical output per seed)");

  auto* table = app.add_subcommand("table", "all eight environments, both controllers, beside the paper");
  std::string scen_dir = config::default_config_dir() + "/scenarios";
  table->add_option("--scenarios", scen_dir, "folder with the eight scenario files")->check(CLI::ExistingDirectory);
  table->add_flag("--json", args.json, "print a JSON array of the runs");
  table->add_option("--out", args.out_dir, "write each run's CSV and pictures under DIR/<scenario>-<controller>/")
      ->check(runtime::writable_dir());
  table->add_option("--seed", args.seed, "random seed")->check(runtime::whole_in(0, 1ull << 53));
  table->add_flag("--no-timing", args.no_timing, "leave out wall-clock figures");
  auto* sweep = app.add_subcommand("sweep", "one scenario at several target speeds, both controllers, with speed_ratio");
  std::vector<double> speeds;
  sweep->add_option("scenario", args.scenario_file, "scenario YAML")->required();
  sweep->add_option("--speeds", speeds, "target speeds [m/s], comma separated (e.g. 4,5,6,7,8)")
      ->required()
      ->delimiter(',')
      ->check(runtime::finite_in(0.0, 12.0, "m/s"));
  sweep->add_option("--trucks", args.trucks, "number of trucks (default: the scenario's)")->check(CLI::Range(1, 100));
  sweep->add_option("--seed", args.seed, "random seed")->check(runtime::whole_in(0, 1ull << 53));
  sweep->add_option("--out", args.out_dir, "write each run's CSV and pictures under DIR/<controller>-<speed>/")
      ->check(runtime::writable_dir());
  sweep->add_flag("--json", args.json, "print a JSON array, one object per speed and controller");
  sweep->add_flag("--no-timing", args.no_timing, "leave out wall-clock figures");
  auto* faults = app.add_subcommand("faults", "the fault campaign: every scenario of a folder, run and checked");
  std::string fault_dir = config::default_config_dir() + "/scenarios/faults";
  faults->add_option("--scenarios", fault_dir, "folder of fault scenarios, each with a check section")
      ->check(CLI::ExistingDirectory);
  faults->add_flag("--json", args.json, "print a JSON array, one object per row");
  faults->add_option("--seed", args.seed, "random seed")->check(runtime::whole_in(0, 1ull << 53));
  faults->add_flag("--no-timing", args.no_timing, "leave out wall-clock figures");
  // Subcommand options may also come before the subcommand.
  app.fallthrough();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  sim::SimParams params;
  try {
    params = sim_params(config, truck_config);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "convoy-sim: %s\n", e.what());
    return 2;
  }

  if (args.no_planner) params.controller.planner.enabled = false;
  for (const double v : speeds) {
    if (v > params.controller.vehicle.speed_max) {
      std::fprintf(stderr, "convoy-sim: --speeds %g is above vehicle.speed_max %g of %s\n", v,
                   params.controller.vehicle.speed_max, config.c_str());
      return 2;
    }
  }
  if (args.speed > params.controller.vehicle.speed_max) {
    std::fprintf(stderr, "convoy-sim: --speed %g is above vehicle.speed_max %g of %s\n", args.speed,
                 params.controller.vehicle.speed_max, config.c_str());
    return 2;
  }

  try {
    if (*run) {
      run_one(args, params);
    } else if (*sweep) {
      run_sweep(speeds, args, params);
    } else if (*faults) {
      return run_faults(fault_dir, args, params) ? 0 : 1;
    } else {
      run_table(scen_dir, args, params);
    }
    return 0;
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "convoy-sim: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // outputs that became unwritable during the run (disk full)
    std::fprintf(stderr, "convoy-sim: %s\n", e.what());
    return 1;
  }
}
