// convoy-launch's checker moves a truck it cannot hear by the model its motor controller
// follows when commands stop: the last speed and steering for the VESC's command
// timeout, then braking at the deceleration limit to a stand. Checked here against the
// model's definition and against the mock backend, whose simulated VESC and world are
// what a launched truck really drives.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "checker.hpp"
#include "convoy/hal/mock/mock_backend.hpp"

namespace {

using convoy::comms::TruthState;
using convoy::launch::ConvoyChecker;

constexpr double kWheelbase = 0.33, kDecel = 6.0;

TruthState state(double v, double steer) {
  TruthState s{};
  s.px = 1.0;
  s.py = 2.0;
  s.yaw = 0.3;
  s.speed = v;
  s.steer = steer;
  return s;
}

double moved(const TruthState& a, const TruthState& b) { return std::hypot(b.px - a.px, b.py - a.py); }

TEST(LaunchChecker, TheModelCoastsForTheTimeoutThenBrakesToAStand) {
  const TruthState s = state(6.0, 0.0);
  auto at = [&](double age) { return ConvoyChecker::follow_motor_controller(s, age, 0.1, kDecel, kWheelbase); };
  EXPECT_NEAR(moved(s, at(0.05)), 0.3, 1e-9);  // still coasting
  EXPECT_DOUBLE_EQ(at(0.05).speed, 6.0);
  EXPECT_NEAR(moved(s, at(0.1)), 0.6, 1e-9);
  EXPECT_NEAR(at(0.6).speed, 3.0, 1e-9);  // half a second of braking
  EXPECT_NEAR(moved(s, at(0.6)), 0.6 + 6.0 * 0.5 - 0.5 * 6.0 * 0.25, 1e-6);
  EXPECT_DOUBLE_EQ(at(5.0).speed, 0.0);
  EXPECT_NEAR(moved(s, at(5.0)), 0.6 + 36.0 / 12.0, 1e-6);  // and stands there
  EXPECT_NEAR(moved(s, at(3600.0)), 0.6 + 36.0 / 12.0, 1e-6);
  // Straight ahead along its yaw.
  EXPECT_NEAR(std::atan2(at(5.0).py - s.py, at(5.0).px - s.px), 0.3, 1e-12);
}

TEST(LaunchChecker, TheModelTurnsWithTheWheelsAndLeavesNonFiniteStatesAlone) {
  const TruthState s = state(4.0, 0.1);
  const TruthState m = ConvoyChecker::follow_motor_controller(s, 0.5, 1.0, kDecel, kWheelbase);
  EXPECT_NEAR(m.yaw - s.yaw, 2.0 * std::tan(0.1) / kWheelbase, 1e-9);  // 2 m of arc
  EXPECT_NEAR(moved(s, m), 2.0 * kWheelbase / std::tan(0.1) * std::sin(std::tan(0.1) / kWheelbase), 1e-3);  // the chord
  TruthState bad = s;
  bad.speed = NAN;
  const TruthState b = ConvoyChecker::follow_motor_controller(bad, 2.0, 0.1, kDecel, kWheelbase);
  EXPECT_DOUBLE_EQ(b.px, s.px);
  EXPECT_TRUE(std::isnan(b.speed));
}

// The mock truck driven at 5.9 m/s on a left curve, then no command at all: the model
// from the truth sampled at the last command is where the mock's world puts the truck,
// within a few centimetres, while it coasts, brakes and stands.
TEST(LaunchChecker, TheModelIsWhatTheMockTruckDrivesWhenItsCommandsStop) {
  for (const double timeout_ms : {100.0, 1000.0}) {
    convoy::hal::BackendConfig c;
    c.steer_max = 0.45;
    convoy::hal::SimulatedTruck t;
    t.world.seed = 3;
    t.start = {0.0, 0.0, 0.0, 5.9, 0.05};
    c.simulated = t;
    c.vesc.command_timeout_ms = timeout_ms;
    convoy::hal::mock::MockBackend b;
    ASSERT_EQ(b.configure(c), convoy::hal::ReturnType::kOk);
    for (int k = 0; k < 300; ++k) {  // 1.5 s: speed and wheels settled
      ASSERT_EQ(b.motor().command_speed(5.9), convoy::hal::HalStatus::kOk);
      ASSERT_EQ(b.steering().command_angle(0.05), convoy::hal::HalStatus::kOk);
      b.step_world();
    }
    convoy::hal::GroundTruth g{};
    ASSERT_TRUE(b.truth(g));
    TruthState last{};
    last.px = g.px;
    last.py = g.py;
    last.yaw = g.yaw;
    last.speed = g.v;
    last.steer = g.steer;
    double worst = 0.0;
    for (int k = 1; k <= 600; ++k) {  // 3 s of silence
      b.step_world();
      ASSERT_TRUE(b.truth(g));
      const TruthState m = ConvoyChecker::follow_motor_controller(last, k * 0.005, timeout_ms * 1e-3, kDecel, kWheelbase);
      worst = std::max(worst, std::hypot(m.px - g.px, m.py - g.py));
    }
    EXPECT_LT(g.v, 0.01) << timeout_ms;
    EXPECT_LT(worst, 0.1) << timeout_ms << " ms: the model is " << worst << " m from the mock's truth";
  }
}

}  // namespace

