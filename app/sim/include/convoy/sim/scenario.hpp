#pragma once
// Scenario files (config/scenarios/*.yaml): one environment of the paper's evaluation,
// or any environment a user writes in the same format (app/sim/README.md, "Scenario files").
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "convoy/control/path.hpp"
#include "convoy/control/path_spec.hpp"
#include "convoy/world/radio_link.hpp"
#include "convoy/world/world.hpp"

namespace convoy::sim {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SpeedCap {
  int truck = 1;        // 1-based
  double max_speed = 0; // [m/s]
};

// A fault a scenario injects into one truck (1-based), from at_s (app/sim/README.md,
// "Scenario files", `faults`).
struct Fault {
  enum class Kind {
    kStall,             // truck stops stepping and publishing for for_s (a SIGSTOPped convoyd);
                        // its vehicle brakes once the world's command timeout runs out
    kOdometryJump,      // its odometry reads (dx, dy) off the truth from at_s on
    kSolverDivergence,  // its convoy solver reports divergence for for_s
    kBrake,             // its vehicle is told speed 0 for for_s whatever the truck commands (an
                        // emergency brake: the world brakes at decel_max), as leader_hold_s
  };
  Kind kind = Kind::kStall;
  int truck = 1;
  double at_s = 0.0;   // [s]
  double for_s = 0.0;  // [s] stall, solver_divergence, brake
  double dx = 0.0, dy = 0.0;  // [m] odometry_jump
  [[nodiscard]] bool active(double t) const { return t >= at_s && (kind == Kind::kOdometryJump || t < at_s + for_s); }
};
[[nodiscard]] const char* to_string(Fault::Kind k);

// What `convoy-sim faults` requires of a run (the scenario's `check:`). `convoy-sim run`
// reads it and does not apply it.
struct StopCheck {
  std::vector<int> trucks;   // 1-based: the trucks that must stop
  double from_s = 0.0;       // the stop is demanded from here [s]
  double by_s = 0.0;         // ...and every one stands (below kStoppedSpeed) by then [s]
  double decel = 0.0;        // [m/s^2] the deceleration the distance is measured against; 0: the vehicle's |accel_min|
  double allowance_m = 0.0;  // [m] stated allowance on top of v0^2 / (2 decel)
};
// A truck that must keep driving (degrade, don't stop): at least min_distance_m [m]
// between from_s and to_s [s].
struct DriveCheck {
  std::vector<int> trucks;
  double from_s = 0.0, to_s = 0.0;
  double min_distance_m = 0.0;
};
struct Check {
  double min_gap_m = 0.0;      // the smallest footprint gap must stay above this [m]
  double max_offset_m = -1.0;  // < 0: not checked; else every truck stays this close to the path [m]
  std::vector<StopCheck> stops;
  std::vector<DriveCheck> drives;
  bool rejoined = false;       // every truck ends in CONVOY or PLANNER (the convoy formed again)
};
inline constexpr double kStoppedSpeed = 0.05;  // [m/s] a truck below this stands

struct Scenario {
  std::string name;
  std::string file;
  std::string description;
  double duration_s = 60.0;
  int trucks = 3;
  double target_speed = 5.0;        // [m/s]
  // Optional (t [s], v [m/s]) points, linear in between, held before the first and after
  // the last: the convoy's target speed over time. Empty: target_speed throughout.
  std::vector<std::pair<double, double>> speed_profile;
  // Likewise, named for what it does: the first truck's target speed. Followers take theirs
  // from their lead's messages in either case (stack::Truck); the two keys together are
  // refused. target_speed_at() returns whichever is given.
  std::vector<std::pair<double, double>> leader_speed_profile;
  control::PathSpec path;
  bool path_known_to_followers = true;
  double start_gap = 6.0;           // along the path between consecutive trucks [m]
  double start_scatter = 0.0;       // random offset of the start positions [m]
  double start_s = 0.0;             // the first truck's arc length on the path [m]
  double leader_hold_s = 0.0;       // the first truck is held still until then [s]
  std::vector<SpeedCap> speed_caps;
  std::vector<world::Segment> walls;
  std::vector<world::Circle> columns;
  std::vector<world::GroundZone> ground;
  world::LinkParams link;
  // link.timeout_s: the neighbour timeout every simulated truck runs, overriding the truck
  // file's runtime.neighbour_timeout_s for this scenario. Empty: the truck file's.
  std::optional<double> neighbour_timeout_s;
  std::vector<Fault> faults;
  std::optional<Check> check;
  // Run each truck's simulated LiDAR and perception in the loop (masks, grid, the check of
  // the neighbours' claims, whose verdicts reach the trucks). Off by default: ray casting
  // costs a few ms of CPU per truck and revolution.
  bool lidar = false;
};

// The first truck's target speed at time t (the profile if there is one, else target_speed).
[[nodiscard]] double target_speed_at(const Scenario& s, double t);

// Reads and validates a scenario. Errors name the file, the line, the key and the
// allowed values.
[[nodiscard]] Scenario load_scenario(const std::string& file);
[[nodiscard]] Scenario parse_scenario(const std::string& text, const std::string& source);

}  // namespace convoy::sim
