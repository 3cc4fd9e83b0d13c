#include <algorithm>
#include <cmath>

#include "convoy/control/local_planner.hpp"
#include "occupancy_detail.hpp"

namespace convoy::control {

namespace {

using detail::ClearedInGrid;
using detail::finite_pose;
using detail::in_rect;
using detail::kHalfDiagonal;

double positive_or(double v, double fallback) { return std::isfinite(v) && v > 0.0 ? v : fallback; }

double steer_level(int i, int levels, double steer_max) {
  if (levels <= 1) return 0.0;
  return -steer_max + 2.0 * steer_max * static_cast<double>(i) / static_cast<double>(levels - 1);
}

// The state after arc length ds [m] along a constant-curvature arc (kappa [1/m]) from x0:
// the bicycle's exact solution at constant steering.
State arc(const State& x0, double kappa, double ds) {
  State x = x0;
  const double th = x0(kYaw) + kappa * ds;
  if (std::abs(kappa) > 1e-9) {
    x(kPx) = x0(kPx) + (std::sin(th) - std::sin(x0(kYaw))) / kappa;
    x(kPy) = x0(kPy) - (std::cos(th) - std::cos(x0(kYaw))) / kappa;
  } else {
    x(kPx) = x0(kPx) + ds * std::cos(x0(kYaw));
    x(kPy) = x0(kPy) + ds * std::sin(x0(kYaw));
  }
  x(kYaw) = th;
  return x;
}

}  // namespace

// --- the path set ---------------------------------------------------------------------

LocalPathSet::LocalPathSet(const LocalPlannerParams& p) : params_(p) {
  const LocalPlannerParams d{};
  params_.wheelbase_m = positive_or(p.wheelbase_m, d.wheelbase_m);
  params_.steer_max = std::isfinite(p.steer_max) ? std::clamp(p.steer_max, 0.0, 1.5) : d.steer_max;
  params_.length_m = positive_or(p.length_m, d.length_m);
  params_.width_m = positive_or(p.width_m, d.width_m);
  params_.margin_m = std::isfinite(p.margin_m) ? std::max(p.margin_m, 0.0) : d.margin_m;
  params_.path_length_m = positive_or(p.path_length_m, d.path_length_m);
  params_.sample_spacing_m = positive_or(p.sample_spacing_m, d.sample_spacing_m);
  params_.lookup_cell_m = positive_or(p.lookup_cell_m, d.lookup_cell_m);
  params_.grid_resolution_max_m = positive_or(p.grid_resolution_max_m, d.grid_resolution_max_m);
  first_levels_ = std::clamp(p.first_steer_levels, 1, kMaxLocalPaths);
  second_levels_ = std::clamp(p.second_steer_levels, 1, kMaxLocalPaths / first_levels_);
  params_.first_steer_levels = first_levels_;
  params_.second_steer_levels = second_levels_;
  paths_ = first_levels_ * second_levels_;

  // An even number of intervals, so the change of steering falls on a sample and every
  // interval is one constant-steering step of the bicycle.
  const double wanted = std::round(params_.path_length_m / (2.0 * params_.sample_spacing_m));
  const int half_intervals = static_cast<int>(std::clamp(wanted, 1.0, (kMaxLocalPathSamples - 1) / 2.0));
  const int intervals = 2 * half_intervals;
  samples_ = intervals + 1;
  const double ds = params_.path_length_m / intervals;
  params_.sample_spacing_m = ds;  // the spacing the samples have: free_length() and the follower count in it

  const auto n = static_cast<std::size_t>(paths_) * static_cast<std::size_t>(samples_);
  states_.resize(n);
  foot_x_.resize(n);
  foot_y_.resize(n);
  foot_c_.resize(n);
  foot_s_.resize(n);
  end_dir_.resize(static_cast<std::size_t>(paths_));
  const double wb = params_.wheelbase_m;
  for (int i = 0; i < paths_; ++i) {
    const double k1 = std::tan(first_steer(i)) / wb, k2 = std::tan(second_steer(i)) / wb;
    State x{0.0, 0.0, 0.0, 1.0};
    const std::size_t base = static_cast<std::size_t>(i) * static_cast<std::size_t>(samples_);
    for (int k = 0; k < samples_; ++k) {
      if (k > 0) x = arc(x, k <= half_intervals ? k1 : k2, ds);
      const std::size_t j = base + static_cast<std::size_t>(k);
      states_[j] = x;
      foot_c_[j] = std::cos(x(kYaw));
      foot_s_[j] = std::sin(x(kYaw));
      foot_x_[j] = x(kPx) + 0.5 * wb * foot_c_[j];
      foot_y_[j] = x(kPy) + 0.5 * wb * foot_s_[j];
    }
    end_dir_[static_cast<std::size_t>(i)] = std::atan2(x(kPy), x(kPx));
  }

  // The lookup. A grid-cell centre c blocks sample k when it lies in the footprint grown
  // by margin + the grid cell's half diagonal (at most grid_resolution_max_m's); c lies
  // within a lookup cell's half diagonal of that cell's centre q, so q lies in the
  // footprint grown by that much more. Listing every (q, path) pair that passes this test
  // lists every pair that can block.
  const double lc = params_.lookup_cell_m;
  const double reach = params_.margin_m + kHalfDiagonal * params_.grid_resolution_max_m + kHalfDiagonal * lc;
  const double hl = 0.5 * params_.length_m + reach, hw = 0.5 * params_.width_m + reach;
  double xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
  for (std::size_t j = 0; j < n; ++j) {
    const double ex = std::abs(foot_c_[j]) * hl + std::abs(foot_s_[j]) * hw;
    const double ey = std::abs(foot_s_[j]) * hl + std::abs(foot_c_[j]) * hw;
    xmin = std::min(xmin, foot_x_[j] - ex);
    xmax = std::max(xmax, foot_x_[j] + ex);
    ymin = std::min(ymin, foot_y_[j] - ey);
    ymax = std::max(ymax, foot_y_[j] + ey);
  }
  lx0_ = std::floor(xmin / lc) * lc - lc;  // a cell of padding on each side
  ly0_ = std::floor(ymin / lc) * lc - lc;
  lnx_ = static_cast<int>(std::ceil((xmax - lx0_) / lc)) + 1;
  lny_ = static_cast<int>(std::ceil((ymax - ly0_) / lc)) + 1;
  const auto cells = static_cast<std::size_t>(lnx_) * static_cast<std::size_t>(lny_);

  // Per path: the sample range each lookup cell sees, then one entry per touched cell.
  // The vectors below are the constructor's scratch: this runs at init (the header's
  // "Sizes"), and select() reads only the CSR arrays they fill.
  struct Entry {
    std::uint32_t cell;
    std::uint16_t path, k0, k1;
  };
  std::vector<Entry> entries;
  std::vector<int> first_k(cells, -1), last_k(cells, -1);
  std::vector<std::uint32_t> touched;
  for (int i = 0; i < paths_; ++i) {
    touched.clear();
    for (int k = 0; k < samples_; ++k) {
      const std::size_t j =
          static_cast<std::size_t>(i) * static_cast<std::size_t>(samples_) + static_cast<std::size_t>(k);
      const double c = foot_c_[j], s = foot_s_[j];
      const double ex = std::abs(c) * hl + std::abs(s) * hw, ey = std::abs(s) * hl + std::abs(c) * hw;
      const int jx0 = std::max(0, static_cast<int>(std::floor((foot_x_[j] - ex - lx0_) / lc)));
      const int jx1 = std::min(lnx_ - 1, static_cast<int>(std::floor((foot_x_[j] + ex - lx0_) / lc)));
      const int jy0 = std::max(0, static_cast<int>(std::floor((foot_y_[j] - ey - ly0_) / lc)));
      const int jy1 = std::min(lny_ - 1, static_cast<int>(std::floor((foot_y_[j] + ey - ly0_) / lc)));
      for (int jy = jy0; jy <= jy1; ++jy) {
        for (int jx = jx0; jx <= jx1; ++jx) {
          const double qx = lx0_ + (jx + 0.5) * lc, qy = ly0_ + (jy + 0.5) * lc;
          if (!in_rect(qx - foot_x_[j], qy - foot_y_[j], c, s, hl, hw)) continue;
          const auto cell = static_cast<std::uint32_t>(jy * lnx_ + jx);
          if (first_k[cell] < 0) {
            first_k[cell] = k;
            touched.push_back(cell);
          }
          last_k[cell] = k;
        }
      }
    }
    for (const std::uint32_t cell : touched) {
      entries.push_back({cell, static_cast<std::uint16_t>(i), static_cast<std::uint16_t>(first_k[cell]),
                         static_cast<std::uint16_t>(last_k[cell])});
      first_k[cell] = last_k[cell] = -1;
    }
  }
  // CSR by a counting sort on the cell.
  offsets_.assign(cells + 1, 0);
  for (const Entry& e : entries) ++offsets_[e.cell + 1];
  for (std::size_t c = 0; c < cells; ++c) offsets_[c + 1] += offsets_[c];
  entry_path_.resize(entries.size());
  entry_k0_.resize(entries.size());
  entry_k1_.resize(entries.size());
  std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (const Entry& e : entries) {
    const std::uint32_t at = fill[e.cell]++;
    entry_path_[at] = e.path;
    entry_k0_[at] = e.k0;
    entry_k1_[at] = e.k1;
  }
}

std::span<const State> LocalPathSet::path(int index) const {
  if (index < 0 || index >= paths_) return {};
  return std::span<const State>(states_).subspan(static_cast<std::size_t>(index) * static_cast<std::size_t>(samples_),
                                                 static_cast<std::size_t>(samples_));
}

double LocalPathSet::first_steer(int index) const {
  return steer_level(index / second_levels_, first_levels_, params_.steer_max);
}

double LocalPathSet::second_steer(int index) const {
  return steer_level(index % second_levels_, second_levels_, params_.steer_max);
}

bool LocalPathSet::blocked(int index) const {
  return index < 0 || index >= paths_ || blocked_[static_cast<std::size_t>(index)] != 0;
}

int LocalPathSet::refine(int p, int k0, int k1, double cx, double cy, double grow) const {
  const double hl = 0.5 * params_.length_m + grow, hw = 0.5 * params_.width_m + grow;
  const std::size_t base = static_cast<std::size_t>(p) * static_cast<std::size_t>(samples_);
  for (int k = k0; k <= k1; ++k) {
    const std::size_t j = base + static_cast<std::size_t>(k);
    if (in_rect(cx - foot_x_[j], cy - foot_y_[j], foot_c_[j], foot_s_[j], hl, hw)) return k;
  }
  return -1;
}

double LocalPathSet::free_length(int index) const {
  if (index < 0 || index >= paths_) return 0.0;
  const int k = first_blocked_[static_cast<std::size_t>(index)];
  if (k >= samples_) return params_.path_length_m;
  return std::max(0, k - 1) * params_.sample_spacing_m;
}

PathChoice LocalPathSet::select(const OccupancyView& g, const State& ego, double target_heading_rad,
                                double clearance_weight, double min_free_length_m, const Vec2& previous_end,
                                double previous_weight, double margin_m) {
  PathChoice out;
  std::fill(blocked_.begin(), blocked_.end(), std::uint8_t{1});
  std::fill(first_blocked_.begin(), first_blocked_.end(), std::uint16_t{0});
  if (!view_valid(g) || !finite_pose(ego) || !std::isfinite(target_heading_rad) || !std::isfinite(clearance_weight) ||
      std::isnan(min_free_length_m) || !std::isfinite(previous_weight) || std::isnan(margin_m) || g.resolution > params_.grid_resolution_max_m * (1.0 + 1e-9)) {
    return out;
  }
  std::fill_n(blocked_.begin(), paths_, std::uint8_t{0});
  std::fill_n(first_blocked_.begin(), paths_, static_cast<std::uint16_t>(samples_));
  int n_at_start = 0;  // paths blocked at their first sample: nothing lowers them further

  const double res = g.resolution, lc = params_.lookup_cell_m;
  // trajectory_blocked()'s growth; a smaller margin than the lookup was built for only
  // makes the refinement stricter, so the lookup still lists every path concerned.
  const double margin = margin_m < 0.0 ? params_.margin_m : std::min(margin_m, params_.margin_m);
  const double grow = margin + kHalfDiagonal * res;
  const int hx = g.cells_x / 2, hy = g.cells_y / 2;
  const ClearedInGrid cleared(g);
  const double cg = std::cos(g.yaw), sg = std::sin(g.yaw);
  const double ce = std::cos(ego(kYaw)), se = std::sin(ego(kYaw));
  // grid frame -> truck frame: t = R(-ego yaw) (R(grid yaw) gv + grid p - ego p) = R(rel) gv + t0.
  const double cr = ce * cg + se * sg, sr = ce * sg - se * cg;  // cos, sin of grid yaw - ego yaw
  const double wx0 = g.px - ego(kPx), wy0 = g.py - ego(kPy);
  const double tx0 = ce * wx0 + se * wy0, ty0 = -se * wx0 + ce * wy0;
  // The lookup's box in the grid frame: its four corners taken there, then their bounds.
  double gxmin = kInf, gxmax = -kInf, gymin = kInf, gymax = -kInf;
  for (int corner = 0; corner < 4; ++corner) {
    const double tx = lx0_ + ((corner & 1) ? lnx_ * lc : 0.0) - tx0;
    const double ty = ly0_ + ((corner & 2) ? lny_ * lc : 0.0) - ty0;
    const double gx = cr * tx + sr * ty, gy = -sr * tx + cr * ty;  // R(rel)^T
    gxmin = std::min(gxmin, gx);
    gxmax = std::max(gxmax, gx);
    gymin = std::min(gymin, gy);
    gymax = std::max(gymax, gy);
  }
  const double x0 = std::max(0.0, std::floor(gxmin / res) + hx);
  const double x1 = std::min(static_cast<double>(g.cells_x - 1), std::floor(gxmax / res) + hx);
  const double y0 = std::max(0.0, std::floor(gymin / res) + hy);
  const double y1 = std::min(static_cast<double>(g.cells_y - 1), std::floor(gymax / res) + hy);
  if (x0 <= x1 && y0 <= y1) {
    for (int iy = static_cast<int>(y0); iy <= static_cast<int>(y1) && n_at_start < paths_; ++iy) {
      const double gy = (iy - hy + 0.5) * res;
      const std::uint8_t* row = g.count + static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.cells_x);
      for (int ix = static_cast<int>(x0); ix <= static_cast<int>(x1); ++ix) {
        if (row[ix] < g.min_points) continue;
        const double gx = (ix - hx + 0.5) * res;
        if (cleared.n > 0 && cleared.holds(gx, gy)) continue;
        const double tx = cr * gx - sr * gy + tx0, ty = sr * gx + cr * gy + ty0;
        const double fx = std::floor((tx - lx0_) / lc), fy = std::floor((ty - ly0_) / lc);
        if (fx < 0.0 || fy < 0.0 || fx >= lnx_ || fy >= lny_) continue;
        const auto cell = static_cast<std::size_t>(fy) * static_cast<std::size_t>(lnx_) + static_cast<std::size_t>(fx);
        for (std::uint32_t e = offsets_[cell]; e < offsets_[cell + 1]; ++e) {
          const auto p = static_cast<std::size_t>(entry_path_[e]);
          const int first = first_blocked_[p];
          if (entry_k0_[e] >= first) continue;  // blocked no earlier than it already is
          const int k = refine(static_cast<int>(p), entry_k0_[e], std::min<int>(entry_k1_[e], first - 1), tx, ty, grow);
          if (k < 0) continue;
          first_blocked_[p] = static_cast<std::uint16_t>(k);
          blocked_[p] = 1;
          n_at_start += k == 0;
        }
      }
    }
  }