namespace {

// The checker fed by hand: truck 1 stands, truck 2 comes at it at 6 m/s and falls
// silent 3 m behind it (its footprint gap about 2.4 m). With a 1 s timeout its model
// coasts 6 m: the checker counts the contact (marked modelled) instead of leaving the
// truck out, measures the gap during the silence, and when truck 2 is heard again
// records how far the model was from the sample.
TEST(LaunchChecker, ASilentTruckStaysInTheChecksAndItsContactIsCounted) {
  convoy::launch::SimWorld world(std::string(CONVOY_CONFIG_DIR) + "/scenarios/straight.yaml");
  convoy::launch::CheckerParams p;
  p.trucks = 2;
  p.wheelbase_m = kWheelbase;
  p.k_min_gap = 1.0;
  p.lambda1 = 0.2;
  p.metrics_until = 0.0;
  p.command_timeout_s = 1.0;
  ConvoyChecker checker(world, p);
  const std::int64_t t0 = 1'000'000'000'000'000'000;  // CLOCK_REALTIME at launch time 0
  auto sample = [&](int truck, double t, double x, double v) {
    TruthState s{};
    s.truck = static_cast<std::uint8_t>(truck);
    s.sample_time_ns = t0 + static_cast<std::int64_t>(t * 1e9);
    s.px = x;
    s.speed = v;
    return s;
  };
  auto at = [&](double t) { return t0 + static_cast<std::int64_t>(t * 1e9); };
  // Heard every 20 ms until 1 s.
  for (double t = 0.0; t <= 1.0 + 1e-9; t += 0.02) {
    const TruthState s[2] = {sample(1, t, 10.0, 0.0), sample(2, t, 1.0 + 6.0 * t, 6.0)};
    checker.look_at(s, 2, at(t + 0.005), t + 0.005);
  }
  EXPECT_EQ(checker.summary().collisions, 0);
  // Truck 2 silent from 1 s; truck 1 still heard.
  for (double t = 1.02; t <= 2.0 + 1e-9; t += 0.02) {
    const TruthState s = sample(1, t, 10.0, 0.0);
    checker.look_at(&s, 1, at(t + 0.005), t + 0.005);
  }
  auto mid = checker.summary();
  EXPECT_EQ(mid.collisions, 1);
  ASSERT_EQ(mid.collision_log.size(), 1u);
  EXPECT_NE(mid.collision_log[0].find("trucks 1-2 (modelled: truck 2 silent)"), std::string::npos) << mid.collision_log[0];
  ASSERT_EQ(mid.silences.size(), 1u);
  EXPECT_EQ(mid.silences[0].truck, 2);
  EXPECT_NEAR(mid.silences[0].from_s, 1.0, 1e-6);
  EXPECT_FALSE(mid.silences[0].to_s.has_value());
  ASSERT_TRUE(mid.silences[0].min_gap_m.has_value());
  EXPECT_DOUBLE_EQ(*mid.silences[0].min_gap_m, 0.0);
  // Heard again: a sample dated within the silence (its world catching up), 0.5 m off
  // the model, then a live one.
  const double model_x_at_1_5 = 7.0 + 3.0;  // 6 m/s for 0.5 s past the sample at 1 s
  TruthState late[2] = {sample(2, 1.5, model_x_at_1_5 - 0.5, 6.0), sample(1, 2.02, 10.0, 0.0)};
  checker.look_at(late, 2, at(2.025), 2.025);
  // The model at 2.03 s: 1 s of coasting to 13 m, then 30 ms of braking: 13.177 m.
  TruthState live[2] = {sample(2, 2.03, 13.177 - 0.1, 5.8), sample(1, 2.04, 10.0, 0.0)};
  checker.look_at(live, 2, at(2.045), 2.045);
  const auto end = checker.summary();
  ASSERT_EQ(end.silences.size(), 1u);
  ASSERT_TRUE(end.silences[0].to_s.has_value());
  EXPECT_NEAR(*end.silences[0].to_s, 2.03, 1e-6);
  EXPECT_EQ(end.silences[0].samples_compared, 2);
  ASSERT_TRUE(end.silences[0].model_error_m.has_value());
  EXPECT_NEAR(*end.silences[0].model_error_m, 0.5, 1e-3);  // the largest: the sample at 1.5 s
  ASSERT_TRUE(end.silent_model_error_m.has_value());
  EXPECT_NEAR(*end.silent_model_error_m, 0.5, 1e-3);
}

}  // namespace

