// The path-following iLQR of Algorithm 1 (control/path_follower.hpp) in closed loop with
// the bicycle model: it converges onto a straight path it starts beside, holds an arc
// of the local planner's set, reaches and holds the commanded speed, stops at speed 0,
// and brakes, with finite controls, on every input it cannot use.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "convoy/control/bicycle_model.hpp"
#include "convoy/control/convoy_controller.hpp"
#include "convoy/control/local_planner.hpp"
#include "convoy/control/path_follower.hpp"

namespace {

using namespace convoy::control;

constexpr int kN = 40;
constexpr double kSpacing = 0.1;  // the path set's sample spacing [m]

struct Loop {
  ControllerParams params{};
  PathFollower<kN> follower{params.vehicle, params.dt, params.planner, params.gains.r, params.fallback_decel};
  BicycleModel plant{params.vehicle, params.dt};
};

// The part of a fixed world path from its sample nearest the truck on, as the planner
// hands the follower a path that starts at the truck.
std::span<const State> from_nearest(const std::vector<State>& path, const State& x) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const double d = std::hypot(path[i](kPx) - x(kPx), path[i](kPy) - x(kPy));
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return std::span<const State>(path).subspan(best);
}

// A straight world path along +x at y = `y`, from x = 0, `length` m long.
std::vector<State> line(double y, double length) {
  std::vector<State> out;
  for (double s = 0.0; s <= length + 1e-9; s += kSpacing) out.push_back(State(s, y, 0.0, 1.0));
  return out;
}

bool finite(const Control& u) { return std::isfinite(u(kAccel)) && std::isfinite(u(kSteer)); }

}  // namespace

TEST(PathFollower, ConvergesOntoAStraightPathBesideItAndReachesTheSpeed) {
  Loop l;
  const std::vector<State> path = line(0.3, 20.0);
  State x(0.0, 0.0, 0.0, 1.0);
  double max_abs_steer = 0.0;
  int from_solver = 0;
  const int steps = 150;  // 3 s
  for (int k = 0; k < steps; ++k) {
    const FollowOutput o = l.follower.solve(x, from_nearest(path, x), kSpacing, 2.0);
    ASSERT_TRUE(finite(o.u)) << "step " << k;
    from_solver += o.u_from_solver ? 1 : 0;
    max_abs_steer = std::max(max_abs_steer, std::abs(o.u(kSteer)));
    x = l.plant.step(x, o.u);
  }
  EXPECT_EQ(from_solver, steps);
  EXPECT_LT(std::abs(x(kPy) - 0.3), 0.05) << "lateral error after 3 s";
  EXPECT_LT(std::abs(x(kYaw)), 0.05);
  EXPECT_NEAR(x(kV), 2.0, 0.2);
  EXPECT_GT(max_abs_steer, 0.01);  // it steered toward the path
  EXPECT_LE(max_abs_steer, l.params.vehicle.steer_max + 1e-12);
}

namespace {

// Closed loop along the arc of the path set whose two segments both steer `steer` [rad]
// (a circle), put into the world at a start pose, at `speed` [m/s] for 3 m of its 4 m.
// Returns the worst distance from the circle [m].
double arc_error(double steer, double speed, const Control& r) {
  ControllerParams params{};
  PathFollower<kN> follower(params.vehicle, params.dt, params.planner, r, params.fallback_decel);
  const BicycleModel plant(params.vehicle, params.dt);
  const LocalPlannerParams lp = params.planner.paths;
  LocalPathSet set(lp);
  int arc = -1;
  for (int i = 0; i < set.size(); ++i) {
    if (set.first_steer(i) == steer && set.second_steer(i) == steer) arc = i;
  }
  EXPECT_GE(arc, 0) << "no arc of steering " << steer;
  if (arc < 0) return INFINITY;
  const double radius = lp.wheelbase_m / std::tan(steer);
  const State start(3.0, -2.0, 0.5, speed);
  std::vector<State> world(static_cast<std::size_t>(set.samples_per_path()));
  EXPECT_EQ(path_to_world(set.path(arc), start, world), world.size());
  // The circle's centre: radius to the left of the start.
  const double cx = start(kPx) - radius * std::sin(start(kYaw)), cy = start(kPy) + radius * std::cos(start(kYaw));
  State x = start;
  double worst = 0.0, travelled = 0.0;
  for (int steps = 0; travelled < 3.0 && steps < 200; ++steps) {
    const FollowOutput o = follower.solve(x, from_nearest(world, x), lp.sample_spacing_m, speed);
    EXPECT_TRUE(o.u_from_solver) << "step " << steps;
    const State next = plant.step(x, o.u);
    travelled += std::hypot(next(kPx) - x(kPx), next(kPy) - x(kPy));
    x = next;
    worst = std::max(worst, std::abs(std::hypot(x(kPx) - cx, x(kPy) - cy) - radius));
  }
  EXPECT_GE(travelled, 3.0);
  EXPECT_NEAR(x(kV), speed, 0.2);
  return worst;
}

}  // namespace

// A heavy steering weight on the absolute angle: the convoy controller's R when these
// cases were written (steering 20; it is 40 now, for the tight turns). The path follower
// runs its own planner.r_path; these cases show why.
const Control kHeavyR(0.1, 20.0);

TEST(PathFollower, HoldsTheArcsOfThePathSetAtSpeed) {
  const ControllerParams params{};
  for (const double steer : {0.125, 0.25}) {
    EXPECT_LT(arc_error(steer, 4.0, kHeavyR), 0.05) << "steer " << steer;
  }
  // With a light steering weight the follower holds them at walking pace too (the weight,
  // not the references, is what the disabled test below is about).
  const Control light(params.gains.r(0), 1.0);
  for (const double steer : {0.125, 0.25}) EXPECT_LT(arc_error(steer, 1.5, light), 0.05) << "steer " << steer;
}

