// Algorithm 1 in the truck (app/stack, TruckStack::plan_around): the convoy trajectory is
// checked against a hand-built obstacle grid; a box on the path hands the truck to the
// local planner, which finds a way round it at a speed it can stop from; a wall across
// the road stops it; an empty grid, a disabled planner and the lead's own returns leave
// the convoy controller driving. Then the allocation proof of a step with the planner on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "alloc_counter.hpp"
#include "convoy/control/bicycle_model.hpp"
#include "convoy/control/local_planner.hpp"
#include "convoy/control/path_spec.hpp"
#include "convoy/stack/truck_stack.hpp"

namespace {

using namespace convoy;
using control::State;
using control::kPx;
using control::kPy;
using control::kV;
using control::kYaw;

constexpr double kEgoX = 20.0;  // the truck's rear axle at the start [m], on the line y = 0
constexpr double kSpeed = 4.0;  // [m/s]

// Perception's grid as the stack sees it: return counts, 0.1 m cells, 200 x 200 round
// (cx, 0), axis-aligned.
struct Grid {
  std::vector<std::uint8_t> cells = std::vector<std::uint8_t>(200 * 200, 0);
  control::OccupancyView view;
  explicit Grid(double cx = kEgoX) { view = control::OccupancyView{cells.data(), 200, 200, 0.1, 2, cx, 0.0, 0.0}; }
  // Every cell whose centre lies in the world box [x0, x1] x [y0, y1].
  void fill(double x0, double x1, double y0, double y1) {
    for (int iy = 0; iy < view.cells_y; ++iy) {
      for (int ix = 0; ix < view.cells_x; ++ix) {
        const double x = view.px + (ix - view.cells_x / 2 + 0.5) * view.resolution;
        const double y = view.py + (iy - view.cells_y / 2 + 0.5) * view.resolution;
        if (x >= x0 && x <= x1 && y >= y0 && y <= y1) cells[static_cast<std::size_t>(iy * view.cells_x + ix)] = 5;
      }
    }
  }
  [[nodiscard]] int occupied() const {
    return static_cast<int>(std::count_if(cells.begin(), cells.end(), [&](std::uint8_t c) { return c >= 2; }));
  }
};

// A box 0.3 m deep and 0.4 m wide on the path, 3 m ahead of the truck's rear axle.
constexpr double kBoxX0 = kEgoX + 3.0, kBoxX1 = kEgoX + 3.3, kBoxY = 0.2;
Grid box_grid() {
  Grid g;
  g.fill(kBoxX0, kBoxX1, -kBoxY, kBoxY);
  return g;
}

struct Fixture {
  std::unique_ptr<control::Path> path = std::make_unique<control::Path>();
  stack::StackParams params;
  std::unique_ptr<stack::TruckStack<40>> truck;
  State x = State(kEgoX, 0.0, 0.0, kSpeed);
  double t = 10.0;

