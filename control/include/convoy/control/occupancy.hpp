#pragma once
// The occupancy view the local planner reads (paper sections 4.3-4.4, Algorithm 1's
// obstacle check): a grid of LiDAR return counts with its pose, the cells to count as free
// near a neighbour truck, and the check of a trajectory's footprint against it. No
// perception types: control depends on nothing of ours; perception's ObstacleGrid::view()
// gives one.
#include <array>
#include <cstdint>
#include <span>

#include "convoy/control/types.hpp"

namespace convoy::control {

// --- occupancy ------------------------------------------------------------------------

// A read-only view of a 2D occupancy grid of LiDAR return counts.
//
// Frame: the grid frame's origin is at world (px, py), its x axis at world heading yaw.
// Cell (ix, iy) covers gx in [(ix - cells_x/2) res, (ix - cells_x/2 + 1) res) and gy in
// [(iy - cells_y/2) res, (iy - cells_y/2 + 1) res), with integer division cells_x/2: cell
// (cells_x/2, cells_y/2) holds the origin. Cells are stored row by row, iy * cells_x + ix.
// A cell is occupied when its count is at least min_points.
//
// For perception's ObstacleGrid: {grid.count.data(), grid.cells_x, grid.cells_y,
// grid.resolution, grid.min_points, grid.px, grid.py, grid.yaw}. For an even cells_x (its
// default 200 x 200) its half_x = 0.5 cells_x is the same cells_x/2; for an odd one the
// two conventions are half a cell apart.
// A world-frame rectangle [m, rad] whose cells count as free however many returns they
// hold: the ground a neighbour truck has just driven over (see TruckStack), where its own
// returns that the mask missed are no obstacle.
struct ClearedArea {
  double cx = 0.0, cy = 0.0;  // centre [m]
  double yaw = 0.0;           // heading of its length [rad]
  double half_length = 0.0, half_width = 0.0;  // [m]
};
inline constexpr int kMaxClearedAreas = 5;

struct OccupancyView {
  const std::uint8_t* count = nullptr;  // cells_x * cells_y return counts, row-major
  int cells_x = 0;                      // cells along the grid's x
  int cells_y = 0;                      // cells along the grid's y
  double resolution = 0.1;              // cell side [m]
  std::uint8_t min_points = 1;          // count that makes a cell occupied [returns]
  double px = 0.0, py = 0.0;            // world position of the grid frame's origin [m]
  double yaw = 0.0;                     // world heading of the grid frame's x axis [rad]
  // Cells whose centre lies in one of these count as free (occupied_cell() aside, which
  // reads the counts only). Non-finite areas are ignored.
  std::array<ClearedArea, kMaxClearedAreas> cleared{};
  int n_cleared = 0;
};

// A usable view: cells, a finite positive resolution and a finite pose.
[[nodiscard]] bool view_valid(const OccupancyView& view);
// Is cell (ix, iy) occupied? Outside the grid or an invalid view: false.
[[nodiscard]] bool occupied_cell(const OccupancyView& view, int ix, int iy);
// Is the world point (wx, wy) [m] in an occupied cell? Outside the grid: false.
[[nodiscard]] bool occupied_world(const OccupancyView& view, double wx, double wy);

// Does any state's footprint touch an occupied cell? The footprint is the truck's
// length_m x width_m rectangle [m] at the state's heading, centred wheelbase_m / 2 ahead
// of the rear axle (the state's position), grown by margin_m on every side. A cell counts
// when any part of it may overlap: its centre within the grown rectangle grown further by
// half the cell's diagonal, so a thin obstacle is never missed between cell centres.
// Parts outside the grid are free (the planner keeps within the grid's extent), and so is
// everything for an invalid view. A state with a non-finite pose is blocked: it cannot be
// checked, and a trajectory that cannot be checked must not be driven.
[[nodiscard]] bool trajectory_blocked(const OccupancyView& view, std::span<const State> states, double length_m,
                                      double width_m, double wheelbase_m, double margin_m);

}  // namespace convoy::control
