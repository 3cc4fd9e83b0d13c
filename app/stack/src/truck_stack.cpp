#include "convoy/stack/truck_stack.hpp"

#include <algorithm>
#include <cmath>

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

template <int N>
TruckStack<N>::TruckStack(const StackParams& p, const control::Path* path)
    : params_(p), path_(path, p.breadcrumb_spacing_m), controller_(p.controller) {}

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

  const bool is_follower = path_.breadcrumbs() || in.lead_expected;
  out.mode = Mode::kConvoy;
  if (is_follower && !ci.lead) {
    out.mode = Mode::kLeadLost;  // stop on the path where we are
    ci.target_speed = 0.0;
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

  const double dt = params_.controller.dt;
  const double v_now = std::isfinite(ego(control::kV)) ? std::max(0.0, ego(control::kV)) : 0.0;
  if (co.u_from_solver) {
    const auto& X = controller_.solver().states();
    const auto& U = controller_.solver().controls();
    const int ks = std::clamp(static_cast<int>(std::lround(params_.speed_lead_s / dt)), 1, N);
    const int kd = std::clamp(static_cast<int>(std::lround(params_.steer_lead_s / dt)), 0, N - 1);
    out.cmd.speed = std::clamp(X[ks](control::kV), 0.0, params_.controller.vehicle.speed_max);
    out.cmd.steer = U[kd](control::kSteer);
  } else {
    out.mode = Mode::kFallback;
    out.cmd.speed = std::max(0.0, v_now + co.u(control::kAccel) * params_.speed_lead_s);
    out.cmd.steer = co.u(control::kSteer);
  }
  if (!std::isfinite(out.cmd.speed) || !std::isfinite(out.cmd.steer)) out.cmd = {0.0, 0.0};
  return out;
}

template class TruckStack<20>;
template class TruckStack<40>;
template class TruckStack<80>;

}  // namespace convoy::stack