  // dt > 0: that period instead of the default's (the horizon is N periods long).
  explicit Fixture(bool planner_enabled = true, double dt = 0.0) {
    if (dt > 0.0) params.controller.dt = dt;
    control::PathSpec spec;
    spec.kind = control::PathSpec::Kind::kLine;
    spec.length = 300.0;
    control::build_path(spec, *path);
    params.controller.planner.enabled = planner_enabled;
    truck = std::make_unique<stack::TruckStack<40>>(params, path.get());
  }
  stack::StackInputs inputs(const control::OccupancyView& grid) const {
    stack::StackInputs in;
    in.ego = {t, x(kPx), x(kPy), x(kYaw), x(kV)};
    in.target_speed = kSpeed;
    in.grid = grid;
    return in;
  }
  // inputs() behind a lead at x = lead_x on the line, fresh, at kSpeed.
  stack::StackInputs inputs_behind(const control::OccupancyView& grid, double lead_x) const {
    stack::StackInputs in = inputs(grid);
    in.lead_expected = true;
    stack::NeighbourState n;
    n.t_sample = t;
    n.px = lead_x;
    n.v = kSpeed;
    n.target_speed = kSpeed;
    in.lead = n;
    return in;
  }
  // One period; with `drive`, the truck then follows the command for a period (speed
  // toward the setpoint within the acceleration limits, steering as commanded).
  stack::StackOutputs step(const stack::StackInputs& in, bool drive = true) {
    const stack::StackOutputs out = truck->step(in, t);
    if (drive) {
      const auto& veh = params.controller.vehicle;
      const double dt = params.controller.dt;
      const double a = std::clamp((out.cmd.speed - x(kV)) / dt, veh.accel_min, veh.accel_max);
      x = control::BicycleKinematics<double>::step(x, control::Control(a, out.cmd.steer), dt, veh.wheelbase_m);
    }
    t += params.controller.dt;
    return out;
  }
  [[nodiscard]] const control::LocalPlannerParams& lp() const { return truck->paths().params(); }
};

bool finite(const hal::ActuatorCommand& c) { return std::isfinite(c.speed) && std::isfinite(c.steer); }

// Does the truck's body (no margin) at `x` touch an occupied cell?
bool body_touches(const control::OccupancyView& g, const State& x, const control::LocalPlannerParams& lp) {
  const State one[] = {x};
  return control::trajectory_blocked(g, one, lp.length_m, lp.width_m, lp.wheelbase_m, 0.0);
}

}  // namespace

TEST(StackPlanner, ABoxOnThePathHandsTheTruckToThePlannerWhichGoesRoundIt) {
  Fixture f;
  const Grid g = box_grid();
  ASSERT_GT(g.occupied(), 0);
  const stack::StackOutputs first = f.step(f.inputs(g.view), /*drive=*/false);
  // Within a period: blocked, the planner on, a path found.
  EXPECT_TRUE(first.planner.checked);
  EXPECT_TRUE(first.planner.convoy_blocked);
  ASSERT_TRUE(first.planner.active);
  ASSERT_TRUE(first.planner.path_found);
  EXPECT_TRUE(finite(first.cmd));
  EXPECT_GE(first.cmd.speed, 0.0);
  // The chosen path, put into the world at the truck, is free of the box over its free start.
  const auto& lp = f.lp();
  ASSERT_GE(first.planner.path, 0);
  const auto path = f.truck->paths().path(first.planner.path);
  ASSERT_FALSE(path.empty());
  const auto free_samples = std::min(
      path.size(), static_cast<std::size_t>(std::lround(first.planner.free_length / lp.sample_spacing_m)) + 1);
  EXPECT_GT(free_samples, 1u);
  std::vector<State> world(free_samples);
  control::path_to_world(path.first(free_samples), f.x, world);
  EXPECT_FALSE(control::trajectory_blocked(g.view, world, lp.length_m, lp.width_m, lp.wheelbase_m, lp.margin_m));
  // It leads to one side of the box, not through it.
  EXPECT_GT(std::abs(path.back()(kPy)), kBoxY + 0.5 * lp.width_m) << "path " << first.planner.path;
  // The stopping distance fits into the free start: at most v^2 = 2 decel (free - buffer).
  const double decel = -f.params.controller.vehicle.accel_min;
  EXPECT_LE(first.cmd.speed * first.cmd.speed,
            2.0 * decel * std::max(0.0, first.planner.free_length - f.params.controller.planner.stop_buffer_m) + 1e-9);
  EXPECT_LE(first.planner.speed, f.params.controller.vehicle.speed_max);

  // Closed loop for 3 s: the truck gets past the box without touching it, every command finite.
  int active = 0;
  for (int k = 0; k < 150; ++k) {
    const stack::StackOutputs out = f.step(f.inputs(g.view));
    ASSERT_TRUE(finite(out.cmd)) << "step " << k;
    ASSERT_GE(out.cmd.speed, 0.0) << "step " << k;
    ASSERT_LE(std::abs(out.cmd.steer), f.params.controller.vehicle.steer_max + 1e-9) << "step " << k;
    ASSERT_FALSE(body_touches(g.view, f.x, lp)) << "step " << k << " at (" << f.x(kPx) << ", " << f.x(kPy) << ")";
    active += out.planner.active ? 1 : 0;
  }
  EXPECT_GT(active, 0);
  EXPECT_GT(f.x(kPx), kBoxX1 + 1.0) << "past the box";
}

