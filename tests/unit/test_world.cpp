// The simulated world: actuator lag, speed cap, collisions, seeding; the radio link's
// latency, loss (independent and bursty), outages; the command timeout.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "convoy/world/radio_link.hpp"
#include "convoy/world/world.hpp"

using namespace convoy::world;

TEST(World, SpeedFollowsTheSetpointWithLagAndCap) {
  WorldParams wp;
  std::vector<TruckParams> tp(2);
  tp[1].speed_cap = 3.0;
  // Commanded once and watched for seconds: the command timeout (tested below) is off.
  for (auto& t : tp) t.command_timeout_s = 1e9;
  World w(wp, tp, {{0, 0, 0, 0, 0}, {0, 10, 0, 0, 0}});
  // A small step stays below the traction limit: first-order lag, 63 % after one tau.
  w.command(0, {0.5, 0.0});
  w.advance(tp[0].speed_tau);
  EXPECT_NEAR(w.truth(0).v, 0.5 * (1 - std::exp(-1.0)), 0.03);
  // A large step is limited by traction: accel_max.
  w.command(0, {5.0, 0.0});
  w.command(1, {5.0, 0.0});
  const double v0 = w.truth(0).v;
  w.advance(0.5);
  EXPECT_NEAR(w.truth(0).v - v0, tp[0].accel_max * 0.5, 0.1);
  w.advance(3.0);
  EXPECT_NEAR(w.truth(0).v, 5.0, 0.1);  // ...but after several
  EXPECT_NEAR(w.truth(1).v, 3.0, 0.1);  // capped truck
  w.command(0, {NAN, 0.0});             // refused: previous setpoint held
  w.advance(1.0);
  EXPECT_NEAR(w.truth(0).v, 5.0, 0.1);
}

TEST(World, CollisionsWithWallsColumnsAndTrucksAreCountedOnce) {
  WorldParams wp;
  wp.walls.push_back({{5, -2}, {5, 2}});
  wp.columns.push_back({{0, 20}, 0.5});
  std::vector<TruckParams> tp(3);
  for (auto& t : tp) t.command_timeout_s = 1e9;  // commanded once
  World w(wp, tp, {{0, 0, 0, 2, 0}, {-3, 20, 0, 2, 0}, {0, -10, 0, 0, 0}});
  w.command(0, {2.0, 0.0});
  w.command(1, {2.0, 0.0});
  w.advance(4.0);
  ASSERT_EQ(w.collisions().size(), 2u);  // each contact counts once, however long it lasts
  EXPECT_EQ(w.collisions()[0].with.rfind("column", 0) == 0 || w.collisions()[0].with.rfind("wall", 0) == 0, true);
}

TEST(World, TrucksTouchingIsACollisionAndMinGapIsTracked) {
  WorldParams wp;
  std::vector<TruckParams> tp(2);
  World w(wp, tp, {{3, 0, 0, 0, 0}, {0, 0, 0, 3, 0}});
  w.command(1, {3.0, 0.0});
  w.advance(2.0);
  ASSERT_FALSE(w.collisions().empty());
  EXPECT_EQ(w.collisions()[0].with, "truck 2");
  EXPECT_DOUBLE_EQ(w.min_gap(), 0.0);
}

struct Msg {
  std::uint32_t seq = 0;
};

TEST(RadioLink, DelaysAndDropsMessages) {
  std::mt19937_64 rng(1);
  RadioLink<Msg> link({50.0, 0.1, 0.0}, 2);
  link.publish(0, {1}, 0.0, rng);
  link.deliver(0.05);
  EXPECT_FALSE(link.latest(1, 0).has_value());  // still in flight
  link.deliver(0.11);
  ASSERT_TRUE(link.latest(1, 0).has_value());
  EXPECT_EQ(link.latest(1, 0)->msg.seq, 1u);
  EXPECT_DOUBLE_EQ(link.latest(1, 0)->arrived, 0.1);
  EXPECT_FALSE(link.latest(0, 1).has_value());
  link.publish(0, {2}, 0.01, rng);  // above the link's rate: not sent
  link.deliver(1.0);
  EXPECT_EQ(link.latest(1, 0)->msg.seq, 1u);

  RadioLink<Msg> lossy({50.0, 0.1, 0.5}, 2);
  int delivered = 0;
  std::uint32_t last = 0;
  for (std::uint32_t k = 1; k <= 400; ++k) {
    const double now = 0.02 * k;
    lossy.publish(0, {k}, now, rng);
    lossy.deliver(now + 0.1);
    if (const auto& r = lossy.latest(1, 0); r && r->msg.seq != last) {
      ++delivered;
      last = r->msg.seq;
    }
  }
  EXPECT_GT(delivered, 120);
  EXPECT_LT(delivered, 280);
}

