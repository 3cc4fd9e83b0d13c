#pragma once
// The convoy path: a fixed-capacity polyline parametrised by arc length.
//
// Arc length is a coordinate that stays fixed for a point while the path grows at the
// front and, when full, forgets its oldest points: a truck that appends the leader's
// breadcrumbs keeps the same s for the same place. Beyond either end the path is
// extended straight along its end segment, so predictions slightly past the newest
// breadcrumb stay well defined.
//
// No allocation: the storage is a member array. The object is large (kCapacity points),
// so create it once at init (static, member of a long-lived object, or heap at setup).
#include <array>
#include <cstddef>

#include "convoy/control/types.hpp"

namespace convoy::control {

struct PathProjection {
  double s = 0.0;        // arc length of the nearest point [m]
  double lateral = 0.0;  // signed distance, positive to the left of the path direction [m]
  Vec2 point{0.0, 0.0};  // nearest point on the (extended) path
  bool valid = false;    // false when the path has fewer than two points or input is not finite
};

enum class AppendResult {
  kAppended,
  kAppendedDroppedOldest,  // capacity reached: the oldest quarter of the points was dropped
  kRejectedNonFinite,
  kRejectedTooClose,       // closer than kMinSpacing to the last point
};

class Path {
 public:
  static constexpr std::size_t kCapacity = 4096;
  static constexpr double kMinSpacing = 1e-3;  // [m]

  Path() = default;

  void clear();
  // Appends a point at the far end. s of the new point = s of the last + segment length.
  AppendResult append(const Vec2& p);
  // Starts an empty path whose first point will have arc length s0 (default 0).
  void reset(double s0);

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool usable() const { return size_ >= 2; }
  [[nodiscard]] double s_begin() const { return size_ ? s_[0] : s0_; }
  [[nodiscard]] double s_end() const { return size_ ? s_[size_ - 1] : s0_; }
  [[nodiscard]] double length() const { return s_end() - s_begin(); }
  [[nodiscard]] Vec2 vertex(std::size_t i) const { return {x_[i], y_[i]}; }
  [[nodiscard]] double vertex_s(std::size_t i) const { return s_[i]; }

  // Nearest point over the whole path.
  [[nodiscard]] PathProjection project(const Vec2& p) const;
  // Nearest point among segments overlapping [s_hint - window, s_hint + window]. Use it
  // wherever a previous s is known: it is O(window) and it does not jump to another
  // branch where the path crosses itself (figure eight).
  [[nodiscard]] PathProjection project(const Vec2& p, double s_hint, double window) const;

  [[nodiscard]] Vec2 point_at(double s) const;
  // Tangent heading [rad], interpolated between vertex headings so it is continuous in s.
  [[nodiscard]] double heading_at(double s) const;
  // Signed curvature [1/m], positive for left turns, interpolated between vertices.
  [[nodiscard]] double curvature_at(double s) const;

  // The point a distance ds further along the path (ds < 0: back) from the projection of
  // p. Returns s of the moved point; the point itself is point_at(result).
  [[nodiscard]] double move_along(const Vec2& p, double ds, double s_hint, double window) const;

 private:
  [[nodiscard]] std::size_t segment_index(double s) const;  // segment i spans [s_i, s_i+1]
  [[nodiscard]] double segment_heading(std::size_t i) const;
  [[nodiscard]] double vertex_heading(std::size_t i) const;
  [[nodiscard]] double vertex_curvature(std::size_t i) const;
  // Between stretches more than kBranchM apart about equally near, the one nearest
  // prefer_s, or with prefer_s NaN the earlier (path.cpp).
  [[nodiscard]] PathProjection project_range(const Vec2& p, std::size_t first, std::size_t last,
                                             double prefer_s) const;

  std::array<double, kCapacity> x_{};
  std::array<double, kCapacity> y_{};
  std::array<double, kCapacity> s_{};
  std::array<double, kCapacity> h_{};  // heading of segment i (i, i+1), set on append
  std::size_t size_ = 0;
  double s0_ = 0.0;
};

}  // namespace convoy::control
