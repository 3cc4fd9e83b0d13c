#include "convoy/control/base_controller.hpp"

#include <algorithm>
#include <cmath>

namespace convoy::control {

BaseCommand BaseController::step(const Path& path, const State& ego, const std::optional<State>& lead,
                                 double target_speed) {
  BaseCommand out;
  if (!all_finite(ego) || !std::isfinite(target_speed) || (lead && !all_finite(*lead)) || !path.usable()) {
    return out;
  }
  const PathProjection pe = path.project(ego.head<2>(), ego_s_, p_.projection_window);
  if (!pe.valid) return out;
  ego_s_ = pe.s;
  out.ego_s = pe.s;
  const double v = std::max(0.0, ego(kV));

  // Speed.
  double v_cmd = target_speed;
  if (lead) {
    const double hint = std::isfinite(lead_s_) ? lead_s_ : pe.s + p_.min_gap;
    const PathProjection pl = path.project(lead->head<2>(), hint, p_.projection_window);
    lead_s_ = pl.valid ? pl.s : lead_s_;
    const double gap = pl.valid ? pl.s - pe.s : (lead->head<2>() - ego.head<2>()).norm();
    out.gap = gap;
    const double d_des = p_.min_gap + p_.headway * v;
    v_cmd = (*lead)(kV) + p_.k_gap * (gap - d_des) + p_.k_rate * ((*lead)(kV) - v);
  }
  out.speed = std::clamp(v_cmd, 0.0, p_.max_speed);

  // Pure pursuit toward the path point a look-ahead distance ahead.
  const double ld = p_.lookahead_min + p_.lookahead_gain * v;
  const Vec2 goal = path.point_at(pe.s + ld);
  const Vec2 d = goal - ego.head<2>();
  const double alpha = wrap_angle(std::atan2(d.y(), d.x()) - ego(kYaw));
  const double dist = std::max(d.norm(), 1e-3);
  out.steer = std::clamp(std::atan(2.0 * p_.wheelbase * std::sin(alpha) / dist), -p_.steer_max, p_.steer_max);
  out.valid = true;
  return out;
}

}  // namespace convoy::control