// With the heavy R (steering 20, on the absolute angle) the follower settled
// outside a constant arc: at 1.5 m/s 0.17 m on the 0.125 rad arc and 0.23 m on the 0.25 rad
// one, more than the 0.1 m margin the path was checked free with, and the planner drives
// slowly near obstacles, exactly there. Its own r_path (steering 1) holds them.
TEST(PathFollower, HoldsTheArcsOfThePathSetAtLowSpeedWithinTheMargin) {
  const ControllerParams params{};
  for (const double steer : {0.125, 0.25}) {
    EXPECT_LT(arc_error(steer, 1.5, params.planner.r_path), params.planner.paths.margin_m) << "steer " << steer;
    EXPECT_GT(arc_error(steer, 1.5, kHeavyR), params.planner.paths.margin_m) << "steer " << steer;
  }
}

TEST(PathFollower, SpeedZeroBringsTheTruckToAStand) {
  Loop l;
  const std::vector<State> path = line(0.0, 20.0);
  State x(0.0, 0.0, 0.0, 2.0);
  for (int k = 0; k < 100; ++k) {  // 2 s; at the limit it stands after 0.33 s
    const FollowOutput o = l.follower.solve(x, from_nearest(path, x), kSpacing, 0.0);
    ASSERT_TRUE(finite(o.u)) << "step " << k;
    ASSERT_TRUE(o.u_from_solver) << "step " << k;
    const State next = l.plant.step(x, o.u);
    if (x(kV) > 0.05) {
      EXPECT_LE(next(kV), x(kV) + 1e-9) << "step " << k;  // never speeds up while moving
    }
    x = next;
    ASSERT_GT(x(kV), -0.05) << "step " << k;  // nor backs up
  }
  EXPECT_LT(std::abs(x(kV)), 0.05);
  // Within the distance braking at the limit needs and a little: it stopped, not crept on.
  EXPECT_LT(x(kPx), 2.0 * 2.0 / (2.0 * -l.params.vehicle.accel_min) + 1.0);
  EXPECT_LT(std::abs(x(kPy)), 0.05);
}

TEST(PathFollower, InvalidInputsBrakeWithFiniteControlsAndTheSteeringHeld) {
  Loop l;
  const std::vector<State> path = line(0.5, 20.0);
  State x(0.0, 0.0, 0.0, 2.0);
  // A few good periods first, steering toward the path: the held steering is not 0.
  FollowOutput good;
  for (int k = 0; k < 5; ++k) {
    good = l.follower.solve(x, from_nearest(path, x), kSpacing, 2.0);
    ASSERT_TRUE(good.u_from_solver);
    x = l.plant.step(x, good.u);
  }
  ASSERT_GT(good.u(kSteer), 0.01);
  const double held = good.u(kSteer);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<State> nan_path = path;
  nan_path[7](kPy) = nan;
  std::vector<State> inf_path = path;
  inf_path[3](kYaw) = std::numeric_limits<double>::infinity();
  const std::vector<State> empty;
  State nan_ego = x;
  nan_ego(kPx) = nan;
  State nan_speed_ego = x;
  nan_speed_ego(kV) = nan;
  struct Case {
    const char* name;
    State ego;
    std::span<const State> path;
    double spacing;
    double speed;
  };
  const Case cases[] = {
      {"NaN ego", nan_ego, from_nearest(path, x), kSpacing, 2.0},
      {"NaN ego speed", nan_speed_ego, from_nearest(path, x), kSpacing, 2.0},
      {"empty path", x, std::span<const State>(empty), kSpacing, 2.0},
      {"NaN in the path", x, std::span<const State>(nan_path), kSpacing, 2.0},
      {"inf in the path", x, std::span<const State>(inf_path), kSpacing, 2.0},
      {"negative speed", x, from_nearest(path, x), kSpacing, -1.0},
      {"NaN speed", x, from_nearest(path, x), kSpacing, nan},
      {"inf speed", x, from_nearest(path, x), kSpacing, std::numeric_limits<double>::infinity()},
      {"zero spacing", x, from_nearest(path, x), 0.0, 2.0},
      {"NaN spacing", x, from_nearest(path, x), nan, 2.0},
  };
  for (const Case& c : cases) {
    const FollowOutput o = l.follower.solve(c.ego, c.path, c.spacing, c.speed);
    EXPECT_FALSE(o.u_from_solver) << c.name;
    EXPECT_EQ(o.solve.status, SolveStatus::kInvalidInput) << c.name;
    ASSERT_TRUE(finite(o.u)) << c.name;
    EXPECT_LT(o.u(kAccel), 0.0) << c.name << ": brakes";
    EXPECT_GE(o.u(kAccel), l.params.vehicle.accel_min) << c.name;
    EXPECT_DOUBLE_EQ(o.u(kSteer), held) << c.name << ": steering held";
  }
  // ...and it solves again once the input is good.
  const FollowOutput back = l.follower.solve(x, from_nearest(path, x), kSpacing, 2.0);
  EXPECT_TRUE(back.u_from_solver);
  EXPECT_TRUE(finite(back.u));
}

// A follower that never solved holds a steering of 0 when it brakes.
TEST(PathFollower, ANeverSolvedFollowerBrakesStraight) {
  Loop l;
  const std::vector<State> path = line(0.0, 5.0);
  const FollowOutput o = l.follower.solve(State(0.0, 0.0, 0.0, 1.0), std::span<const State>(path), kSpacing, -2.0);
  EXPECT_FALSE(o.u_from_solver);
  EXPECT_DOUBLE_EQ(o.u(kAccel), -l.params.fallback_decel);
  EXPECT_DOUBLE_EQ(o.u(kSteer), 0.0);
}
