// Degrade, don't stop, in stack::Truck alone (truck.cpp): a silent neighbour, the speed
// the truck drives on at, the bound, a follower heard DEGRADED, a link that flaps, a
// station's stop across a silence. Injected time on a straight known path; the truck's
// own motion is integrated from its commands so the cases read as driving.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "convoy/control/path_spec.hpp"
#include "convoy/stack/truck.hpp"

namespace {

using namespace convoy;

constexpr double kVt = 6.0;  // [m/s] the convoy's v_t
constexpr double kDt = 0.02;

// Truck 2 of 3 on a 400 m line, its lead 3.2 m ahead and its follower 3.2 m behind, all
// driving at kVt; each neighbour's report is fresh unless told to be silent.
struct Middle {
  std::unique_ptr<control::Path> path = std::make_unique<control::Path>();
  std::unique_ptr<stack::Truck> truck;
  double t = 0.0, x = 50.0, v = kVt;
  stack::NeighbourInput lead, follow;
  std::uint8_t lead_mode = static_cast<std::uint8_t>(stack::RunMode::kConvoy);
  std::uint8_t follow_mode = static_cast<std::uint8_t>(stack::RunMode::kConvoy);
  double lead_vt = kVt, follow_vt = kVt;

  explicit Middle(double degrade_s = 10.0, int index = 2) {
    control::PathSpec spec;
    spec.kind = control::PathSpec::Kind::kLine;
    spec.length = 400.0;
    control::build_path(spec, *path);
    stack::TruckParams tp;
    tp.index = index;
    tp.convoy_size = 3;
    tp.degrade_s = degrade_s;
    stack::StackParams sp;
    truck = std::make_unique<stack::Truck>(tp, sp.controller, stack::make_convoy_stack(sp, path.get()));
  }
  static stack::HeardState heard(double t, double px, double v, double vt, std::uint8_t mode) {
    stack::HeardState h;
    h.state.t_sample = t;
    h.state.px = px;
    h.state.v = v;
    h.state.target_speed = vt;
    h.state.mode = mode;
    h.received_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    return h;
  }
  // One period; `lead_heard`/`follow_heard` false: that neighbour's last report stays.
  stack::TruckOutputs step(bool lead_heard = true, bool follow_heard = true, double lead_v = kVt) {
    if (lead_heard) lead.heard = heard(t, x + 3.2, lead_v, lead_vt, lead_mode);
    if (follow_heard) follow.heard = heard(t, x - 3.2, v, follow_vt, follow_mode);
    stack::TruckInputs in;
    in.t = t;
    in.ego.have = true;
    in.ego.odom = {t, x, 0.0, 0.0, v};
    in.ego.speed_measured = v;
    in.lead = lead;
    in.follow = follow;
    in.mission_target_speed = kVt;
    const stack::TruckOutputs out = truck->step(in);
    // The speed loop: first order, 0.15 s.
    v += (out.cmd.speed - v) * kDt / 0.15;
    x += v * kDt;
    t += kDt;
    return out;
  }
  stack::TruckOutputs run(double seconds, bool lead_heard, bool follow_heard, double lead_v = kVt) {
    stack::TruckOutputs out;
    for (double end = t + seconds; t < end - 1e-9;) out = step(lead_heard, follow_heard, lead_v);
    return out;
  }
};

TEST(TruckDegrade, ASilentFollowerHalvesTheSpeedForTheBoundThenTheTruckStopsAndSaysSo) {
  Middle m(3.0, 1);  // the first truck: nothing ahead holds it to another speed
  EXPECT_EQ(m.run(2.0, true, true).mode, stack::RunMode::kConvoy);
  stack::TruckOutputs out = m.run(0.6, true, false);  // silent past the 0.5 s timeout
  EXPECT_EQ(out.mode, stack::RunMode::kDegraded);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
  out = m.run(2.0, true, false);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);  // within the 3 s bound
  EXPECT_NEAR(m.v, 0.5 * kVt, 0.2);
  out = m.run(1.5, true, false);                  // past it (lost at 2.5 s, bound to 5.5 s)
  EXPECT_DOUBLE_EQ(out.target_speed, 0.0);        // waiting, and saying so
  EXPECT_LT(out.cmd.speed, 0.5 * kVt - 1.0);      // at stop_decel (3 m/s^2) for 0.6 s
  EXPECT_EQ(out.mode, stack::RunMode::kDegraded);
}

TEST(TruckDegrade, DegradeZeroStopsAtOnce) {
  Middle m(0.0, 1);
  (void)m.run(2.0, true, true);
  const stack::TruckOutputs out = m.run(0.6, true, false);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.0);
}

