#include "convoy/control/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace convoy::control {


double wrap_angle(double a) {
  if (a > -std::numbers::pi && a <= std::numbers::pi) return a;  // the common case, cheap
  if (!std::isfinite(a)) return a;
  a = std::remainder(a, 2.0 * std::numbers::pi);  // in [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

void Path::clear() { reset(0.0); }

void Path::reset(double s0) {
  size_ = 0;
  s0_ = std::isfinite(s0) ? s0 : 0.0;
}

AppendResult Path::append(const Vec2& p) {
  if (!p.allFinite()) return AppendResult::kRejectedNonFinite;
  AppendResult result = AppendResult::kAppended;
  if (size_ == 0) {
    x_[0] = p.x();
    y_[0] = p.y();
    s_[0] = s0_;
    size_ = 1;
    return result;
  }
  const double ds = std::hypot(p.x() - x_[size_ - 1], p.y() - y_[size_ - 1]);
  if (!(ds >= kMinSpacing)) return AppendResult::kRejectedTooClose;
  if (size_ == kCapacity) {
    // Drop the oldest quarter in one bounded move rather than one point per append.
    constexpr std::size_t kDrop = kCapacity / 4;
    std::move(x_.begin() + kDrop, x_.end(), x_.begin());
    std::move(y_.begin() + kDrop, y_.end(), y_.begin());
    std::move(s_.begin() + kDrop, s_.end(), s_.begin());
    std::move(h_.begin() + kDrop, h_.end(), h_.begin());
    size_ -= kDrop;
    result = AppendResult::kAppendedDroppedOldest;
  }
  x_[size_] = p.x();
  y_[size_] = p.y();
  s_[size_] = s_[size_ - 1] + ds;
  h_[size_ - 1] = std::atan2(y_[size_] - y_[size_ - 1], x_[size_] - x_[size_ - 1]);
  ++size_;
  return result;
}

std::size_t Path::segment_index(double s) const {
  // Last vertex with s_i <= s, limited to valid segment indices [0, size-2].
  const auto it = std::upper_bound(s_.begin(), s_.begin() + static_cast<std::ptrdiff_t>(size_), s);
  std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - s_.begin()) - 1));
  return std::min(i, size_ - 2);
}

double Path::segment_heading(std::size_t i) const { return h_[i]; }

double Path::vertex_heading(std::size_t i) const {
  if (i == 0) return segment_heading(0);
  if (i >= size_ - 1) return segment_heading(size_ - 2);
  const double h0 = segment_heading(i - 1);
  return h0 + 0.5 * wrap_angle(segment_heading(i) - h0);
}

double Path::vertex_curvature(std::size_t i) const {
  if (i == 0 || i >= size_ - 1) return 0.0;
  const double turn = wrap_angle(segment_heading(i) - segment_heading(i - 1));
  const double arc = 0.5 * (s_[i + 1] - s_[i - 1]);
  return turn / arc;
}

Vec2 Path::point_at(double s) const {
  if (size_ == 0) return {0.0, 0.0};
  if (size_ == 1 || !std::isfinite(s)) return {x_[0], y_[0]};
  const std::size_t i = segment_index(s);
  const double len = s_[i + 1] - s_[i];
  const double t = (s - s_[i]) / len;  // < 0 or > 1 only on the end segments: extension
  return {x_[i] + t * (x_[i + 1] - x_[i]), y_[i] + t * (y_[i + 1] - y_[i])};
}

double Path::heading_at(double s) const {
  if (size_ < 2 || !std::isfinite(s)) return 0.0;
  const std::size_t i = segment_index(s);
  const double t = std::clamp((s - s_[i]) / (s_[i + 1] - s_[i]), 0.0, 1.0);
  const double h0 = vertex_heading(i);
  return wrap_angle(h0 + t * wrap_angle(vertex_heading(i + 1) - h0));
}

double Path::curvature_at(double s) const {
  if (size_ < 3 || !std::isfinite(s)) return 0.0;
  const std::size_t i = segment_index(s);
  const double t = std::clamp((s - s_[i]) / (s_[i + 1] - s_[i]), 0.0, 1.0);
  return (1.0 - t) * vertex_curvature(i) + t * vertex_curvature(i + 1);
}

// project_range: stretches of the path this far apart along it are branches [m]; branches
// within kSeamM of each other's distance are a tie [m].
constexpr double kBranchM = 1.0;
constexpr double kSeamM = 0.05;

PathProjection Path::project_range(const Vec2& p, std::size_t first, std::size_t last, double prefer_s) const {
  PathProjection best;
  double best_d2 = kInf;
  for (std::size_t i = first; i <= last; ++i) {
    const double ax = x_[i], ay = y_[i];
    const double dx = x_[i + 1] - ax, dy = y_[i + 1] - ay;
    const double len2 = dx * dx + dy * dy;
    double t = ((p.x() - ax) * dx + (p.y() - ay) * dy) / len2;
    // The end segments extend beyond the path ends, inner ones are clamped.
    const double t_lo = (i == 0) ? -kInf : 0.0;
    const double t_hi = (i == size_ - 2) ? kInf : 1.0;
    t = std::clamp(t, t_lo, t_hi);
    const double qx = ax + t * dx, qy = ay + t * dy;
    const double d2 = (p.x() - qx) * (p.x() - qx) + (p.y() - qy) * (p.y() - qy);
    const double len = std::sqrt(len2);
    const double s = s_[i] + t * len;
    // Two stretches of the path more than kBranchM apart about equally near, within kSeamM
    // (a closed course's start and end, a figure-eight's lobes where they touch, laps):
    // with a hint the one nearest it, without one the earlier. Taken by whichever rounding
    // or odometry noise favoured, a truck at a course's start was placed at its end (its
    // reference ran on past the end, along the tangent) or on the next lobe. On one
    // stretch the nearest point wins, as everywhere else.
    bool take = !best.valid;
    if (!take) {
      if (std::abs(s - best.s) <= kBranchM) {
        take = d2 < best_d2;
      } else {
        const double d = std::sqrt(d2), best_d = std::sqrt(best_d2);
        if (d + kSeamM < best_d) {
          take = true;
        } else if (d <= best_d + kSeamM) {
          take = std::isfinite(prefer_s) && std::abs(s - prefer_s) < std::abs(best.s - prefer_s);
        }
      }
    }
    if (take) {
      best_d2 = d2;
      best.s = s;
      best.lateral = (dx * (p.y() - ay) - dy * (p.x() - ax)) / len;
      best.point = {qx, qy};
      best.valid = true;
    }
  }
  return best;
}

PathProjection Path::project(const Vec2& p) const {
  if (size_ < 2 || !p.allFinite()) return {};
  return project_range(p, 0, size_ - 2, kNaN);
}

PathProjection Path::project(const Vec2& p, double s_hint, double window) const {
  if (size_ < 2 || !p.allFinite()) return {};
  if (!std::isfinite(s_hint) || !(window > 0.0)) return project(p);
  const double lo = std::max(s_hint - window, s_[0]);
  const double hi = std::min(s_hint + window, s_[size_ - 1]);
  if (lo > hi) {
    // The hint lies beyond an end: the nearest candidates are the end segments.
    const std::size_t i = (s_hint < s_[0]) ? 0 : size_ - 2;
    return project_range(p, i, i, s_hint);
  }
  return project_range(p, segment_index(lo), segment_index(hi), s_hint);
}

double Path::move_along(const Vec2& p, double ds, double s_hint, double window) const {
  const PathProjection proj = project(p, s_hint, window);
  return proj.valid ? proj.s + ds : kNaN;
}

}  // namespace convoy::control
