#pragma once
// The deterministic lock-step simulator: L trucks (stack::Truck, the same object convoyd
// runs) against the simulated world and radio link, in simulated time. Same scenario, options and seed give the same run, bit for bit; only
// the measured solve times (wall clock) differ between runs.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "convoy/control/base_controller.hpp"
#include "convoy/control/convoy_controller.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/sim/truck_host.hpp"
#include "convoy/stack/truck.hpp"

namespace convoy::sim {

enum class ControllerKind { kConvoy, kBase };
[[nodiscard]] const char* to_string(ControllerKind k);

struct RunOptions {
  ControllerKind controller = ControllerKind::kConvoy;
  int trucks = 0;              // 0: the scenario's
  std::uint64_t seed = 1;
  double speed = -1.0;         // < 0: the scenario's target speed
  bool record = false;         // keep per-truck time series (for --out)
  int record_inputs_of = 0;    // > 0: keep every HostSample this truck (1-based) was given
};

struct Sample {  // one truck at one control tick (ground truth and command)
  double t, px, py, yaw, v, steer, cmd_speed, cmd_steer, gap_lead, em1, em2;
  int mode;
};

struct RunResult {
  std::string scenario;
  std::string controller;
  int trucks = 0;
  std::uint64_t seed = 0;
  double target_speed = 0.0;
  double sim_seconds = 0.0;
  double em1_mean = 0.0;        // [m], paper's e_m1 averaged over time and trucks 2..L
  double em2_mean = 0.0;        // [m], paper's e_m2 averaged over time and trucks 2..L
  double desired_gap = 0.0;     // d_desired of e_m2 [m]
  double min_gap_m = 0.0;       // smallest footprint distance between consecutive trucks
  int collisions = 0;
  std::vector<std::string> collision_log;
  double settle_time_s = -1.0;  // < 0: never settled
  double mean_speed = 0.0;      // [m/s], all trucks, whole run
  // String stability over the run's second half (the start-up left behind), at the
  // leader's excitation: the frequency excitation_hz where the leader's commanded speed
  // has its largest component (amplitude excitation_amplitude), and each signal's
  // amplitude at that frequency (a lock-in; noise at other frequencies does not count):
  //   speed_gains[i-1]  = |v_(i+1)| / |v_i|                                 i = 1..L-1
  //   string_gains[i-2] = |gap error of truck i+1| / |gap error of truck i|, i = 2..L-1
  // (a gap error: the distance to the truck ahead minus the desired gap K + lambda1 v_t at
  // the target speed v_t that truck was given that period), and their largest. Defined
  // only when the leader was excited (excitation_amplitude >= kExcitationAmplitude, by
  // any varying profile, a step as much as a sinusoid); else empty, and these NaN. A pair
  // whose front truck has no component there has a NaN gain, left out of the maxima.
  std::vector<double> speed_gains, string_gains;
  double speed_gain_max = std::numeric_limits<double>::quiet_NaN();
  double string_gain_max = std::numeric_limits<double>::quiet_NaN();
  double excitation_hz = std::numeric_limits<double>::quiet_NaN();
  double excitation_amplitude = std::numeric_limits<double>::quiet_NaN();  // [m/s]
  // |leader's speed| / excitation_amplitude: the share of the excitation the leader
  // follows (NaN without excitation).
  double leader_amplitude_ratio = std::numeric_limits<double>::quiet_NaN();
  double solve_us_p50 = 0.0;    // per truck and period, wall clock
  double solve_us_p99 = 0.0;
  int fallbacks = 0;            // periods a truck commanded its fallback
  // Algorithm 1: seconds in mode PLANNER summed over the trucks, the times a truck entered
  // it, and the periods the planner found no free path and stopped.
  double planner_s = 0.0;
  int planner_switches = 0;
  int planner_stops = 0;
  double iterations_mean = 0.0; // solver iterations per truck and period
  double wall_seconds = 0.0;
  // Commands that were not finite, over every truck and period: the trucks' own count of
  // non-finite commands they turned into a stop (stack::TruckCounters), plus any that
  // reached the simulator (none should).
  std::uint64_t nonfinite_commands = 0;
  world::LinkCounters link;  // copies sent and lost on the radio link
  std::vector<std::vector<Sample>> series;  // [truck][tick], with RunOptions::record
  std::vector<HostSample> inputs;           // with RunOptions::record_inputs_of
  std::vector<hal::ActuatorCommand> commands;  // that truck's command per period, likewise
  std::vector<stack::RunMode> final_modes;  // per truck
  // Scenarios with `lidar: true`: what the trucks' simulated LiDARs and perception did.
  struct Perception {
    std::uint64_t scans = 0;            // revolutions processed, all trucks
    std::uint64_t points = 0;           // returns in them
    std::uint64_t points_masked = 0;    // removed on the neighbours' footprints and shadows
    std::uint64_t agreements = 0;       // neighbour checks that saw the neighbour where it said
    std::uint64_t disagreements = 0;    // ...that saw nothing there with a clear view
    std::uint64_t untrusted_events = 0; // a truck began to distrust a neighbour
  } perception;
};

// The leader's commanded speed must have a component of at least this amplitude [m/s] in
// the window for the string gains to be defined (a constant speed gives ratios of noise).
inline constexpr double kExcitationAmplitude = 0.05;
// The highest excitation frequency looked for [Hz] (the 0.1-0.5 Hz, with room);
// the lowest is one period in the run's second half.
inline constexpr double kMaxExcitationHz = 2.0;

struct SimParams {
  control::ControllerParams controller;
  control::BaseParams base;
  stack::TruckParams truck;  // the truck policy (index and convoy size set per truck)
  double settle_band_m = 0.5;  // settled: every |gap - d_desired| below this, for good
  // The motor controller's own command timeout (truck file's vesc.command_timeout_ms):
  // a truck whose commands stop this long brakes, as the VESC does.
  double vehicle_command_timeout_s = 0.1;
};

// Where the L trucks of a scenario start (ground truth), the same for the simulator and
// for each convoyd process with the mock HAL. Deterministic in the seed.
[[nodiscard]] std::vector<world::TruckTruth> start_poses(const Scenario& sc, const control::Path& mission,
                                                             int trucks, std::uint64_t seed);

// The simulated VLP-16's dropout in both simulated hosts (the lock-step simulator, and
// convoyd with the mock HAL): the share of returns lost (dark or specular surfaces,
// sunlight). Range noise is the ray caster's default (1.5 cm).
inline constexpr double kLidarDropout = 0.01;

[[nodiscard]] RunResult run(const Scenario& scenario, const SimParams& params, const RunOptions& options);

}  // namespace convoy::sim