namespace {

// The launcher itself stopped for 0.3 s (the whole host did): on its first look after,
// every sample is old for that reason alone, and no silence begins.
TEST(LaunchChecker, ALookAfterTheCheckerItselfStoodStillOpensNoSilence) {
  convoy::launch::SimWorld world(std::string(CONVOY_CONFIG_DIR) + "/scenarios/straight.yaml");
  convoy::launch::CheckerParams p;
  p.trucks = 2;
  p.wheelbase_m = kWheelbase;
  p.command_timeout_s = 0.1;
  ConvoyChecker checker(world, p);
  const std::int64_t t0 = 1'000'000'000'000'000'000;
  auto at = [&](double t) { return t0 + static_cast<std::int64_t>(t * 1e9); };
  auto both = [&](double t) {
    std::array<TruthState, 2> s{};
    for (int i = 0; i < 2; ++i) {
      s[static_cast<std::size_t>(i)].truck = static_cast<std::uint8_t>(i + 1);
      s[static_cast<std::size_t>(i)].sample_time_ns = at(t);
      s[static_cast<std::size_t>(i)].px = 5.0 * i;
    }
    return s;
  };
  for (double t = 0.0; t <= 1.0 + 1e-9; t += 0.02) checker.look_at(both(t).data(), 2, at(t + 0.005), t + 0.005);
  checker.look_at(nullptr, 0, at(1.3), 1.3);  // the first look after the stop, nothing new yet
  checker.look_at(both(1.31).data(), 2, at(1.315), 1.315);
  EXPECT_TRUE(checker.summary().silences.empty());
  // A silence while the checker keeps looking is one, of course.
  for (double t = 1.32; t <= 1.6; t += 0.02) checker.look_at(nullptr, 0, at(t), t);
  EXPECT_EQ(checker.summary().silences.size(), 2u);
}

}  // namespace
