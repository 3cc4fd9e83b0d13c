#pragma once
// A circle of radius kCircleR about the origin as a path (0.1 m between points, counter-
// clockwise from (R, 0)), and a neighbour standing on it: the geometry the reference and
// closed-loop controller tests drive on (the infinity loop's 20 m circles).
#include <cmath>
#include <memory>

#include "convoy/control/convoy_references.hpp"
#include "convoy/control/path.hpp"

namespace convoy::testing {

inline constexpr double kCircleR = 20.0;

// `points` vertices, at most Path::kCapacity - 1 (beyond it the oldest are dropped):
// 1200 is almost one lap (120 m), 3000 about 2.4 laps.
inline std::unique_ptr<control::Path> circle_path(int points) {
  auto p = std::make_unique<control::Path>();
  if (points + 1 > static_cast<int>(control::Path::kCapacity)) return p;  // empty: the test fails loudly
  for (int i = 0; i <= points; ++i) {
    const double a = i * 0.1 / kCircleR;
    (void)p->append({kCircleR * std::cos(a), kCircleR * std::sin(a)});
  }
  return p;
}

// On the path at arc length s, heading along it, at speed v, steering for the circle.
inline control::NeighbourState on_circle(const control::Path& p, double s, double v, double wheelbase) {
  const control::Vec2 q = p.point_at(s);
  return {control::State(q.x(), q.y(), p.heading_at(s), v), std::atan(wheelbase / kCircleR), s};
}

}  // namespace convoy::testing
