#pragma once
// What a run found, for people and for scripts: the trucks' own reports gathered, the
// fault detection delays, the --json object and the text lines. Scripts parse both, so
// keys and formats stay as they are.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "checker.hpp"
#include "options.hpp"
#include "trucks.hpp"

namespace convoy::launch {

// What the trucks wrote about themselves (truckI.json), across the convoy.
struct TruckReports {
  nlohmann::json per_truck = nlohmann::json::array();
  nlohmann::json rejected = nlohmann::json::object();  // reason -> samples, summed over the trucks
  nlohmann::json mode_changes = nlohmann::json::array();  // on the launch clock
  std::map<int, nlohmann::json> by_truck;  // each report as read
  int collisions = 0;  // with walls and columns, each truck in its own world
  bool failed = false;  // a truck not killed on schedule exited badly or left no usable report
};

// `max_speed_mps` by truck index, from truth; `start_real`: CLOCK_REALTIME at launch time 0.
[[nodiscard]] TruckReports gather_truck_reports(const std::vector<TruckProcess>& trucks,
                                                const std::vector<double>& max_speed_mps, std::int64_t start_real);

// For each fault that happened, how long until each neighbour of the faulty truck (and,
// for a cut, the cut truck itself) changed mode because of it [ms]; null: it never did.
// Per --restart: when the convoy was back, every truck driving in it again (CONVOY, or
// PLANNER: its local planner) and the restarted truck in CONVOY, and how long after the
// truck was started again that was (`rejoin_s`; null: not back by the end).
[[nodiscard]] nlohmann::json restart_rejoins(const std::vector<FaultEvent>& faults, const nlohmann::json& mode_changes,
                                             int trucks);
[[nodiscard]] nlohmann::json detection_delays(const std::vector<FaultEvent>& faults,
                                              std::map<int, nlohmann::json>& reports, int trucks);

// What the run was, as opposed to what it found.
struct RunFacts {
  int trucks = 0;
  std::string scenario;
  double duration_s = 0.0;
  bool netns = false;
  std::uint32_t domain = 0, convoy_id = 0;
  double deadline_ms = 0.0;
  std::string out_dir;
};

[[nodiscard]] nlohmann::json result_object(const RunFacts& run, const CheckSummary& check, const TruckReports& trucks,
                                           const nlohmann::json& detection);

// One JSON object with --json, else a summary line and one line per detection and mode change.
void print_result(const nlohmann::json& result, bool json);

}  // namespace convoy::launch
