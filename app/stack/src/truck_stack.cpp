#include "convoy/stack/truck_stack.hpp"

#include <algorithm>
#include <cmath>

#include "convoy/stack/lead_stretch.hpp"

namespace convoy::stack {

using control::Control;
using control::State;
using control::Vec2;

const char* to_string(Mode m) {
  switch (m) {
    case Mode::kConvoy: return "convoy";
    case Mode::kLeadLost: return "lead_lost";
    case Mode::kFallback: return "fallback";
  }
  return "unknown";
}

control::LocalPlannerParams path_set_params(const control::ControllerParams& c) {
  control::LocalPlannerParams lp = c.planner.paths;
  lp.wheelbase_m = c.vehicle.wheelbase_m;
  lp.steer_max = std::min(lp.steer_max, c.vehicle.steer_max);
  return lp;
}

namespace {

// How far back the lead's way counts as driven over, clear of obstacles [s]: a LiDAR
// revolution, the grid's latency behind it, and slack.
constexpr double kLeadSweptS = 0.3;

// Stuck in front of an obstacle (standing, no path free with the margin): the margin it
// looks again with [m], and the speed it creeps at, below which it counts as standing [m/s].
constexpr double kCreepMarginM = 0.02;
constexpr double kCreepSpeed = 0.5;  // entered below it, and kept while it finds a path

// Rear axle to the body's front [m]: the footprint is centred wheelbase / 2 ahead of it.
double rear_axle_to_front(const control::LocalPlannerParams& lp) { return 0.5 * lp.wheelbase_m + 0.5 * lp.length_m; }

}  // namespace

double min_free_length(double v, const control::VehicleParams& veh, double lag_s, double buffer_m) {
  return v * v / (2.0 * -veh.accel_min) + v * lag_s + buffer_m;
}

double speed_to_stand_within(double free_m, double v, const control::VehicleParams& veh, double lag_s,
                             double buffer_m) {
  const double room = free_m - buffer_m - v * lag_s;
  return std::sqrt(2.0 * -veh.accel_min * std::max(0.0, room));
}

control::OccupancyView grid_without_lead(const control::OccupancyView& grid, const std::optional<control::State>& lead,
                                         const control::LocalPlannerParams& lp, double speed_max) {
  control::OccupancyView g = grid;
  g.n_cleared = 0;
  if (!lead) return g;
  const State& l = *lead;
  const double v = std::isfinite(l(control::kV)) ? std::clamp(l(control::kV), 0.0, speed_max) : 0.0;
  const double front = rear_axle_to_front(lp);
  const double back = front - lp.length_m - v * kLeadSweptS;
  const double mid = 0.5 * (front + back);
  const double c = std::cos(l(control::kYaw)), sn = std::sin(l(control::kYaw));
  g.cleared[0] = {l(control::kPx) + mid * c, l(control::kPy) + mid * sn, l(control::kYaw),
                  0.5 * (front - back) + lp.margin_m, 0.5 * lp.width_m + lp.margin_m};
  g.n_cleared = 1;
  return g;
}

control::OccupancyView clear_lead_way_ahead(const control::OccupancyView& grid, const control::NeighbourState& lead,
                                            double horizon_s, const control::LocalPlannerParams& lp, double speed_max) {
  control::OccupancyView g = grid;
  State x = lead.x;
  if (!control::all_finite(x) || !std::isfinite(lead.steer) || !(horizon_s > 0.0)) return g;
  x(control::kV) = std::clamp(x(control::kV), 0.0, speed_max);
  constexpr int kPieces = 3;
  const double dt = horizon_s / kPieces;
  for (int k = 0; k < kPieces && g.n_cleared < control::kMaxClearedAreas; ++k) {
    const State next =
        control::BicycleKinematics<double>::step(x, Control(0.0, lead.steer), dt, lp.wheelbase_m);
    const Vec2 a = x.head<2>(), b = next.head<2>();
    const double len = (b - a).norm();
    if (!(len > 1e-3)) break;  // standing: nothing ahead is its way
    const Vec2 mid = 0.5 * (a + b);
    // Rear axles a to b, the body's front beyond b: from a's front to b's front.
    const double front = rear_axle_to_front(lp);
    const double dir = std::atan2(b.y() - a.y(), b.x() - a.x());
    g.cleared[static_cast<std::size_t>(g.n_cleared)] = {mid.x() + front * std::cos(dir), mid.y() + front * std::sin(dir), dir,
                                                         0.5 * len + lp.margin_m, 0.5 * lp.width_m + 2.0 * lp.margin_m};
    ++g.n_cleared;
    x = next;
  }
  return g;
}

std::size_t states_within(std::span<const State> states, double reach_m) {
  if (states.empty()) return 0;
  std::size_t n = 1;
  double along = 0.0;
  while (n < states.size()) {
    along += (states[n].head<2>() - states[n - 1].head<2>()).norm();
    if (!(along <= reach_m)) break;
    ++n;
  }
  return n;
}

std::size_t states_short_of_lead(std::span<const State> states, const std::optional<State>& lead) {
  if (!lead || !control::all_finite(*lead)) return states.size();
  const State& l = *lead;
  const Vec2 heading(std::cos(l(control::kYaw)), std::sin(l(control::kYaw)));
  const Vec2 at = l.head<2>();
  std::size_t n = 0;
  while (n < states.size() && (states[n].head<2>() - at).dot(heading) < 0.0) ++n;
  return n;
}

double free_road_ahead(const control::OccupancyView& grid, const control::Path& path, double s0,
                       const control::LocalPlannerParams& lp, double step_m) {
  if (!control::view_valid(grid) || !path.usable() || !std::isfinite(s0) || !(step_m > 0.0)) return control::kNaN;
  const double reach = 0.5 * std::min(grid.cells_x, grid.cells_y) * grid.resolution;
  const double body = rear_axle_to_front(lp) + lp.margin_m;  // rear axle to the grown front
  const Vec2 centre(grid.px, grid.py);
  const double s_from = std::clamp(s0, path.s_begin(), path.s_end());
  const int steps = static_cast<int>(2.0 * reach / step_m) + 1;  // a path winding inside the grid ends here
  for (int k = 0; k <= steps; ++k) {
    const double ds = k * step_m;
    const double s = s_from + ds;
    if (s > path.s_end()) return path.s_end() - s_from;  // free to the path's end
    const Vec2 p = path.point_at(s);
    if ((p - centre).norm() + body > reach) return ds;  // free as far as the grid sees
    const State one[] = {State(p.x(), p.y(), path.heading_at(s), 0.0)};
    if (control::trajectory_blocked(grid, one, lp.length_m, lp.width_m, lp.wheelbase_m, lp.margin_m)) return ds;
  }
  return steps * step_m;
}

template <int N>
TruckStack<N>::TruckStack(const StackParams& p, const control::Path* path)
    : params_(p),
      speed_step_(std::clamp(static_cast<int>(std::lround(p.speed_lead_s / p.controller.dt)), 1, N)),
      steer_step_(std::clamp(static_cast<int>(std::lround(p.steer_lead_s / p.controller.dt)), 0, N - 1)),
      path_(path, p.breadcrumb_spacing_m),
      controller_(p.controller),
      paths_(path_set_params(p.controller)),
      follower_(p.controller.vehicle, p.controller.dt, p.controller.planner, p.controller.planner.r_path,
                p.controller.fallback_decel, p.controller.solver),
      switch_(p.controller.planner.paths.free_checks_to_leave) {}

// theta_T (paper section 4.4): the direction, in the truck frame, of the point
// lookahead_m [m] along the convoy controller's optimal trajectory; past its end, its end.
template <int N>
double TruckStack<N>::target_heading(const control::State& ego, double lookahead_m) const {
  const auto& X = controller_.solver().states();
  double along = 0.0;
  control::Vec2 point = X[N].template head<2>();
  for (int k = 1; k <= N; ++k) {
    along += (X[k].template head<2>() - X[k - 1].template head<2>()).norm();
    if (along >= lookahead_m) {
      point = X[k].template head<2>();
      break;
    }
  }
  const control::Vec2 d = point - ego.head<2>();
  if (!(d.norm() > 1e-3) || !std::isfinite(d.norm())) return 0.0;  // standing: straight on
  return control::wrap_angle(std::atan2(d.y(), d.x()) - ego(control::kYaw));
}

template <int N>
hal::ActuatorCommand TruckStack<N>::setpoints(const typename control::ConvoyController<N>::Solver& solver,
                                              bool from_solver, const control::Control& u, double v_now) const {
  if (!from_solver) return {std::max(0.0, v_now + u(control::kAccel) * params_.speed_lead_s), u(control::kSteer)};
  return {std::clamp(solver.states()[static_cast<std::size_t>(speed_step_)](control::kV), 0.0,
                     params_.controller.vehicle.speed_max),
          solver.controls()[static_cast<std::size_t>(steer_step_)](control::kSteer)};
}

template <int N>
void TruckStack<N>::leave_planner() {
  was_creeping_ = false;
  switch_ = control::PlannerSwitch(paths_.params().free_checks_to_leave);
  previous_end_ = control::Vec2(control::kNaN, control::kNaN);
  follower_.reset();
}

template <int N>
bool TruckStack<N>::plan_around(const StackInputs& in, const control::ConvoyInputs& ci, StackOutputs& out) {
  const auto& pp = params_.controller.planner;
  const auto& veh = params_.controller.vehicle;
  const auto& lp = paths_.params();
  PlannerOutputs& po = out.planner;
  const bool was_on = switch_.planner_active();
  if (!pp.enabled) {
    leave_planner();
    return false;
  }
  if (!control::view_valid(in.grid)) {
    if (!was_on) return false;  // nothing to plan on: the convoy controller drives
    // The grid went away in the middle of a manoeuvre round an obstacle (the LiDAR
    // stopped): the convoy trajectory was blocked, so brake at the limit, steering held,
    // until a grid shows the way free again.
    po.active = true;
    out.cmd = {0.0, std::isfinite(last_steer_) ? last_steer_ : 0.0};
    out.accel = veh.accel_min;
    return true;
  }
  const State ego(in.ego.px, in.ego.py, in.ego.yaw, in.ego.v);
  const auto& X = controller_.solver().states();
  po.checked = true;
  const std::optional<State> lead_now = ci.lead ? std::optional<State>(ci.lead->x) : std::nullopt;
  const control::OccupancyView grid = grid_without_lead(in.grid, lead_now, lp, veh.speed_max);
  // Driving on without a lead (degrade): up to the free road's end, where the truck ahead
  // is, whose gap the truck keeps by its speed (it does not go round it).
  std::optional<State> short_of = lead_now;
  if (!ci.lead && in.drive_on_without_lead && std::isfinite(out.free_road_m) && std::isfinite(ego_s_)) {
    const double s = ego_s_ + out.free_road_m;
    const Vec2 p = path_.path().point_at(s);
    short_of = State(p.x(), p.y(), path_.path().heading_at(s), 0.0);
  }
  const std::span<const State> all(X.data(), X.size());
  std::size_t n_checked = states_short_of_lead(all, short_of);
  // ...but never less than the truck needs to stand (a crate its lead went round comes
  // into the check as the truck could still stop for it, not once the lead is past it).
  // Driving on without a lead the truck's speed keeps it within the free road instead.
  // The way the lead will drive over the horizon, ahead of it, is its to see to: truck i-2
  // stands there at 8 m/s within the stopping distance, and goes before the lead does.
  control::OccupancyView check_grid = grid;
  if (ci.lead) {
    const double v = std::isfinite(ego(control::kV)) ? std::max(0.0, ego(control::kV)) : 0.0;
    const double stand =
        min_free_length(v, veh, params_.speed_lead_s, pp.stop_buffer_m) + rear_axle_to_front(lp) + lp.margin_m;
    n_checked = std::max(n_checked, states_within(all, stand));
    check_grid = clear_lead_way_ahead(grid, *ci.lead, N * params_.controller.dt, lp, veh.speed_max);
  }
  const std::span<const State> ahead(X.data(), n_checked);
  po.convoy_blocked =
      control::trajectory_blocked(check_grid, ahead, lp.length_m, lp.width_m, lp.wheelbase_m, lp.margin_m);
  po.active = switch_.update(po.convoy_blocked);
  if (!po.active) {
    if (was_on) leave_planner();
    return false;
  }
  if (!was_on) follower_.warm_start(controller_.solver().controls());

  const double v_t = ci.target_speed;
  po.target_heading = target_heading(ego, pp.lookahead_min_m + pp.lookahead_gain_s * std::max(0.0, v_t));
  const double v_now = std::isfinite(ego(control::kV)) ? std::max(0.0, ego(control::kV)) : 0.0;
  const double decel = -veh.accel_min;
  // A path whose free start is shorter than the stopping distance cannot be driven.
  const double min_free = min_free_length(v_now, veh, params_.speed_lead_s, pp.stop_buffer_m);
  control::PathChoice choice = paths_.select(grid, ego, po.target_heading, pp.clearance_weight, min_free,
                                             previous_end_, pp.previous_weight);
  // Standing with nothing free, as close to an obstacle as the margin (a crate it braked
  // in front of): every path is blocked at its start and the truck would wait for good.
  // After the CMU planner, which shrinks its footprint when stuck: look again with the
  // body alone (kCreepMarginM) and creep along a path that is free that way.
  po.creeping = false;
  if (!choice.found && (v_now < kCreepSpeed || was_creeping_)) {
    choice = paths_.select(grid, ego, po.target_heading, pp.clearance_weight, pp.stop_buffer_m, previous_end_,
                           pp.previous_weight, kCreepMarginM);
    po.creeping = choice.found;
  }
  was_creeping_ = po.creeping;
  previous_end_ = control::Vec2(control::kNaN, control::kNaN);
  po.free_paths = choice.free_paths;
  po.path_found = choice.found;
  po.free_length = choice.free_length_m;
  if (!choice.found) {
    // No path free for the stopping distance: brake at the limit (speed 0, which the motor
    // controller's speed loop brakes to), steering held.
    out.cmd.speed = 0.0;
    out.cmd.steer = std::isfinite(last_steer_) ? last_steer_ : 0.0;
    out.accel = veh.accel_min;
    follower_.reset();
    return true;
  }
  po.path = choice.index;
  // v_T = (1 + alpha) v_tc. d1, d2 straight-line distances to the predicted neighbours; a
  // missing lead counts as at d_ref (no pull), a missing follower as at 0 (no brake).
  const double d_ref = controller_.references().d_ref_lead > 0.0 ? controller_.references().d_ref_lead
                                                                 : params_.controller.gains.k_min_gap;
  const double d1 = ci.lead ? (ci.lead->x.template head<2>() - ego.head<2>()).norm() : d_ref;
  const double d2 = ci.follow ? (ci.follow->x.template head<2>() - ego.head<2>()).norm() : 0.0;
  po.speed = control::planner_speed(v_t, d1, d2, d_ref, pp.lambda3, pp.lambda4, veh.speed_max);
  // ...no faster than half the deceleration limit stops within the free start, and no
  // faster than the lateral acceleration limit allows on the path's tightest arc.
  po.speed = std::min(po.speed, std::sqrt(decel * std::max(0.0, choice.free_length_m - pp.stop_buffer_m)));
  const double kappa = std::max(std::abs(std::tan(paths_.first_steer(choice.index))),
                                std::abs(std::tan(paths_.second_steer(choice.index)))) / lp.wheelbase_m;
  if (kappa > 1e-9) po.speed = std::min(po.speed, std::sqrt(pp.lateral_accel_max / kappa));

  const std::size_t n = control::path_to_world(paths_.path(choice.index), ego, world_path_);
  if (n > 0) previous_end_ = world_path_[n - 1].head<2>();
  const control::FollowOutput fo = follower_.solve(
      ego, std::span<const State>(world_path_.data(), n), lp.sample_spacing_m, po.speed);
  po.status = fo.solve.status;
  out.cmd = setpoints(follower_.solver(), fo.u_from_solver, fo.u, v_now);
  // Whatever the follower asks: the truck must be able to stand within the free start at
  // the deceleration limit, with the actuators' lag driven at the present speed.
  out.cmd.speed = std::min(out.cmd.speed, speed_to_stand_within(choice.free_length_m, v_now, veh,
                                                                params_.speed_lead_s, pp.stop_buffer_m));
  if (po.creeping) out.cmd.speed = std::min(out.cmd.speed, kCreepSpeed);
  out.accel = std::isfinite(fo.u(control::kAccel)) ? fo.u(control::kAccel) : 0.0;
  return true;
}

template <int N>
std::optional<control::NeighbourState> TruckStack<N>::predicted(const std::optional<NeighbourState>& r, double t,
                                                               bool is_lead) const {
  if (!r) return std::nullopt;
  const double age = t - r->t_sample;
  control::NeighbourState n;
  n.x = State(r->px, r->py, r->yaw, r->v);
  n.steer = r->steer;
  if (!control::all_finite(n.x) || !std::isfinite(n.steer)) {
    return n;  // handed on: the controller reports invalid input and brakes
  }
  const double wheelbase = params_.controller.vehicle.wheelbase_m;
  if (!(age > params_.stale_after_s)) {
    // Bring the report to now: hold its speed and steering over its age.
    if (age > 1e-6) n.x = control::BicycleKinematics<double>::step(n.x, Control(0.0, n.steer), age, wheelbase);
    return n;
  }
  // A stale report (StackParams::stale_after_s): not held as it was. Its steering angle is
  // dropped, here and in the controller's horizon, so the prediction goes straight on
  // instead of round the circle that angle draws; and a lead is taken to have braked at
  // the deceleration limit from the moment its report went stale.
  n.steer = 0.0;
  // A follower goes straight on over its whole age; a lead until its report went stale.
  n.x = control::BicycleKinematics<double>::step(n.x, Control(0.0, 0.0), is_lead ? params_.stale_after_s : age,
                                                 wheelbase);
  if (is_lead) {
    const double decel = -params_.controller.vehicle.accel_min;
    const double rest = age - params_.stale_after_s;
    const double braking = std::min(rest, std::max(0.0, n.x(control::kV)) / decel);
    if (braking > 1e-6) n.x = control::BicycleKinematics<double>::step(n.x, Control(-decel, 0.0), braking, wheelbase);
    if (rest - braking > 1e-6) n.x(control::kV) = 0.0;  // it stands
    n.accel = -decel;  // ...and goes on braking over the controller's horizon
  }
  return n;
}

template <int N>
StackOutputs TruckStack<N>::step(const StackInputs& in, double t) {
  StackOutputs out;
  const State ego(in.ego.px, in.ego.py, in.ego.yaw, in.ego.v);

  control::ConvoyInputs ci;
  ci.ego = ego;
  ci.ego_s_hint = ego_s_;
  ci.target_speed = std::min(in.target_speed, params_.controller.vehicle.speed_max);
  ci.lead = predicted(in.lead, t, true);
  ci.follow = predicted(in.follow, t, false);

  path_.update(ego.head<2>(), in.lead);
  const control::Path& path = path_.path();
  // A follower on a known path takes its lead's stretch where the course meets itself
  // (lead_stretch.hpp).
  if (const double hint = lead_stretch_hint(path, path_.breadcrumbs(), ego.head<2>(), ego_s_, in.lead,
                                            params_.controller.gains.projection_window);
      std::isfinite(hint)) {
    ci.ego_s_hint = hint;
  }

  const bool is_follower = path_.breadcrumbs() || in.lead_expected;
  out.mode = Mode::kConvoy;
  if (is_follower && !ci.lead) {
    out.mode = Mode::kLeadLost;  // stop on the path where we are, or drive on as the truck says
    if (!in.drive_on_without_lead) ci.target_speed = 0.0;
  }
  if (path_.breadcrumbs() && !path.usable()) {
    // No path yet (lead not heard): hold still.
    out.mode = ci.lead ? Mode::kConvoy : Mode::kLeadLost;
    out.cmd = {0.0, 0.0};
    out.status = control::SolveStatus::kInvalidInput;
    return out;
  }

  const control::ControllerOutput co = controller_.solve(path, ci);
  out.status = co.solve.status;
  out.iterations = co.solve.iterations;
  out.lead_used = ci.lead.has_value();
  out.follow_used = ci.follow.has_value();
  out.d_ref_lead = controller_.references().d_ref_lead;
  out.accel = std::isfinite(co.u(control::kAccel)) ? co.u(control::kAccel) : 0.0;
  if (std::isfinite(co.ego_s)) {
    ego_s_ = co.ego_s;
    out.ego_s = co.ego_s;
  }

  if (std::isfinite(ego_s_)) out.path_left_m = path.s_end() - ego_s_;
  // Only a truck told to drive on without its lead keeps a gap to it (Truck reads it the
  // next period, plan_around this one); stopping, it is not needed.
  if (is_follower && !ci.lead && in.drive_on_without_lead) {
    out.free_road_m = free_road_ahead(in.grid, path, ego_s_, paths_.params());
  }

  const double v_now = std::isfinite(ego(control::kV)) ? std::max(0.0, ego(control::kV)) : 0.0;
  out.cmd = setpoints(controller_.solver(), co.u_from_solver, co.u, v_now);
  if (!co.u_from_solver) out.mode = Mode::kFallback;
  if (co.u_from_solver) {
    (void)plan_around(in, ci, out);
  } else {
    leave_planner();  // the fallback brakes; the check starts afresh next period
  }
  if (!std::isfinite(out.cmd.speed) || !std::isfinite(out.cmd.steer)) out.cmd = {0.0, 0.0};
  last_steer_ = out.cmd.steer;
  return out;
}

template class TruckStack<20>;
template class TruckStack<40>;
template class TruckStack<80>;

}  // namespace convoy::stack
