// How the truck predicts a neighbour from its last report (app/stack, StackParams::
// stale_after_s): a fresh report is held at its speed and steering (the paper's
// prediction, unchanged); a stale one is not trusted that far: its steering is dropped,
// and a lead is taken to have braked at the deceleration limit since the report went stale.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "convoy/control/path_spec.hpp"
#include "convoy/stack/truck_stack.hpp"

namespace {

using namespace convoy;

struct Fixture {
  std::unique_ptr<control::Path> path = std::make_unique<control::Path>();
  stack::StackParams params;
  std::unique_ptr<stack::TruckStack<40>> truck;
  Fixture() {
    control::PathSpec spec;
    spec.kind = control::PathSpec::Kind::kLine;
    spec.length = 300.0;
    control::build_path(spec, *path);
    truck = std::make_unique<stack::TruckStack<40>>(params, path.get());
  }
  // The middle truck at x = 20 m, 8 m/s; a neighbour `ahead` m in front (or behind) with
  // steering 0.1 rad, reported `age` s ago.
  const control::ConvoyReferences<40>& step(double age, bool lead) {
    const double t = 10.0;
    stack::StackInputs in;
    in.ego = {t, 20.0, 0.0, 0.0, 8.0};
    in.lead_expected = true;
    in.target_speed = 8.0;
    stack::NeighbourState n;
    n.t_sample = t - age;
    n.px = lead ? 23.6 : 16.4;
    n.v = 8.0;
    n.steer = 0.1;
    stack::NeighbourState ahead = n;
    ahead.px = 23.6;
    ahead.steer = 0.0;
    in.lead = lead ? n : ahead;  // a follower needs its lead to solve at all
    if (!lead) in.follow = n;
    (void)truck->step(in, t);
    return truck->controller().references();
  }
};

constexpr double kWheelbase = 0.33;

}  // namespace

TEST(StaleNeighbours, AFreshReportIsHeldAtItsSpeedAndSteering) {
  Fixture f;
  ASSERT_LT(0.06, f.params.stale_after_s);
  const auto& r = f.step(0.06, true);
  ASSERT_TRUE(r.has_lead);
  // Brought to now along the circle its steering draws, at its speed, and held so.
  EXPECT_NEAR(r.lead_pred[0](control::kYaw), 8.0 * std::tan(0.1) / kWheelbase * 0.06, 1e-6);
  EXPECT_DOUBLE_EQ(r.lead_pred[0](control::kV), 8.0);
  EXPECT_DOUBLE_EQ(r.lead_pred[40](control::kV), 8.0);
  EXPECT_GT(r.lead_pred[40](control::kYaw), 1.0);  // 0.8 s more round the circle
}

TEST(StaleNeighbours, AStaleLeadIsTakenToBrakeAtTheLimitSinceItWentStaleAndGoesStraight) {
  Fixture f;
  const double stale = f.params.stale_after_s;
  const double decel = -f.params.controller.vehicle.accel_min;
  const double age = 0.3;
  const auto& r = f.step(age, true);
  ASSERT_TRUE(r.has_lead);
  const double braking = age - stale;
  EXPECT_NEAR(r.lead_pred[0](control::kV), 8.0 - decel * braking, 1e-9);
  EXPECT_NEAR(r.lead_pred[0](control::kPx), 23.6 + 8.0 * age - 0.5 * decel * braking * braking, 1e-9);
  EXPECT_DOUBLE_EQ(r.lead_pred[0](control::kYaw), 0.0);  // its 0.1 rad is not held
  EXPECT_DOUBLE_EQ(r.lead_pred[0](control::kPy), 0.0);
  // Over the horizon it goes on braking, down to a standstill and no further.
  const double dt = f.params.controller.dt;
  EXPECT_NEAR(r.lead_pred[5](control::kV), 8.0 - decel * (braking + 5 * dt), 1e-9);
  EXPECT_NEAR(r.lead_pred[40](control::kV), 8.0 - decel * (braking + 40 * dt), 1e-9);
  EXPECT_DOUBLE_EQ(r.lead_pred[40](control::kYaw), 0.0);
  // 1 s old: 2.6 m/s left now, standing within the horizon, and not reversing.
  const auto& older = f.step(1.0, true);
  EXPECT_NEAR(older.lead_pred[0](control::kV), 8.0 - decel * (1.0 - stale), 1e-9);
  EXPECT_DOUBLE_EQ(older.lead_pred[30](control::kV), 0.0);
  EXPECT_DOUBLE_EQ(older.lead_pred[40](control::kV), 0.0);
  EXPECT_NEAR(older.lead_pred[40](control::kPx), older.lead_pred[30](control::kPx), 1e-9);
  // A report so old that the lead would have stood long ago: standing where it would have stopped.
  const auto& old = f.step(4.0, true);
  EXPECT_DOUBLE_EQ(old.lead_pred[0](control::kV), 0.0);
  const double v_stale = 8.0;
  EXPECT_NEAR(old.lead_pred[0](control::kPx), 23.6 + 8.0 * stale + v_stale * v_stale / (2.0 * decel), 1e-9);
}

TEST(StaleNeighbours, AStaleFollowerGoesStraightAtItsSpeed) {
  Fixture f;
  const auto& r = f.step(0.3, false);
  ASSERT_TRUE(r.has_follow);
  EXPECT_DOUBLE_EQ(r.follow_pred[0](control::kV), 8.0);  // not braked: for us the worst follower does not slow
  EXPECT_NEAR(r.follow_pred[0](control::kPx), 16.4 + 8.0 * 0.3, 1e-9);
  EXPECT_DOUBLE_EQ(r.follow_pred[0](control::kYaw), 0.0);
  EXPECT_DOUBLE_EQ(r.follow_pred[40](control::kV), 8.0);
  EXPECT_DOUBLE_EQ(r.follow_pred[40](control::kYaw), 0.0);
}