namespace {

// A road closed ahead: a wall across the grid's whole width 2 m ahead of the rear axle,
// and (with `sides`) walls along both sides of the lane from behind the truck up to it.
Grid closed_road(bool sides) {
  Grid g;
  g.fill(kEgoX + 2.0, kEgoX + 2.1, -10.0, 10.0);
  if (sides) {
    g.fill(kEgoX - 1.0, kEgoX + 2.1, 0.6, 0.7);
    g.fill(kEgoX - 1.0, kEgoX + 2.1, -0.7, -0.6);
  }
  return g;
}

void expect_stops_before(Fixture& f, const Grid& g) {
  const stack::StackOutputs out = f.step(f.inputs(g.view), /*drive=*/false);
  EXPECT_TRUE(out.planner.convoy_blocked);
  EXPECT_TRUE(out.planner.active);
  EXPECT_FALSE(out.planner.path_found) << "path " << out.planner.path << " free for " << out.planner.free_length
                                       << " m, commanded " << out.cmd.speed << " m/s";
  EXPECT_EQ(out.planner.path, -1);
  EXPECT_EQ(out.cmd.speed, 0.0);
  EXPECT_TRUE(finite(out.cmd));
  // In closed loop it stands before the wall, and stays so.
  for (int k = 0; k < 100; ++k) {
    const stack::StackOutputs o = f.step(f.inputs(g.view));
    ASSERT_TRUE(finite(o.cmd)) << "step " << k;
    ASSERT_FALSE(body_touches(g.view, f.x, f.lp())) << "step " << k << " at x = " << f.x(kPx);
  }
  EXPECT_LT(std::abs(f.x(kV)), 0.05);
  EXPECT_LT(f.x(kPx), kEgoX + 2.0);
}

}  // namespace

TEST(StackPlanner, AClosedRoadStopsTheTruck) {
  Fixture f;
  expect_stops_before(f, closed_road(/*sides=*/true));
}

// On an open road the same wall is a stop too. The path set's arcs turn by up to
// path_length_m tan(steer_max) / wheelbase = 4 tan(0.25) / 0.33 = 3.1 rad, and one that
// turns a right angle within 1.3 m of the truck (first segment -0.25 rad, second 0)
// clears the wall: it was taken at 3.9 m/s onto a 1.29 m radius (12 m/s^2 sideways).
// Paths ending more than planner.max_direction_error_rad off theta_T are no way round,
// and v_T is capped by the lateral acceleration on the path's tightest arc.
TEST(StackPlanner, AWallAcrossAnOpenRoadStopsTheTruck) {
  Fixture f;
  expect_stops_before(f, closed_road(/*sides=*/false));
}

TEST(StackPlanner, AnEmptyGridNeverStartsThePlanner) {
  Fixture f;
  const Grid g;
  for (int k = 0; k < 100; ++k) {
    const stack::StackOutputs out = f.step(f.inputs(g.view));
    ASSERT_TRUE(out.planner.checked) << "step " << k;
    ASSERT_FALSE(out.planner.convoy_blocked) << "step " << k;
    ASSERT_FALSE(out.planner.active) << "step " << k;
    ASSERT_TRUE(finite(out.cmd));
  }
  EXPECT_GT(f.x(kPx), kEgoX + 5.0);  // it drove on
  // Without a grid at all (the default, invalid view): nothing is checked.
  const stack::StackOutputs none = f.step(f.inputs(control::OccupancyView{}));
  EXPECT_FALSE(none.planner.checked);
  EXPECT_FALSE(none.planner.active);
}

