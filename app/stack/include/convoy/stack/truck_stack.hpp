#pragma once
// The controller side of a truck: path, references and iLQR for one control period.
// stack::Truck (truck.hpp) wraps it with the truck's policy (mode machine, v_t, lost
// neighbours, limits); hosts call the Truck, not this.
//
//   step(inputs, t) -> outputs
//
// It never reads a clock, a socket or a file. Fixed allocation: construct at init, then
// step() allocates nothing.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include "convoy/control/convoy_controller.hpp"
#include "convoy/control/local_planner.hpp"
#include "convoy/control/path_follower.hpp"
#include "convoy/control/path.hpp"
#include "convoy/hal/types.hpp"
#include "convoy/stack/breadcrumbs.hpp"
#include "convoy/stack/neighbour_state.hpp"

namespace convoy::stack {

struct StackInputs {
  hal::Odometry ego{};
  // Fresh neighbours only (Truck decides freshness); absent when lost or not there.
  std::optional<NeighbourState> lead;     // truck i-1
  std::optional<NeighbourState> follow;   // truck i+1
  bool lead_expected = false;             // this truck has a truck i-1 (not the first)
  double target_speed = 0.0;              // v_t [m/s], from the mission (leader command)
  // A follower whose lead is lost: false, it stops on its path (v_t 0); true, it drives on
  // along its path at target_speed, which the truck keeps within the gap it can see
  // (Truck: degrade, don't stop), and Algorithm 1 checks only up to the free road's end.
  bool drive_on_without_lead = false;
  // The obstacle grid perception built last (control::OccupancyView; its counts must live
  // until step() returns). Invalid (the default): no obstacle information, the planner
  // stays off.
  control::OccupancyView grid{};
};

// Algorithm 1's part of one period.
struct PlannerOutputs {
  bool checked = false;         // a valid grid was there and the convoy trajectory was checked
  bool convoy_blocked = false;  // ...and it touched an occupied cell (footprint + margin)
  bool active = false;          // the planner drove this period (PlannerSwitch)
  bool creeping = false;         // standing and stuck: a path free with the body alone (0.02 m), crept along at 0.5 m/s
  bool path_found = false;      // a path free for the stopping distance was chosen; active
                                // without one: braking at the limit along the longest free start
  int path = -1;                // its index in the path set
  int free_paths = 0;           // free over their whole length
  double free_length = 0.0;     // the chosen path's free start [m]
  double target_heading = 0.0;  // theta_T in the truck frame [rad]
  double speed = 0.0;           // v_T [m/s]
  control::SolveStatus status = control::SolveStatus::kInvalidInput;  // of the path follower
};

enum class Mode : std::uint8_t {
  kConvoy,    // normal: convoy iLQR on the path
  kLeadLost,  // a follower without a fresh lead report: controlled stop on its path
  kFallback,  // invalid input or solver failure this period: braking, steering held
};
[[nodiscard]] const char* to_string(Mode m);

struct StackParams {
  control::ControllerParams controller{};
  double breadcrumb_spacing_m = 0.5;  // followers' path resolution [m]
  // Look-ahead into the plan for the setpoints, compensating the actuators' lag [s].
  double speed_lead_s = 0.12;
  double steer_lead_s = 0.04;
  // A neighbour's report older than this is stale [s]: five control periods, four
  // messages lost in a row at the link's 50 Hz (or a latency that long). A fresh report
  // is brought to now holding its speed and steering, and the controller's horizon holds
  // them too (the paper's prediction). A stale one is not trusted that far: its steering
  // is dropped (held over a long age it draws a circle the truck is not driving, and at
  // 90 % loss that fed a lateral oscillation back and forth between the trucks until they
  // left the road), and a lead is taken to have braked at the deceleration limit since
  // its report went stale, the worst a follower must be ready for. Up to this age
  // nothing changes, so a link that delivers (the paper's environments) runs as before.
  double stale_after_s = 0.1;
  // v_t and the speed setpoint are capped at controller.vehicle.speed_max.
};

struct StackOutputs {
  hal::ActuatorCommand cmd{};
  Mode mode = Mode::kConvoy;
  control::SolveStatus status = control::SolveStatus::kInvalidInput;
  int iterations = 0;
  double ego_s = 0.0;          // arc length on this truck's path [m]
  double d_ref_lead = 0.0;     // [m], 0 without a lead
  double accel = 0.0;          // commanded acceleration this period [m/s^2]
  bool lead_used = false;
  bool follow_used = false;
  PlannerOutputs planner{};
  // A follower told to drive on without its lead, with a grid: how far its rear axle can
  // go along its path before its footprint, grown by the planner's margin, touches an
  // occupied cell: the LiDAR's range to the truck ahead (no longer masked once lost) or
  // whatever is nearer, as far as the grid reaches. NaN otherwise.
  double free_road_m = control::kNaN;
  double path_left_m = control::kNaN;  // [m] its path's end ahead of its arc length
};

// The path set's parameters for this truck: the planner's, with the vehicle's wheelbase
// and arcs no tighter than its steering allows.
[[nodiscard]] control::LocalPlannerParams path_set_params(const control::ControllerParams& c);

// The free start [m] a local path needs at speed v [m/s]: the stopping distance at the
// deceleration limit, the way driven over the actuators' lag lag_s [s], and buffer_m [m].
[[nodiscard]] double min_free_length(double v, const control::VehicleParams& veh, double lag_s, double buffer_m);
// The fastest speed setpoint [m/s] that still stands within free_m [m] of free path at the
// deceleration limit, driving on at v over the lag and keeping buffer_m short; 0 when
// there is no room.
[[nodiscard]] double speed_to_stand_within(double free_m, double v, const control::VehicleParams& veh, double lag_s,
                                           double buffer_m);

// The grid as Algorithm 1 checks it for a truck behind `lead` (its predicted state now):
// the ground the lead has driven over in the last 0.3 s (a LiDAR revolution, the grid's
// latency behind it, and slack) is no obstacle. Its own returns that its mask misses (a
// prediction a few centimetres off at 5 m/s, a scan 0.1 s long) would otherwise block the
// follower's trajectory now and then on an empty road. Cleared: its present footprint and
// that much of its way back, grown by the planner's margin. No lead: the grid as it is.
[[nodiscard]] control::OccupancyView grid_without_lead(const control::OccupancyView& grid,
                                                       const std::optional<control::State>& lead,
                                                       const control::LocalPlannerParams& lp, double speed_max);

// How many of a follower's trajectory states (from now on) Algorithm 1 checks against
// the grid: those up to the first whose rear axle is level with or beyond the lead's (its
// predicted state now, along its heading). The grid is a picture of now, and the convoy
// trajectory ends a horizon (0.8 s) ahead: truck i-2, not masked (only the neighbours
// are), its returns smeared back over a scan, stood in the grid where the follower would
// be a horizon on, and Algorithm 1 took over on an empty road. Whatever lies beyond the
// lead, the lead reaches first and sees nearer, unless the truck would need that road to
// stand (plan_around checks states_within() the stopping distance too). No lead: all.
[[nodiscard]] std::size_t states_short_of_lead(std::span<const control::State> states,
                                               const std::optional<control::State>& lead);
// `grid` with the lead's way ahead over horizon_s cleared too: three boxes along its
// prediction (speed and steering held), from its front on, as wide as a truck and twice
// the margin (truck i-2 drives up to about a margin off the lead's predicted line: with
// one margin, at 8 m/s with the LiDAR on the loop, truck 3 entered PLANNER 50 times a
// minute, e_m1 0.20 m; now 4 and 0.039 m). Algorithm 1's check of the road a truck needs
// to stand, past its lead: whatever stands on the lead's way (truck i-2) the lead meets
// first; beside it (a crate the lead steers round) stays.
[[nodiscard]] control::OccupancyView clear_lead_way_ahead(const control::OccupancyView& grid,
                                                          const control::NeighbourState& lead, double horizon_s,
                                                          const control::LocalPlannerParams& lp, double speed_max);
// How many states from the first lie within reach_m [m] along the trajectory (at least
// the first). Algorithm 1 checks at least those a truck behind a lead needs to stand.
[[nodiscard]] std::size_t states_within(std::span<const control::State> states, double reach_m);

// The free road ahead [m] (StackOutputs::free_road_m): `path` sampled every step_m from
// arc length s0, the footprint of lp (length, width, wheelbase, margin) at each sample
// checked against `grid` as trajectory_blocked() does; the distance to the first that
// touches, or to the grid's reach (its inscribed circle) or the path's end. NaN without
// a usable grid, path or s0.
[[nodiscard]] double free_road_ahead(const control::OccupancyView& grid, const control::Path& path, double s0,
                                     const control::LocalPlannerParams& lp, double step_m = 0.1);

template <int N>
class TruckStack {
 public:
  // `path`: a predefined path (the leader's mission path, or a path every truck knows).
  // Without one the truck builds its path from the lead truck's reported positions.
  TruckStack(const StackParams& p, const control::Path* path);