// A lead silent with no grid: the truck closes up to the lead's last report braked at the
// limit (3 m on from 6 m/s) and stands K (2 m) short of it; never past it.
TEST(TruckDegrade, ASilentLeadWithoutAGridIsClosedUpToItsWorstCaseAndStoodBehind) {
  Middle m;
  (void)m.run(2.0, true, true);
  const double lead_last = m.x + 3.2;  // its last report
  const stack::TruckOutputs first = m.run(0.6, false, true);
  EXPECT_EQ(first.mode, stack::RunMode::kDegraded);
  EXPECT_DOUBLE_EQ(first.target_speed, 0.5 * kVt);  // what it publishes
  const stack::TruckOutputs out = m.run(6.0, false, true);
  EXPECT_LT(m.v, 0.05);
  EXPECT_LT(m.x, lead_last + 3.0 - 2.0 + 0.2);  // rear axles K apart from the worst case
  EXPECT_GT(m.x, lead_last + 3.0 - 2.0 - 1.0);  // ...and it did close up
  EXPECT_DOUBLE_EQ(out.cmd.speed, 0.0);
}

// The follower heard DEGRADED: half the v_t this truck is given, not half the follower's
// (which is ours passed down: halving that would feed back, and a station's stop latched
// the pair at 0). Heard DEGRADED asking 0 for longer than the neighbour timeout: waited for.
TEST(TruckDegrade, AFollowerHeardDegradedHalvesTheSpeedAndOneAskingZeroIsWaitedFor) {
  Middle m;
  (void)m.run(1.0, true, true);
  m.follow_mode = static_cast<std::uint8_t>(stack::RunMode::kDegraded);
  m.follow_vt = 0.5 * kVt;
  stack::TruckOutputs out = m.run(0.5, true, true);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
  m.follow_vt = 0.0;  // its bound ran out: it stands
  out = m.run(0.3, true, true);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);  // not yet: a resume may be on its way
  out = m.run(0.5, true, true);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.0);  // waited for
  out = m.run(2.0, true, true);
  EXPECT_LT(m.v, 1.0);
  m.follow_vt = 0.5 * kVt;  // it drives again
  out = m.run(0.2, true, true);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
  // A lead heard DEGRADED passes a scaled v_t already: not halved again.
  m.lead_mode = static_cast<std::uint8_t>(stack::RunMode::kDegraded);
  m.lead_vt = 0.5 * kVt;
  out = m.run(0.2, true, true);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
}

// A link that flaps: heard again for less than a second, the silence goes on when it
// drops again: the bound counts from the first silence and the speed is halved once.
TEST(TruckDegrade, AFlappingFollowerNeitherRestartsTheBoundNorHalvesTheSpeedTwice) {
  Middle m(3.0, 1);
  (void)m.run(2.0, true, true);
  stack::TruckOutputs out = m.run(1.0, true, false);  // silent (lost from 0.5 s)
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
  out = m.run(0.3, true, true);  // back briefly: drives as usual
  EXPECT_EQ(out.mode, stack::RunMode::kConvoy);
  out = m.run(0.9, true, false);  // silent again
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);  // half, not a quarter
  out = m.run(1.5, true, false);  // 3.2 s since the first was noticed (2.5 s): the bound ran out
  EXPECT_DOUBLE_EQ(out.target_speed, 0.0);
  // Back for more than a second: the next silence is a new one.
  out = m.run(1.5, true, true);
  EXPECT_EQ(out.mode, stack::RunMode::kConvoy);
  out = m.run(0.7, true, false);
  EXPECT_DOUBLE_EQ(out.target_speed, 0.5 * kVt);
}

// The station stops truck 1 while truck 2's lead is silent: heard again with v_t 0, the
// lead's stop is a commanded stop for truck 2 (at the deceleration limit), not a creep.
TEST(TruckDegrade, AStopPassedOnWhenTheLeadIsHeardAgainIsACommandedStop) {
  Middle m;
  (void)m.run(2.0, true, true);
  (void)m.run(0.7, false, true);  // lead silent, driving on at half
  m.lead_vt = 0.0;
  const double v0 = m.v;
  (void)m.run(0.3, true, true, 0.0);
  EXPECT_LT(m.v, v0 - 0.6 * 6.0 * 0.3 + 0.5);  // braking near the 6 m/s^2 limit (lag aside)
  (void)m.run(1.5, true, true, 0.0);
  EXPECT_LT(m.v, 0.05);
}

}  // namespace
