#pragma once
// Where on a known path a follower is: near its lead's own arc length, one gap back.
//
// A course can pass a point more than once (a closed course's start and end, a
// figure-eight's crossing, laps). A truck placed there took whichever stretch its first
// projection found: the next lobe (it stood off the course, waiting for a lead it thought
// far behind, and the convoy ran into it) or the end (its reference ran on past the end,
// along the tangent). Both stacks ask this each period: while the truck's arc length is
// unknown or further than the projection window from where a driving lead says it should
// be, the lead's stretch is the hint, if it is as near as the nearest stretch (else the
// lead's path is not ours: a mission not yet sent to us). A lead's arc length counts once
// it drives (CONVOY or PLANNER): before, it had none to send.
#include <cmath>
#include <cstdint>
#include <optional>

#include "convoy/control/path.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "convoy/stack/neighbour_state.hpp"

namespace convoy::stack {

// The arc length to project the truck at `p` from, or NaN to keep its own (`ego_s`).
// Allocates nothing.
[[nodiscard]] inline double lead_stretch_hint(const control::Path& path, bool breadcrumbs, const control::Vec2& p,
                                              double ego_s, const std::optional<NeighbourState>& lead, double window) {
  if (breadcrumbs || !lead || !path.usable() || !std::isfinite(lead->path_s)) return control::kNaN;
  const bool drives = lead->mode == static_cast<std::uint8_t>(RunMode::kConvoy) ||
                      lead->mode == static_cast<std::uint8_t>(RunMode::kPlanner);
  if (!drives) return control::kNaN;
  const double expected = lead->path_s - std::hypot(lead->px - p.x(), lead->py - p.y());
  if (std::isfinite(ego_s) && std::abs(ego_s - expected) <= window) return control::kNaN;
  const control::PathProjection hinted = path.project(p, expected, window);
  const control::PathProjection nearest = path.project(p);
  // Distances to the projected points, not the lateral offsets: a window's end segment
  // clamps its foot point, and a point far beyond it is still 0 off the segment's line.
  if (!hinted.valid || !nearest.valid || (p - hinted.point).norm() > (p - nearest.point).norm() + 0.1) {
    return control::kNaN;
  }
  return hinted.s;
}

}  // namespace convoy::stack
