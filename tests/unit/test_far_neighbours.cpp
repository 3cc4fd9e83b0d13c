// A neighbour far from where the convoy wants it (a follower that stopped while cut off
// and has just come back, or a lead far ahead after a rejoin) must make a truck wait or
// catch up along its path, never leave the path toward it. Closed loop: the convoy
// controller drives its own kinematic model on a 20 m radius circle (the infinity loop's).
#include <algorithm>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "circle_path.hpp"
#include "convoy/config/controller_config.hpp"
#include "convoy/control/convoy_controller.hpp"

using namespace convoy::control;

namespace {

using convoy::testing::on_circle;
using convoy::testing::circle_path;

struct Trace {
  double max_lateral = 0.0;   // [m] off the path
  double max_speed = 0.0;     // [m/s]
  double min_ds = 0.0;        // most negative step of the arc length [m]: < 0 is driving back
  double final_speed = 0.0;
  double final_s = 0.0;
};

// Runs the controller for `seconds`; lead and follow are scripted along the path at their
// speed (lead_s0 / follow_s0 NaN: no such neighbour).
template <int N>
Trace drive_n(double ego_s0, double ego_v0, double lead_s0, double lead_v, double follow_s0, double follow_v,
            double v_t, double seconds) {
  ControllerParams p = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  p.horizon = N;
  auto path = circle_path(3000);  // 300 m, within Path::kCapacity
  auto c = std::make_unique<ConvoyController<N>>(p);
  const BicycleModel plant(p.vehicle, p.dt);
  State x = on_circle(*path, ego_s0, ego_v0, p.vehicle.wheelbase_m).x;
  Trace tr;
  double s_prev = ego_s0, s_hint = ego_s0;
  const int steps = static_cast<int>(std::lround(seconds / p.dt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * p.dt;
    ConvoyInputs in;
    in.ego = x;
    in.ego_s_hint = s_hint;
    in.target_speed = v_t;
    if (std::isfinite(lead_s0)) in.lead = on_circle(*path, lead_s0 + lead_v * t, lead_v, p.vehicle.wheelbase_m);
    if (std::isfinite(follow_s0)) in.follow = on_circle(*path, follow_s0 + follow_v * t, follow_v, p.vehicle.wheelbase_m);
    const ControllerOutput out = c->solve(*path, in);
    x = plant.step(x, out.u);
    x(kV) = std::max(0.0, x(kV));
    const PathProjection pr = path->project(x.head<2>(), s_hint, 15.0);
    s_hint = pr.s;
    tr.max_lateral = std::max(tr.max_lateral, std::abs(pr.lateral));
    tr.max_speed = std::max(tr.max_speed, x(kV));
    tr.min_ds = std::min(tr.min_ds, pr.s - s_prev);
    s_prev = pr.s;
  }
  tr.final_speed = x(kV);
  tr.final_s = s_prev;
  return tr;
}

// Every horizon the config allows (control.horizon 20, 40 or 80).
template <typename F>
void for_each_horizon(F f) {
  {
    SCOPED_TRACE("horizon 20");
    f(&drive_n<20>);
  }
  {
    SCOPED_TRACE("horizon 40");
    f(&drive_n<40>);
  }
  {
    SCOPED_TRACE("horizon 80");
    f(&drive_n<80>);
  }
}

constexpr double kNone = kNaN;

}  // namespace

// The middle truck after a cut: its lead drives on close ahead, its follower stopped 25 m
// behind and is heard again. It may slow down; it may not turn back toward the follower.
TEST(FarNeighbours, AMiddleTruckDoesNotTurnBackTowardAFollowerFarBehind) {
  for_each_horizon([](auto drive) {
    const Trace tr = drive(100.0, 6.0, 103.2, 6.0, 75.0, 0.0, 6.0, 4.0);
    EXPECT_LT(tr.max_lateral, 0.5);
    EXPECT_GE(tr.min_ds, -0.01);  // mm: the model step overshooting v = 0 when it brakes to a stop
    EXPECT_LT(tr.max_speed, 6.5);
  });
}

// Truck 1 with a follower stopped far behind: the paper's tunnel case, it waits for it.
TEST(FarNeighbours, TheFirstTruckWaitsOnItsPathForAFollowerFarBehind) {
  for_each_horizon([](auto drive) {
    const Trace tr = drive(100.0, 6.0, kNone, 0.0, 75.0, 0.0, 6.0, 5.0);
    EXPECT_LT(tr.max_lateral, 0.5);
    EXPECT_GE(tr.min_ds, -0.01);  // mm: the model step overshooting v = 0 when it brakes to a stop
    EXPECT_LT(tr.max_speed, 6.5);
    EXPECT_LT(tr.final_speed, 0.5);
  });
}

// The last truck after a cut: its lead is 25 m ahead at v_t. It catches up along the path,
// faster than v_t, without cutting across the circle toward the lead.
TEST(FarNeighbours, ATruckFarBehindItsLeadCatchesUpAlongThePath) {
  for_each_horizon([](auto drive) {
    const double lead_s0 = 125.0, seconds = 10.0;
    const Trace tr = drive(100.0, 0.0, lead_s0, 6.0, kNone, 0.0, 6.0, seconds);
    EXPECT_LT(tr.max_lateral, 0.6);  // 0.33 / 0.43 / 0.50 m at horizon 20 / 40 / 80; unclamped 6.6-7.5 m
    EXPECT_GE(tr.min_ds, -0.01);  // mm: the model step overshooting v = 0 when it brakes to a stop
    const double gap_end = lead_s0 + 6.0 * seconds - tr.final_s;
    EXPECT_LT(gap_end, 10.0);  // closed most of the 25 m
  });
}
