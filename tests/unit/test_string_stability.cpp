// String stability as convoy-sim measures it (RunResult::string_gains): the leader's
// excitation found, the gains defined only with one, and the figures of the shipped
// string_stability scenario within what the two controllers do today.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "convoy/sim/report.hpp"
#include "convoy/sim/simulator.hpp"
#include "sim_params.hpp"

using namespace convoy;

namespace {

sim::SimParams params() { return convoy::testing::shipped_sim_params(); }

sim::Scenario string_scenario() {
  return sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/string_stability.yaml");
}

sim::RunResult run(const sim::Scenario& sc, int trucks, sim::ControllerKind c = sim::ControllerKind::kConvoy,
                   double speed = -1.0) {
  sim::RunOptions o;
  o.trucks = trucks;
  o.controller = c;
  o.speed = speed;
  return sim::run(sc, params(), o);
}

}  // namespace

TEST(StringStability, TheLeadersExcitationIsFoundAndEveryPairHasAGain) {
  const sim::RunResult r = run(string_scenario(), 5);
  EXPECT_NEAR(r.excitation_hz, 0.2, 0.01);       // the scenario's 0.2 Hz
  EXPECT_NEAR(r.excitation_amplitude, 1.0, 0.02);  // ...and +-1 m/s
  ASSERT_EQ(r.speed_gains.size(), 4u);   // trucks 1-2 .. 4-5
  ASSERT_EQ(r.string_gains.size(), 3u);  // gaps of trucks 2-3 .. 4-5
  for (double g : r.speed_gains) EXPECT_TRUE(std::isfinite(g) && g > 0.0) << g;
  for (double g : r.string_gains) EXPECT_TRUE(std::isfinite(g) && g > 0.0) << g;
  EXPECT_DOUBLE_EQ(r.string_gain_max, *std::max_element(r.string_gains.begin(), r.string_gains.end()));
  EXPECT_DOUBLE_EQ(r.speed_gain_max, *std::max_element(r.speed_gains.begin(), r.speed_gains.end()));
  EXPECT_GT(r.leader_amplitude_ratio, 0.3);
  EXPECT_LT(r.leader_amplitude_ratio, 1.2);
  const auto j = sim::to_json(r, false);
  EXPECT_EQ(j["string_gain_max"].get<double>(), r.string_gain_max);
  EXPECT_EQ(j["string_gains"].size(), 3u);
}

TEST(StringStability, WithoutExcitationTheGainsAreUndefinedAndNull) {
  const sim::RunResult r = run(string_scenario(), 5, sim::ControllerKind::kConvoy, 5.0);  // --speed: constant
  EXPECT_TRUE(r.string_gains.empty());
  EXPECT_TRUE(std::isnan(r.string_gain_max));
  EXPECT_TRUE(std::isnan(r.leader_amplitude_ratio));
  const auto j = sim::to_json(r, false);
  EXPECT_TRUE(j["string_gain_max"].is_null());
  EXPECT_TRUE(j["speed_gain_max"].is_null());
  EXPECT_TRUE(j["excitation_hz"].is_null());
}

TEST(StringStability, TheBaseControllersLeaderFollowsItsExcitationAndItsSpeedsFallAlongTheConvoy) {
  // The base controller tracks speed directly: a check of the measurement on a known case
  // (its speed amplitudes fall along the convoy, 0.95-0.96 per truck at 10 trucks).
  const sim::RunResult r = run(string_scenario(), 10, sim::ControllerKind::kBase);
  EXPECT_GT(r.leader_amplitude_ratio, 0.9);
  EXPECT_LT(r.speed_gain_max, 1.0);
  EXPECT_EQ(r.collisions, 0);
}