TEST(World, SameSeedSameNoise) {
  WorldParams wp;
  wp.seed = 42;
  std::vector<TruckParams> tp(1);
  World a(wp, tp, {{0, 0, 0, 1, 0}}), b(wp, tp, {{0, 0, 0, 1, 0}});
  wp.seed = 43;
  World c(wp, tp, {{0, 0, 0, 1, 0}});
  const OdometryReading oa = a.odometry(0), ob = b.odometry(0), oc = c.odometry(0);
  EXPECT_EQ(oa.px, ob.px);
  EXPECT_NE(oa.px, oc.px);
}

namespace {

// Sends `n` messages from truck 0 to truck 1 with no latency and returns, per message,
// whether it arrived.
std::vector<bool> arrivals(const LinkParams& p, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RadioLink<Msg> link(p, 2);
  std::vector<bool> got;
  got.reserve(static_cast<std::size_t>(n));
  for (int k = 1; k <= n; ++k) {
    const double now = k / p.rate_hz;
    link.publish(0, {static_cast<std::uint32_t>(k)}, now, rng);
    link.deliver(now + p.latency_s);
    const auto& r = link.latest(1, 0);
    got.push_back(r && r->msg.seq == static_cast<std::uint32_t>(k));
  }
  return got;
}

double loss_rate(const std::vector<bool>& got) {
  double lost = 0;
  for (bool g : got) lost += g ? 0.0 : 1.0;
  return lost / static_cast<double>(got.size());
}

// Mean length of the runs of consecutive lost messages.
double mean_loss_run(const std::vector<bool>& got) {
  double runs = 0, lost = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    if (got[k]) continue;
    ++lost;
    if (k == 0 || got[k - 1]) ++runs;
  }
  return runs > 0 ? lost / runs : 0.0;
}

}  // namespace

