#include "convoy/stack/base_stack.hpp"

#include <algorithm>
#include <cmath>

#include "convoy/stack/lead_stretch.hpp"

namespace convoy::stack {

namespace {
// The truck's vehicle.speed_max caps the baseline as it caps the convoy controller.
control::BaseParams capped(control::BaseParams p, double speed_max) {
  p.max_speed = std::min(p.max_speed, speed_max);
  return p;
}
}  // namespace

BaseStack::BaseStack(const control::BaseParams& p, const StackParams& sp, const control::Path* path)
    : ctl_(capped(p, sp.controller.vehicle.speed_max)),
      sp_(sp),
      path_(path, sp.breadcrumb_spacing_m),
      paths_(path_set_params(sp.controller)),
      switch_(sp.controller.planner.paths.free_checks_to_leave) {}

void BaseStack::plan_around(const StackInputs& in, const control::State& ego, const std::optional<control::State>& lead,
                            const control::BaseCommand& c, StackOutputs& out) {
  using control::kPx;
  using control::kPy;
  using control::kYaw;
  const auto& pp = sp_.controller.planner;
  const auto& veh = sp_.controller.vehicle;
  const auto& lp = paths_.params();
  const auto& bp = ctl_.params();
  PlannerOutputs& po = out.planner;
  if (!pp.enabled || (!control::view_valid(in.grid) && !switch_.planner_active())) {
    switch_ = control::PlannerSwitch(lp.free_checks_to_leave);
    return;
  }
  if (!control::view_valid(in.grid)) {
    // The grid went away in the middle of a manoeuvre: brake at the limit, steering held.
    po.active = true;
    out.cmd = {0.0, last_steer_};
    return;
  }
  const double v_now = std::isfinite(ego(control::kV)) ? std::clamp(ego(control::kV), 0.0, veh.speed_max) : 0.0;
  const double lookahead = bp.lookahead_min + bp.lookahead_gain * v_now;
  // The pure-pursuit arc of this period's steering, rear axle states every sample spacing.
  const double reach = std::max(lookahead, min_free_length(v_now, veh, 0.0, 1.0));
  const double ds = lp.sample_spacing_m;
  const double kappa = std::tan(c.steer) / veh.wheelbase_m;
  const int n = static_cast<int>(std::min(static_cast<double>(arc_.size()), std::ceil(reach / ds) + 1.0));
  control::State x = ego;
  for (int k = 0; k < n; ++k) {
    arc_[static_cast<std::size_t>(k)] = x;
    x(kPx) += ds * std::cos(x(kYaw) + 0.5 * kappa * ds);
    x(kPy) += ds * std::sin(x(kYaw) + 0.5 * kappa * ds);
    x(kYaw) += kappa * ds;
  }
  const control::OccupancyView grid = grid_without_lead(in.grid, lead, lp, veh.speed_max);
  po.checked = true;
  po.convoy_blocked = control::trajectory_blocked(grid, std::span<const control::State>(arc_.data(), n), lp.length_m,
                                                  lp.width_m, lp.wheelbase_m, lp.margin_m);
  po.active = switch_.update(po.convoy_blocked);
  if (!po.active) return;

  // Toward its pure-pursuit point on its path.
  const control::Path& path = path_.path();
  double heading = 0.0;
  if (path.usable() && std::isfinite(c.ego_s)) {
    const control::Vec2 target = path.point_at(c.ego_s + lookahead);
    const control::Vec2 d = target - ego.head<2>();
    if (d.norm() > 1e-3) heading = control::wrap_angle(std::atan2(d.y(), d.x()) - ego(kYaw));
  }
  po.target_heading = heading;
  const double min_free = min_free_length(v_now, veh, sp_.speed_lead_s, pp.stop_buffer_m);
  const control::PathChoice choice = paths_.select(grid, ego, heading, pp.clearance_weight, min_free);
  po.free_paths = choice.free_paths;
  po.path_found = choice.found;
  po.free_length = choice.free_length_m;
  if (!choice.found) {
    out.cmd = {0.0, last_steer_};  // brake at the limit, steering held
    return;
  }
  po.path = choice.index;
  const std::size_t m = control::path_to_world(paths_.path(choice.index), ego, world_path_);
  // Pure pursuit onto the chosen path's point at the look-ahead distance (its end if shorter).
  const std::size_t k = std::min(m - 1, static_cast<std::size_t>(std::lround(lookahead / ds)));
  const control::Vec2 d = world_path_[k].head<2>() - ego.head<2>();
  const double alpha = std::atan2(d.y(), d.x()) - ego(kYaw);
  const double ld = std::max(d.norm(), 1e-3);
  out.cmd.steer = std::clamp(std::atan2(2.0 * veh.wheelbase_m * std::sin(alpha), ld), -veh.steer_max, veh.steer_max);
  out.cmd.speed = std::min(out.cmd.speed, speed_to_stand_within(choice.free_length_m, v_now, veh, sp_.speed_lead_s,
                                                                pp.stop_buffer_m));
  po.speed = out.cmd.speed;
}

StackOutputs BaseStack::step(const StackInputs& in, double /*t*/) {
  StackOutputs out;
  const control::State ego(in.ego.px, in.ego.py, in.ego.yaw, in.ego.v);
  std::optional<control::State> lead;
  if (in.lead) lead = control::State(in.lead->px, in.lead->py, in.lead->yaw, in.lead->v);
  path_.update(ego.head<2>(), in.lead);
  // As ours: a follower on a known path takes its lead's stretch where the course meets
  // itself (lead_stretch.hpp).
  if (const double hint = lead_stretch_hint(path_.path(), path_.breadcrumbs(), ego.head<2>(), ctl_.ego_s(), in.lead,
                                            ctl_.params().projection_window);
      std::isfinite(hint)) {
    ctl_.hint_ego_s(hint);
  }
  const bool follower = path_.breadcrumbs() || in.lead_expected;
  out.mode = (follower && !lead) ? Mode::kLeadLost : Mode::kConvoy;
  const double v_t = out.mode == Mode::kLeadLost ? 0.0 : in.target_speed;
  const control::BaseCommand c = ctl_.step(path_.path(), ego, follower ? lead : std::nullopt, v_t);
  out.status = c.valid ? control::SolveStatus::kConverged : control::SolveStatus::kInvalidInput;
  out.lead_used = lead.has_value();
  if (!c.valid) {
    out.mode = Mode::kFallback;
    out.cmd = {0.0, 0.0};
    return out;
  }
  out.ego_s = c.ego_s;
  out.cmd = {c.speed, c.steer};
  plan_around(in, ego, lead, c, out);
  if (!std::isfinite(out.cmd.speed) || !std::isfinite(out.cmd.steer)) out.cmd = {0.0, 0.0};
  last_steer_ = out.cmd.steer;
  return out;
}

}  // namespace convoy::stack