TEST(StackPlanner, ADisabledPlannerNeverDrivesEvenAtABox) {
  Fixture f(/*planner_enabled=*/false);
  const Grid g = box_grid();
  for (int k = 0; k < 20; ++k) {
    const stack::StackOutputs out = f.step(f.inputs(g.view), /*drive=*/false);
    ASSERT_FALSE(out.planner.active) << "step " << k;
    ASSERT_FALSE(out.planner.checked) << "step " << k;
    ASSERT_TRUE(finite(out.cmd));
    EXPECT_GT(out.cmd.speed, 1.0) << "step " << k;  // the convoy controller drives on
  }
  // ...and the same stack enabled does start it (the box does block).
  Fixture on;
  EXPECT_TRUE(on.step(on.inputs(g.view), false).planner.active);
}

// The lead's own returns (its body, where the mask missed it) are no obstacle: the
// lead's present footprint and the last 0.3 s of its way are cleared.
TEST(StackPlanner, ReturnsInsideTheLeadsFootprintDoNotStartThePlanner) {
  Fixture f;
  const auto& lp = f.lp();
  const double lead_x = kEgoX + 3.0;
  // The lead's body: wheelbase/2 -+ length/2 ahead of its rear axle, a cell inside each edge.
  Grid g;
  g.fill(lead_x + 0.5 * lp.wheelbase_m - 0.5 * lp.length_m + 0.05, lead_x + 0.5 * lp.wheelbase_m + 0.5 * lp.length_m - 0.05,
         -0.5 * lp.width_m + 0.05, 0.5 * lp.width_m - 0.05);
  ASSERT_GT(g.occupied(), 0);
  for (int k = 0; k < 20; ++k) {
    const stack::StackOutputs out = f.step(f.inputs_behind(g.view, lead_x), /*drive=*/false);
    ASSERT_TRUE(out.lead_used);
    ASSERT_TRUE(out.planner.checked) << "step " << k;
    ASSERT_FALSE(out.planner.convoy_blocked) << "step " << k;
    ASSERT_FALSE(out.planner.active) << "step " << k;
  }
  // Not vacuous: without the clearing the same cells block the convoy trajectory...
  const auto& X = f.truck->controller().solver().states();
  ASSERT_TRUE(control::trajectory_blocked(g.view, std::span<const State>(X.data(), X.size()), lp.length_m, lp.width_m,
                                          lp.wheelbase_m, lp.margin_m));
  // ...and cells behind the lead's body beyond its swept 0.3 s (1.2 m at 4 m/s) and the
  // margin are not cleared: they start it.
  Grid behind;
  behind.fill(lead_x - 2.0, lead_x - 1.8, -0.1, 0.1);
  Fixture f3;
  EXPECT_TRUE(f3.step(f3.inputs_behind(behind.view, lead_x), false).planner.active);
  // Within the swept way back: cleared.
  Grid swept;
  swept.fill(lead_x - 0.9, lead_x - 0.7, -0.1, 0.1);
  Fixture f4;
  EXPECT_FALSE(f4.step(f4.inputs_behind(swept.view, lead_x), false).planner.active);
}

// Truck i-2, not masked, stands in the grid a gap ahead of the lead: where the follower's
// convoy trajectory will be later, not in its way now. Checked up to the lead only; the
// same box between the truck and its lead starts the planner.
TEST(StackPlanner, ATruckBeyondTheLeadDoesNotStartThePlanner) {
  const double lead_x = kEgoX + 6.0;  // farther than d_ref: the truck closes up
  Grid beyond;  // truck i-2's body, 2.5 m ahead of the lead
  beyond.fill(lead_x + 2.5, lead_x + 3.1, -0.15, 0.15);
  Fixture f(true, 0.05);  // a 2 s horizon: this fixture's trajectory reaches past its lead
  for (int k = 0; k < 20; ++k) {
    const stack::StackOutputs out = f.step(f.inputs_behind(beyond.view, lead_x), /*drive=*/false);
    ASSERT_TRUE(out.planner.checked) << "step " << k;
    ASSERT_FALSE(out.planner.convoy_blocked) << "step " << k;
  }
  // Not vacuous: the convoy trajectory runs through it...
  const auto& lp = f.lp();
  const auto& X = f.truck->controller().solver().states();
  ASSERT_TRUE(control::trajectory_blocked(beyond.view, std::span<const State>(X.data(), X.size()), lp.length_m,
                                          lp.width_m, lp.wheelbase_m, lp.margin_m));
  // ...and the part short of the lead is what is checked.
  const std::size_t n = stack::states_short_of_lead(std::span<const State>(X.data(), X.size()),
                                                    State(lead_x, 0.0, 0.0, kSpeed));
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, X.size());
  for (std::size_t k = 0; k < n; ++k) EXPECT_LT(X[k](kPx), lead_x) << k;
  EXPECT_EQ(stack::states_short_of_lead(std::span<const State>(X.data(), X.size()), std::nullopt), X.size());
  // Between the truck and its lead: in the way.
  Grid between;
  between.fill(kEgoX + 1.5, kEgoX + 1.7, -0.1, 0.1);
  Fixture f2(true, 0.05);
  EXPECT_TRUE(f2.step(f2.inputs_behind(between.view, lead_x), false).planner.convoy_blocked);
}

