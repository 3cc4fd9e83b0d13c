// The station's commands to truck 1: taken whole within the truck's limits, or refused
// whole by reason; the forged commands of the security issue are cases.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "convoy/comms/station_check.hpp"

namespace {

using convoy::comms::CommandLimits;
using convoy::comms::CommandReject;
using convoy::comms::StationCheck;
using Waypoints = std::vector<std::pair<double, double>>;

constexpr std::int64_t kS = 1'000'000'000;

class Check : public ::testing::Test {
 protected:
  StationCheck check{7, CommandLimits{}};
  std::int64_t now = 100 * kS;
  // One command a second later than the last (well inside the rate limit).
  std::optional<CommandReject> send(std::uint8_t kind, double speed, double steer, const Waypoints& w = {}) {
    now += kS;
    return check.check(7, kind, speed, steer, w, now);
  }
};

TEST_F(Check, TakesCommandsWithinTheTrucksLimits) {
  EXPECT_FALSE(send(0, 4.0, 0.0));
  EXPECT_FALSE(send(0, 10.0, 0.0)) << "speed_max itself";
  EXPECT_FALSE(send(1, 3.0, 0.45)) << "full steer for the joystick";
  EXPECT_FALSE(send(0, 4.0, 3.0)) << "a speed command's steer is not used";
  EXPECT_FALSE(send(0, 4.0, 0.0, {{0, 0}, {10, 0}, {20, 5}, {30, 5}}));
  EXPECT_EQ(check.rejected_total(), 0u);
}

TEST_F(Check, RefusesEachImplausibleCommandByReason) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    CommandReject why;
    std::uint8_t kind;
    double speed, steer;
    Waypoints w;
  };
  Waypoints too_many;
  for (int k = 0; k < 513; ++k) too_many.emplace_back(0.5 * k, 0.0);
  const Case cases[] = {
      {CommandReject::kNonFinite, 0, nan, 0.0, {}},
      {CommandReject::kNonFinite, 1, 2.0, nan, {}},
      {CommandReject::kKind, 2, 2.0, 0.0, {}},
      {CommandReject::kSpeed, 0, 10.5, 0.0, {}},  // the forged joystick's 10 m/s was within; beyond the truck's max is not
      {CommandReject::kSpeed, 0, -1.0, 0.0, {}},
      {CommandReject::kSteer, 1, 3.0, 0.8, {}},
      {CommandReject::kWaypointCount, 0, 2.0, 0.0, {{1, 1}}},
      {CommandReject::kWaypointCount, 0, 2.0, 0.0, too_many},
      {CommandReject::kWaypointRange, 0, 2.0, 0.0, {{0, 0}, {nan, 1}}},
      {CommandReject::kWaypointRange, 0, 2.0, 0.0, {{0, 0}, {2e5, 0}}},
      {CommandReject::kWaypointSpacing, 0, 2.0, 0.0, {{0, 0}, {0.01, 0}}},
      {CommandReject::kWaypointSpacing, 0, 2.0, 0.0, {{0, 0}, {80, 0}}},
  };
  for (const Case& c : cases) {
    const auto got = send(c.kind, c.speed, c.steer, c.w);
    ASSERT_TRUE(got) << to_string(c.why);
    EXPECT_EQ(*got, c.why) << to_string(c.why) << " reported as " << to_string(*got);
  }
  EXPECT_EQ(check.rejected_total(), std::size(cases));
  EXPECT_EQ(check.rejected(CommandReject::kSpeed), 2u);
  EXPECT_EQ(check.check(8, 0, 2.0, 0.0, {}, now + kS), CommandReject::kForeignConvoy);
}

TEST_F(Check, AFloodOfCommandsGetsNoMoreThanTheRateLimit) {
  // 1 kHz for 2 s: at most 10 a second and 5 at once.
  int taken = 0;
  for (int k = 0; k < 2000; ++k) taken += !check.check(7, 0, 2.0, 0.0, {}, now + k * 1'000'000);
  EXPECT_LE(taken, 5 + 20 + 1);
  EXPECT_GE(taken, 20);
  EXPECT_GE(check.rejected(CommandReject::kRateLimit), 1970u);
  // The station's own pace (twice a second) never meets it.
  StationCheck calm(7, CommandLimits{});
  for (int k = 0; k < 100; ++k) EXPECT_FALSE(calm.check(7, 0, 2.0, 0.0, {}, k * kS / 2)) << k;
}

}  // namespace
