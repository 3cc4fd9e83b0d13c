// The lock-step simulator: determinism, and the convoy holding together.
#include <algorithm>

#include <gtest/gtest.h>

#include "convoy/config/controller_config.hpp"
#include "convoy/sim/report.hpp"
#include "convoy/sim/simulator.hpp"

using namespace convoy;

namespace {

sim::SimParams params() {
  sim::SimParams p;
  p.controller = config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  p.base.min_gap = p.controller.gains.k_min_gap;
  p.base.headway = p.controller.gains.lambda1;
  return p;
}

sim::Scenario scenario(const char* name, double duration) {
  sim::Scenario s = sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/" + name);
  s.duration_s = duration;
  return s;
}

}  // namespace

TEST(Simulator, SameSeedGivesByteIdenticalJson) {
  const auto sc = scenario("infinity.yaml", 8.0);
  sim::RunOptions o;
  o.seed = 7;
  const std::string a = sim::to_json(sim::run(sc, params(), o), false).dump();
  const std::string b = sim::to_json(sim::run(sc, params(), o), false).dump();
  EXPECT_EQ(a, b);
  o.seed = 8;
  const std::string c = sim::to_json(sim::run(sc, params(), o), false).dump();
  EXPECT_NE(a, c);
}

TEST(Simulator, ConvoyHoldsItsGapOnTheInfinityLoopWithoutCollision) {
  const auto sc = scenario("infinity.yaml", 30.0);
  sim::RunOptions o;
  const sim::RunResult r = sim::run(sc, params(), o);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.fallbacks, 0);
  EXPECT_LT(r.em2_mean, 0.5);
  EXPECT_GT(r.min_gap_m, 1.0);
  EXPECT_GT(r.mean_speed, 0.9 * sc.target_speed * (30.0 - 3.0) / 30.0);
}

TEST(Simulator, ConvoyHoldsTogetherAtEightMetresPerSecondOnTheInfinityLoop) {
  const auto sc = scenario("infinity.yaml", 40.0);
  sim::RunOptions o;
  o.speed = 8.0;
  const sim::RunResult r = sim::run(sc, params(), o);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_LT(r.em1_mean, 0.2);
  EXPECT_LT(r.em2_mean, 0.5);
  EXPECT_GT(r.mean_speed, 7.0);  // includes the start from standstill
  EXPECT_GE(r.settle_time_s, 0.0);
}

TEST(Simulator, StuckLeaderStopsTheConvoyWithoutCollision) {
  const auto sc = scenario("tunnel.yaml", 12.0);
  sim::RunOptions o;
  o.record = true;
  const sim::RunResult r = sim::run(sc, params(), o);
  EXPECT_EQ(r.collisions, 0);
  // While the first truck is held, the others wait behind it.
  const auto& last = r.series[2];
  const auto at = [&](double t) { return last[static_cast<std::size_t>(t / 0.02) - 1]; };
  EXPECT_LT(at(7.5).v, 0.3);
  EXPECT_GT(at(11.5).v, 1.0);  // and move again once it is released
}

// vehicle.speed_max is the one speed limit: a leader asked for it reaches it (a hidden
// setpoint cap below it once held the truck at 9 m/s), and a lower speed_max caps v_t.
TEST(Simulator, LeaderReachesVehicleSpeedMaxAndNeverExceedsIt) {
  const auto sc = scenario("straight.yaml", 20.0);
  for (const auto kind : {sim::ControllerKind::kConvoy, sim::ControllerKind::kBase})
  for (const double speed_max : {10.0, 7.0}) {
    SCOPED_TRACE(sim::to_string(kind));
    sim::SimParams p = params();
    p.controller.vehicle.speed_max = speed_max;
    sim::RunOptions o;
    o.controller = kind;
    o.trucks = 1;
    o.speed = 10.0;
    o.record = true;
    const sim::RunResult r = sim::run(sc, p, o);
    ASSERT_FALSE(r.series.empty());
    const auto& lead = r.series[0];
    double v_max = 0.0, cmd_max = 0.0;
    for (const auto& s : lead) {
      v_max = std::max(v_max, s.v);
      cmd_max = std::max(cmd_max, s.cmd_speed);
    }
    EXPECT_LE(cmd_max, speed_max + 1e-9) << "speed_max " << speed_max;
    EXPECT_NEAR(lead.back().v, speed_max, 0.1) << "speed_max " << speed_max;
    EXPECT_LT(v_max, speed_max + 0.1) << "speed_max " << speed_max;
  }
}
