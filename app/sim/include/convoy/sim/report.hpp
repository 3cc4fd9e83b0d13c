#pragma once
// What convoy-sim writes: the JSON object of a run, per-truck CSV series and pictures.
#include <string>

#include <nlohmann/json.hpp>

#include "convoy/sim/scenario.hpp"
#include "convoy/sim/simulator.hpp"

namespace convoy::sim {

// The run as JSON. With timing = false the wall-clock fields are null, which makes the
// object byte-identical for the same scenario, options and seed.
[[nodiscard]] nlohmann::ordered_json to_json(const RunResult& r, bool timing);

// Writes truck<i>.csv, map.svg (paths over the map with obstacles and ground zones) and
// metrics.svg (gaps, e_m1 and e_m2 over time) into dir. Returns the files written.
std::vector<std::string> write_outputs(const std::string& dir, const Scenario& sc, const RunResult& r);

}  // namespace convoy::sim