// The free road a degraded follower keeps its gap to: the distance its rear axle can go
// along its path before its footprint (grown by the margin) touches an occupied cell.
TEST(StackPlanner, TheFreeRoadEndsWhereTheFootprintMeetsTheFirstObstacle) {
  Fixture f;
  const auto& lp = f.lp();
  Grid g;  // round x = 20; the path is the x axis
  g.fill(25.0, 25.5, -0.15, 0.15);  // a truck's rear 5 m ahead of the rear axle at 20
  const double front = 0.5 * lp.wheelbase_m + 0.5 * lp.length_m + lp.margin_m;
  const double free = stack::free_road_ahead(g.view, *f.path, kEgoX, lp);
  // Its first cell's centre is at 25.05; a cell counts half its diagonal early.
  EXPECT_NEAR(free, 25.05 - kEgoX - front - 0.5 * std::sqrt(2.0) * 0.1, 0.11);
  // An empty grid: free as far as the grid reaches (its inscribed circle, 10 m), less the body.
  Grid empty;
  const double far = stack::free_road_ahead(empty.view, *f.path, kEgoX, lp);
  EXPECT_GT(far, 10.0 - front - 0.2);
  EXPECT_LE(far, 10.0);
  // Beside the path: not in the way.
  Grid beside;
  beside.fill(25.0, 25.5, 0.8, 1.2);
  EXPECT_NEAR(stack::free_road_ahead(beside.view, *f.path, kEgoX, lp), far, 1e-9);
  // No grid, no arc length: not known.
  EXPECT_TRUE(std::isnan(stack::free_road_ahead(control::OccupancyView{}, *f.path, kEgoX, lp)));
  EXPECT_TRUE(std::isnan(stack::free_road_ahead(g.view, *f.path, control::kNaN, lp)));
}

// --- real time ------------------------------------------------------------------------

namespace {
void escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }
}  // namespace

TEST(StackPlannerRealtime, StepsWithThePlannerOnAllocateNothing) {
  if (!convoy::testing::AllocCounter::available()) GTEST_SKIP() << "sanitizer build replaces malloc";
  convoy::testing::AllocCounter counter;
  counter.start();
  auto p = std::make_unique<State>();
  escape(p.get());
  ASSERT_GE(counter.stop(), 1) << "the counter must see a deliberate allocation";

  Fixture f;
  const Grid box = box_grid();
  Grid wall;
  wall.fill(kEgoX + 1.5, kEgoX + 1.6, -10.0, 10.0);
  (void)f.step(f.inputs(box.view), false);  // warm-up
  int found = 0, braking = 0;
  counter.start();
  for (int k = 0; k < 200; ++k) {
    // The box, with a wall in between now and then (no path: brake, the follower reset).
    const bool at_wall = k % 50 >= 40;
    const stack::StackOutputs out = f.step(f.inputs(at_wall ? wall.view : box.view), /*drive=*/false);
    found += out.planner.active && out.planner.path_found ? 1 : 0;
    braking += out.planner.active && !out.planner.path_found ? 1 : 0;
  }
  const auto allocations = counter.stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(found, 160);
  EXPECT_EQ(braking, 40);
}