  int n_blocked = 0;
  double longest = 0.0;
  for (int i = 0; i < paths_; ++i) {
    n_blocked += blocked_[static_cast<std::size_t>(i)] != 0;
    longest = std::max(longest, free_length(i));
  }
  out.free_paths = paths_ - n_blocked;
  // The range every candidate must have free (after the CMU local planner's shrinking path
  // range): the whole path if any path is free, else the longest free prefix rounded down
  // to a quarter of the path, but never under min_free_length_m.
  const double full = params_.path_length_m;
  const double need = min_free_length_m < 0.0 ? full : std::min(min_free_length_m, full);
  double range = full;
  if (longest < full - 1e-9) {
    const double step = 0.25 * full;
    range = std::floor(longest / step + 1e-9) * step;
    if (range < need) range = need;
  }
  if (longest + 1e-9 < range) return out;  // not even the least range is free

  const double cap = params_.path_length_m;
  // Last period's end point in this truck frame.
  const bool sticky = std::isfinite(previous_end.x()) && std::isfinite(previous_end.y()) && previous_weight > 0.0;
  const double pdx = sticky ? previous_end.x() - ego(kPx) : 0.0, pdy = sticky ? previous_end.y() - ego(kPy) : 0.0;
  const double prev_x = ce * pdx + se * pdy, prev_y = -se * pdx + ce * pdy;
  double best = -kInf;
  for (int i = 0; i < paths_; ++i) {
    if (free_length(i) + 1e-9 < range) continue;
    const State& end_i = states_[static_cast<std::size_t>(i + 1) * static_cast<std::size_t>(samples_) - 1];
    double clearance = cap;
    for (int j = 0; j < paths_ && n_blocked > 0; ++j) {
      if (blocked_[static_cast<std::size_t>(j)] == 0) continue;
      const State& end_j = states_[static_cast<std::size_t>(j + 1) * static_cast<std::size_t>(samples_) - 1];
      clearance = std::min(clearance, std::hypot(end_i(kPx) - end_j(kPx), end_i(kPy) - end_j(kPy)));
    }
    const double heading_error = std::abs(wrap_angle(end_dir_[static_cast<std::size_t>(i)] - target_heading_rad));
    if (heading_error > params_.max_direction_error_rad) continue;
    double score = -heading_error + clearance_weight * clearance;
    if (sticky) {
      score -= previous_weight * std::hypot(end_i(kPx) - prev_x, end_i(kPy) - prev_y);
    }
    if (score > best) {
      best = score;
      out.found = true;
      out.index = i;
      out.score = score;
      out.free_length_m = free_length(i);
    }
  }
  return out;
}

std::size_t path_to_world(std::span<const State> path, const State& ego, std::span<State> out) {
  const std::size_t n = std::min(path.size(), out.size());
  const double c = std::cos(ego(kYaw)), s = std::sin(ego(kYaw));
  for (std::size_t k = 0; k < n; ++k) {
    const State& p = path[k];
    out[k] = State{ego(kPx) + c * p(kPx) - s * p(kPy), ego(kPy) + s * p(kPx) + c * p(kPy),
                   ego(kYaw) + p(kYaw), p(kV)};
  }
  return n;
}

}  // namespace convoy::control
