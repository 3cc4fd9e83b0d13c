#pragma once
// The fault campaign (`convoy-sim faults`): runs each scenario of a folder
// (config/scenarios/faults/ by default) and applies its `check:` section to the run. One
// row per scenario: what it injects, the pass criterion, the measured figures, PASS/FAIL.
// Format and JSON fields: app/sim/README.md, "Fault campaign".
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/sim/scenario.hpp"
#include "convoy/sim/simulator.hpp"

namespace convoy::sim {

// One truck that had to stop (an entry of check.stops).
struct StopFigure {
  int truck = 0;               // 1-based
  double v0 = 0.0;             // its ground-truth speed at from_s [m/s]
  double distance_m = 0.0;     // travelled from from_s until it first stood [m] (to the end if never)
  double decel = 0.0;          // the deceleration it is measured against [m/s^2]
  double bound_m = 0.0;        // v0^2 / (2 decel) + allowance [m]
  double stopped_at_s = -1.0;  // when it first stood after from_s; < 0: never
  bool pass = false;           // distance_m <= bound_m and stopped_at_s <= by_s
};

struct DriveFigure {  // one truck of a drives check
  int truck = 0;
  double from_s = 0.0, to_s = 0.0;
  double distance_m = 0.0;      // driven in the window [m]
  double min_distance_m = 0.0;  // required [m]
  bool pass = false;
};

struct CheckResult {
  std::string name, file;
  std::string injects;    // the scenario's description
  std::string criterion;  // the check, in words
  std::string figure;     // the measured figures, in words
  bool pass = false;
  std::vector<std::string> failures;  // one line per failed criterion
  // Measured.
  double min_gap_m = 0.0;  // smallest footprint gap between consecutive trucks [m]
  int collisions = 0;
  std::uint64_t nonfinite_commands = 0;
  double loss = 0.0;          // copies lost / copies sent on the radio link
  double max_offset_m = 0.0;  // largest distance of any truck's rear axle from the mission path [m]
  std::vector<StopFigure> stops;
  std::vector<DriveFigure> drives;
};

// Applies sc.check (which must be there) to `r`, a run made with RunOptions::record.
// `vehicle_decel`: the decel a stop is measured against when the check gives none (the
// controller's |vehicle.accel_min|).
[[nodiscard]] CheckResult evaluate(const Scenario& sc, const RunResult& r, double vehicle_decel);

// The *.yaml files of `dir`, sorted by name. Throws ScenarioError when there is none.
[[nodiscard]] std::vector<std::string> fault_scenario_files(const std::string& dir);

[[nodiscard]] nlohmann::ordered_json to_json(const CheckResult& c);

}  // namespace convoy::sim