TEST(RadioLink, GilbertElliottLossMatchesItsStationaryRateAndComesInBursts) {
  LinkParams p{50.0, 0.0, 0.02};
  p.burst = {true, 0.1, 0.25, 0.9};
  // pi_bad = 0.1 / 0.35; loss = pi_bad * 0.9 + (1 - pi_bad) * 0.02.
  const double pi_bad = p.burst.stationary_bad();
  EXPECT_NEAR(pi_bad, 0.1 / 0.35, 1e-12);
  const double expected = pi_bad * 0.9 + (1.0 - pi_bad) * 0.02;
  const std::vector<bool> got = arrivals(p, 400'000, 3);
  EXPECT_NEAR(loss_rate(got), expected, 0.005);

  // Bursty: with the bad state losing everything and the good one nothing, a run of lost
  // messages is a bad spell, 1 / p_bad_good = 4 messages on average; independent loss at
  // the same rate gives runs of 1 / (1 - loss) = 1.4.
  LinkParams b{50.0, 0.0, 0.0};
  b.burst = {true, 0.1, 0.25, 1.0};
  const std::vector<bool> bursty = arrivals(b, 400'000, 4);
  const double rate = loss_rate(bursty);
  EXPECT_NEAR(rate, b.burst.stationary_bad(), 0.005);
  EXPECT_NEAR(mean_loss_run(bursty), 1.0 / 0.25, 0.1);
  const std::vector<bool> independent = arrivals(LinkParams{50.0, 0.0, rate}, 400'000, 5);
  EXPECT_NEAR(loss_rate(independent), rate, 0.005);
  EXPECT_NEAR(mean_loss_run(independent), 1.0 / (1.0 - rate), 0.05);
  EXPECT_GT(mean_loss_run(bursty), 2.5 * mean_loss_run(independent));
}

TEST(RadioLink, EachChannelHasItsOwnBurstState) {
  // A channel in its bad spell does not take the other direction with it: with a long
  // bad state on one channel the two directions' losses are no more alike than chance.
  LinkParams p{50.0, 0.0, 0.0};
  p.burst = {true, 0.02, 0.02, 1.0};  // pi_bad 0.5, spells of 50 messages
  std::mt19937_64 rng(9);
  RadioLink<Msg> link(p, 2);
  int same = 0;
  const int n = 200'000;
  for (int k = 1; k <= n; ++k) {
    const double now = k / p.rate_hz;
    link.publish(0, {static_cast<std::uint32_t>(k)}, now, rng);
    link.publish(1, {static_cast<std::uint32_t>(k)}, now, rng);
    link.deliver(now);
    const bool a = link.latest(1, 0) && link.latest(1, 0)->msg.seq == static_cast<std::uint32_t>(k);
    const bool b = link.latest(0, 1) && link.latest(0, 1)->msg.seq == static_cast<std::uint32_t>(k);
    same += a == b;
  }
  // Independent chains agree half of the time; one shared chain would agree always.
  EXPECT_NEAR(static_cast<double>(same) / n, 0.5, 0.05);
}

TEST(RadioLink, DropOneDeliversNothing) {
  const std::vector<bool> got = arrivals(LinkParams{50.0, 0.01, 1.0}, 10'000, 1);
  EXPECT_DOUBLE_EQ(loss_rate(got), 1.0);
}

TEST(RadioLink, OutagesBlockEverythingInTheirWindowAndNothingOutside) {
  // Four trucks: an outage of every link from 1 to 2 s, and truck 1's radio from 3 to 4 s.
  // No loss otherwise, so every message either arrives or was in the air in a window.
  LinkParams p{50.0, 0.1, 0.0};
  p.outages = {{0, 1.0, 2.0}, {1, 3.0, 4.0}};
  std::mt19937_64 rng(2);
  RadioLink<Msg> link(p, 4);
  int blocked = 0, wrong = 0;
  for (std::uint32_t k = 0; k < 300; ++k) {
    const double sent = 0.02 * k, arrives = sent + 0.1;
    for (int i = 0; i < 4; ++i) link.publish(i, {k + 1}, sent, rng);
    link.deliver(arrives);
    for (int from = 0; from < 4; ++from) {
      for (int to : {from - 1, from + 1}) {
        if (to < 0 || to > 3) continue;
        const auto& r = link.latest(to, from);
        const bool got = r && r->msg.seq == k + 1;
        // In the air during a window: sent before its end and arriving at or after its start.
        const bool in_all = sent < 2.0 && arrives >= 1.0;
        const bool in_truck1 = (from == 0 || to == 0) && sent < 4.0 && arrives >= 3.0;
        const bool expect_blocked = in_all || in_truck1;
        blocked += expect_blocked;
        wrong += got == expect_blocked;
      }
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(blocked, 300);
  EXPECT_EQ(link.counters().sent, 300u * 6u);
  EXPECT_EQ(link.counters().dropped, 0u);
  EXPECT_EQ(link.counters().outage, static_cast<std::uint64_t>(blocked));
}

TEST(World, CommandTimeoutBrakesAVehicleWhoseCommandsStopAtItsDecelerationLimit) {
  WorldParams wp;
  std::vector<TruckParams> tp(2);
  World w(wp, tp, {{0, 0, 0, 6.0, 0}, {0, 10, 0, 6.0, 0}});
  // Both commanded at 6 m/s for a second; then truck 0's commands stop.
  for (int k = 0; k < 50; ++k) {
    w.command(0, {6.0, 0.0});
    w.command(1, {6.0, 0.0});
    w.advance(0.02);
  }
  const double x_stop = w.truth(0).px;
  // Within the timeout it holds its last setpoint, as the VESC does.
  for (int k = 0; k < 45; ++k) {
    w.command(1, {6.0, 0.0});
    w.advance(0.02);
  }
  EXPECT_FALSE(w.command_timed_out(0));
  EXPECT_NEAR(w.truth(0).v, 6.0, 0.1);
  // Past it: setpoint 0, braking at decel_max.
  for (int k = 0; k < 10; ++k) {
    w.command(1, {6.0, 0.0});
    w.advance(0.02);
  }
  EXPECT_TRUE(w.command_timed_out(0));
  EXPECT_FALSE(w.command_timed_out(1));
  const double v_braking = w.truth(0).v;
  for (int k = 0; k < 25; ++k) {
    w.command(1, {6.0, 0.0});
    w.advance(0.02);
  }
  EXPECT_NEAR(v_braking - w.truth(0).v, tp[0].decel_max * 0.5, 0.15);
  for (int k = 0; k < 100; ++k) {
    w.command(1, {6.0, 0.0});
    w.advance(0.02);
  }
  EXPECT_DOUBLE_EQ(w.truth(0).v, 0.0);
  // Stopped within the timeout's distance plus v^2 / (2 decel_max), and a little.
  const double d = w.truth(0).px - x_stop;
  EXPECT_LT(d, 6.0 * tp[0].command_timeout_s + 36.0 / (2.0 * tp[0].decel_max) + 0.2);
  EXPECT_GT(d, 6.0 * tp[0].command_timeout_s + 36.0 / (2.0 * tp[0].decel_max) - 0.2);
  EXPECT_NEAR(w.truth(1).v, 6.0, 0.1);  // the other truck, still commanded, drives on
  // A command again, and it drives again.
  w.command(0, {2.0, 0.0});
  w.advance(1.0);
  EXPECT_NEAR(w.truth(0).v, 2.0, 0.1);
}

TEST(World, ATruckNeverCommandedDoesNotTimeOut) {
  WorldParams wp;
  World w(wp, std::vector<TruckParams>(1), {{0, 0, 0, 0, 0}});
  w.advance(5.0);
  EXPECT_FALSE(w.command_timed_out(0));
}