  StackOutputs step(const StackInputs& in, double t);
  // Drives `p` from now on (the station sent a new mission). No allocation.
  void replace_path(const control::Path& p) {
    path_.replace(p);
    ego_s_ = control::kNaN;  // project afresh
  }

  // For fault injection only: control::ConvoyController::inject_divergence.
  void inject_solver_divergence(int solves) { controller_.inject_divergence(solves); }

  [[nodiscard]] const control::Path& path() const { return path_.path(); }
  [[nodiscard]] const control::ConvoyController<N>& controller() const { return controller_; }
  [[nodiscard]] const control::LocalPathSet& paths() const { return paths_; }
  [[nodiscard]] const control::PathFollower<N>& follower() const { return follower_; }
  // The latest plan: the path follower's while the planner drives, else the convoy's.
  [[nodiscard]] const std::array<control::State, N + 1>& plan() const {
    return switch_.planner_active() ? follower_.solver().states() : controller_.solver().states();
  }

 private:
  std::optional<control::NeighbourState> predicted(const std::optional<NeighbourState>& r, double t, bool is_lead) const;
  // Algorithm 1 after a convoy solve that gave a trajectory: the check, and while blocked,
  // the planner's command into out.cmd. False when the convoy controller's command stands.
  bool plan_around(const StackInputs& in, const control::ConvoyInputs& ci, StackOutputs& out);
  [[nodiscard]] double target_heading(const control::State& ego, double lookahead_m) const;
  // The setpoints from a solved trajectory: the speed speed_lead_s ahead, the steering
  // steer_lead_s ahead (the actuators' lag); or, from an unusable solve, its first control.
  [[nodiscard]] hal::ActuatorCommand setpoints(const typename control::ConvoyController<N>::Solver& solver,
                                               bool from_solver, const control::Control& u, double v_now) const;
  // Back to the convoy controller: the switch, the stickiness, the creep and the
  // follower's warm start all start afresh next time.
  void leave_planner();

  StackParams params_;
  int speed_step_, steer_step_;  // speed_lead_s and steer_lead_s in steps of the horizon
  ConvoyPath path_;
  control::ConvoyController<N> controller_;
  control::LocalPathSet paths_;
  control::PathFollower<N> follower_;
  control::PlannerSwitch switch_;  // its planner_active(): the planner drives
  std::array<control::State, control::kMaxLocalPathSamples> world_path_{};
  double last_steer_ = 0.0;  // the last command's steering [rad]
  bool was_creeping_ = false;
  control::Vec2 previous_end_{control::kNaN, control::kNaN};  // world end of last period's path
  double ego_s_ = control::kNaN;
};

}  // namespace convoy::stack
