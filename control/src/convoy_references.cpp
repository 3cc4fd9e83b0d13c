#include "convoy/control/convoy_references.hpp"

#include <algorithm>

namespace convoy::control {

double desired_gap(const ConvoyGains& g, double v_target, double v_rear, double v_front) {
  // K is the minimum safe gap, so a rear truck slower than its front one does not pull
  // the reference closer than K.
  return std::max(g.k_min_gap, g.lambda1 * v_target + g.lambda2 * (v_rear - v_front) + g.k_min_gap);
}

double convoy_weight(const ConvoyGains& g, double dist, double d_ref) {
  const double d = std::max(dist, g.dist_floor);
  const double w = (d >= d_ref) ? 1.0 + g.w_far * (d - d_ref) / d
                                : 1.0 + g.w_near * (d_ref - d) / d;
  return std::min(w, g.w_max);
}

}  // namespace convoy::control
