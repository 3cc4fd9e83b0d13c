// Algorithm 1 in the lock-step simulator: the environments where the local planner
// matters (config/scenarios/column_room_blocked.yaml, corridor_debris.yaml,
// corridor_stop_and_wait.yaml), each run with the planner on and off, so that the tests
// show the planner is what avoids the obstacles.
#include <string>

#include <gtest/gtest.h>

#include "convoy/sim/simulator.hpp"
#include "sim_params.hpp"

using namespace convoy;

namespace {

sim::SimParams params(bool planner) {
  sim::SimParams p = convoy::testing::shipped_sim_params();
  p.controller.planner.enabled = planner;
  return p;
}

sim::RunResult run(const char* name, double duration, bool planner, bool record = false) {
  sim::Scenario s = sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/" + name);
  s.duration_s = duration;
  sim::RunOptions o;
  o.record = record;
  return sim::run(s, params(planner), o);
}

std::string log(const sim::RunResult& r) {
  std::string s;
  for (const auto& c : r.collision_log) s += c + "; ";
  return s;
}

}  // namespace

// The column room with a column and three crates on the waypoint path, one lap and a bit.
TEST(SimPlanner, ColumnRoomBlockedThePlannerTakesEveryTruckRoundWithoutCollision) {
  const sim::RunResult on = run("column_room_blocked.yaml", 30.0, true);
  EXPECT_EQ(on.collisions, 0) << log(on);
  EXPECT_GT(on.planner_s, 1.0);
  EXPECT_GE(on.planner_switches, 3);  // every truck met an obstacle at least once
  EXPECT_GT(on.min_gap_m, 0.5);
  EXPECT_GT(on.mean_speed, 3.0);      // through, not stopped in front of the first crate
  EXPECT_EQ(on.nonfinite_commands, 0u);
  for (stack::RunMode m : on.final_modes) {
    EXPECT_TRUE(m == stack::RunMode::kConvoy || m == stack::RunMode::kPlanner) << stack::to_string(m);
  }
  const sim::RunResult off = run("column_room_blocked.yaml", 30.0, false);
  EXPECT_GT(off.collisions, 0);  // the path runs through the obstacles
  EXPECT_EQ(off.planner_s, 0.0);
}

// The corridor with debris on the centre line and a 0.9 m doorway.
TEST(SimPlanner, CorridorDebrisThePlannerTakesEveryTruckRoundWithoutCollision) {
  const sim::RunResult on = run("corridor_debris.yaml", 25.0, true);
  EXPECT_EQ(on.collisions, 0) << log(on);
  EXPECT_GT(on.planner_s, 1.0);
  EXPECT_GE(on.planner_switches, 3);
  EXPECT_GT(on.min_gap_m, 0.5);
  EXPECT_GT(on.mean_speed, 3.0);      // through (5 m/s asked; a convoy stuck at the debris averages under 1)
  const sim::RunResult off = run("corridor_debris.yaml", 25.0, false);
  EXPECT_GT(off.collisions, 0);
}

// A 0.5 m doorway that no truck fits through with the planner's margins: no path is free,
// the leader brakes within its free path and waits before it, the followers close up and
// wait behind. Nothing is touched, and nothing moves at the end.
TEST(SimPlanner, NoFreePathTheConvoyStopsBeforeTheDoorwayAndWaits) {
  const sim::RunResult r = run("corridor_stop_and_wait.yaml", 20.0, true, true);
  EXPECT_EQ(r.collisions, 0) << log(r);
  EXPECT_GT(r.planner_stops, 0);
  ASSERT_EQ(r.series.size(), 3u);
  for (std::size_t i = 0; i < r.series.size(); ++i) {
    ASSERT_FALSE(r.series[i].empty());
    EXPECT_LT(r.series[i].back().v, sim::kStoppedSpeed) << "truck " << i + 1;
  }
  // The leader's front (rear axle + 0.45 m) stands before the doorway's wall at x = 40.
  EXPECT_LT(r.series[0].back().px + 0.45, 40.0);
  EXPECT_GT(r.series[0].back().px, 36.0);  // ...close to it: it drove as far as was free
  EXPECT_EQ(r.final_modes[0], stack::RunMode::kPlanner);  // still waiting for a free path
  // Without the planner the leader drives into the doorway.
  const sim::RunResult off = run("corridor_stop_and_wait.yaml", 20.0, false);
  EXPECT_GT(off.collisions, 0);
}

// Nothing on the road: the infinity loop with every truck's LiDAR, perception and planner
// in the loop. Truck 3 sees truck 1 (only its neighbours are masked) where its own convoy
// trajectory would be a horizon on; that is not an obstacle in its way. Before the check
// stopped at the lead, truck 3 entered PLANNER 31 times a minute, e_m1 0.070 m against
// 0.013 without the LiDAR.
TEST(SimPlanner, AnEmptyLoopWithTheLidarOnIsDrivenByTheConvoyController) {
  sim::Scenario s = sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/infinity.yaml");
  s.lidar = true;
  s.duration_s = 30.0;
  const sim::RunResult r = sim::run(s, params(true), sim::RunOptions{});
  EXPECT_EQ(r.collisions, 0) << log(r);
  EXPECT_GT(r.perception.scans, 0u);
  EXPECT_LE(r.planner_switches, 3);
  EXPECT_LT(r.planner_s, 1.0);
  EXPECT_LT(r.em1_mean, 0.03);
}
