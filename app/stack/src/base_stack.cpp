#include "convoy/stack/base_stack.hpp"

#include <cmath>

namespace convoy::stack {

BaseStack::BaseStack(const control::BaseParams& p, const StackParams& sp, const control::Path* path)
    : ctl_(p), sp_(sp), path_(std::make_unique<control::Path>()), own_path_(path == nullptr) {
  if (path) *path_ = *path;
}

StackOutputs BaseStack::step(const StackInputs& in, double t) {
  StackOutputs out;
  const control::State ego(in.ego.px, in.ego.py, in.ego.yaw, in.ego.v);
  std::optional<control::State> lead;
  if (in.lead) {
    const double age = t - in.lead->t_sample;
    if (age >= -1e-6 && age <= sp_.neighbour_timeout_s) lead = control::State(in.lead->px, in.lead->py, in.lead->yaw, in.lead->v);
  }
  if (own_path_) {
    auto crumb = [&](const control::Vec2& p) {
      if (path_->size() > 0 && (p - path_->vertex(path_->size() - 1)).norm() < sp_.breadcrumb_spacing_m) return;
      (void)path_->append(p);
    };
    if (path_->size() == 0 && control::all_finite(ego)) crumb(ego.head<2>());
    if (in.lead && in.lead->t_sample > last_crumb_t_ && std::isfinite(in.lead->px) && std::isfinite(in.lead->py)) {
      crumb({in.lead->px, in.lead->py});
      last_crumb_t_ = in.lead->t_sample;
    }
  }
  const bool follower = own_path_ || in.lead.has_value();
  out.mode = (follower && !lead) ? Mode::kLeadLost : Mode::kConvoy;
  const double v_t = out.mode == Mode::kLeadLost ? 0.0 : in.target_speed;
  const control::BaseCommand c = ctl_.step(*path_, ego, follower ? lead : std::nullopt, v_t);
  out.status = c.valid ? control::SolveStatus::kConverged : control::SolveStatus::kInvalidInput;
  out.lead_used = lead.has_value();
  if (!c.valid) {
    out.mode = Mode::kFallback;
    out.cmd = {0.0, 0.0};
    return out;
  }
  out.ego_s = c.ego_s;
  out.cmd = {c.speed, c.steer};
  return out;
}

}  // namespace convoy::stack
