#include "convoy/control/path_spec.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace convoy::control {

namespace {

// How finely each piece is sampled, one rule for check_path (which counts) and for
// build_path (which makes the points), so the count is the build's.
double line_intervals(double length) { return std::ceil(length / kPathSpacing); }
double circle_points(double radius) { return std::ceil(2 * std::numbers::pi * radius / kPathSpacing); }
double segment_samples(const Vec2& a, const Vec2& b) { return std::max(1.0, std::ceil((b - a).norm() / kPathSpacing)); }

// Centripetal Catmull-Rom through the waypoints (alpha = 1/2, Barry-Goldman pyramid),
// sampled at about kPathSpacing. Unlike the uniform spline it neither overshoots nor loops
// where consecutive waypoints are far apart next to close ones.
void append_spline(std::span<const Vec2> p, bool closed, int loops, Path& path) {
  const int n = static_cast<int>(p.size());
  auto at = [&](int i) -> Vec2 {
    if (closed) return p[static_cast<std::size_t>(((i % n) + n) % n)];
    if (i < 0) return 2.0 * p[0] - p[1];  // mirrored end points: straight ends
    if (i >= n) return 2.0 * p[static_cast<std::size_t>(n - 1)] - p[static_cast<std::size_t>(n - 2)];
    return p[static_cast<std::size_t>(i)];
  };
  auto knot = [](const Vec2& a, const Vec2& b) { return std::sqrt(std::max((b - a).norm(), 1e-9)); };
  const int segments = closed ? n * loops : n - 1;
  for (int i = 0; i < segments; ++i) {
    const Vec2 p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
    const double t0 = 0.0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    const int samples = static_cast<int>(segment_samples(p1, p2));
    for (int k = 0; k < samples; ++k) {
      const double t = t1 + (t2 - t1) * k / samples;
      const Vec2 a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
      const Vec2 a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
      const Vec2 a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
      const Vec2 b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
      const Vec2 b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
      (void)path.append(((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1));
    }
  }
  (void)path.append(closed ? at(0) : at(n - 1));
}

// The points append_spline makes, without making them.
std::size_t spline_points(std::span<const Vec2> p, bool closed, int loops) {
  const std::size_t n = p.size();
  double per_loop = 0.0;
  const std::size_t segments = closed ? n : n - 1;
  for (std::size_t i = 0; i < segments; ++i) {
    per_loop += segment_samples(p[i], p[(i + 1) % n]);
  }
  const double total = (closed ? loops : 1) * per_loop + 1.0;
  return total > 1e15 ? static_cast<std::size_t>(1e15) : static_cast<std::size_t>(total);
}

double spline_chord_length(std::span<const Vec2> p, bool closed, int loops) {
  double len = 0.0;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i + 1 < n; ++i) len += (p[i + 1] - p[i]).norm();
  if (closed) len = (len + (p[0] - p[n - 1]).norm()) * loops;
  return len;
}

}  // namespace

PathCheck check_path(const PathSpec& spec) {
  PathCheck c;
  double length = 0.0;
  switch (spec.kind) {
    case PathSpec::Kind::kLine:
    case PathSpec::Kind::kSine:
      length = spec.length;  // along the heading; a sine is longer, its points are not
      c.points = static_cast<std::size_t>(std::min(line_intervals(spec.length) + 1.0, 1e15));
      break;
    case PathSpec::Kind::kFigureEight: {
      length = 4 * std::numbers::pi * spec.radius * spec.loops;
      c.points = static_cast<std::size_t>(std::min(2.0 * circle_points(spec.radius) * spec.loops + 1.0, 1e15));
      break;
    }
    case PathSpec::Kind::kWaypoints: {
      const auto p = spec.waypoints.view();
      if (p.size() < 2) {
        c.problem = PathCheck::Problem::kTooFewWaypoints;
        c.value = static_cast<double>(p.size());
        return c;
      }
      const std::size_t segments = spec.closed ? p.size() : p.size() - 1;
      for (std::size_t i = 0; i < segments; ++i) {
        const double d = (p[(i + 1) % p.size()] - p[i]).norm();
        if (!(d >= kMinWaypointSpacing)) {
          c.problem = PathCheck::Problem::kWaypointsTooClose;
          c.index = i;
          c.next = (i + 1) % p.size();
          c.value = d;
          return c;
        }
      }
      length = spline_chord_length(p, spec.closed, spec.loops);
      c.points = spline_points(p, spec.closed, spec.loops);
      break;
    }
  }
  c.value = length;
  if (!(length >= kMinPathLength)) {
    c.problem = PathCheck::Problem::kTooShort;
  } else if (c.points > Path::kCapacity) {
    c.problem = PathCheck::Problem::kTooLong;
  }
  return c;
}

PathCheck build_path(const PathSpec& spec, Path& path) {
  path.clear();
  const PathCheck check = check_path(spec);
  if (!check.ok()) return check;
  const Vec2 f(std::cos(spec.heading), std::sin(spec.heading));
  const Vec2 l(-f.y(), f.x());
  switch (spec.kind) {
    case PathSpec::Kind::kLine:
    case PathSpec::Kind::kSine: {
      const int n = static_cast<int>(line_intervals(spec.length));
      for (int i = 0; i <= n; ++i) {
        const double x = spec.length * i / n;
        const double y = spec.kind == PathSpec::Kind::kSine
                             ? spec.amplitude * std::sin(2 * std::numbers::pi * x / spec.wavelength)
                             : 0.0;
        (void)path.append(spec.origin + x * f + y * l);
      }
      break;
    }
    case PathSpec::Kind::kFigureEight: {
      // Through the origin heading +y: clockwise around (r, 0), then counter-clockwise
      // around (-r, 0).
      const double r = spec.radius;
      const int n = static_cast<int>(circle_points(r));
      for (int loop = 0; loop < spec.loops; ++loop) {
        for (int i = 0; i < n; ++i) {
          const double a = std::numbers::pi - 2 * std::numbers::pi * i / n;
          (void)path.append(spec.origin + Vec2(r + r * std::cos(a), r * std::sin(a)));
        }
        for (int i = 0; i < n; ++i) {
          const double a = 2 * std::numbers::pi * i / n;
          (void)path.append(spec.origin + Vec2(-r + r * std::cos(a), r * std::sin(a)));
        }
      }
      (void)path.append(spec.origin);
      break;
    }
    case PathSpec::Kind::kWaypoints:
      append_spline(spec.waypoints.view(), spec.closed, spec.loops, path);
      break;
  }
  return check;
}

}  // namespace convoy::control
