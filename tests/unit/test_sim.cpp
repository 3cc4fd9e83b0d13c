// The lock-step simulator: determinism, the convoy holding together, and the fault keys.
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

// The fault keys of a scenario in the closed loop (app/sim/README.md, "Scenario files").
namespace {

const std::string kStraight = R"(name: faults
duration_s: 20
trucks: 3
target_speed: 5.0
path: {type: line, length: 400}
path_known_to_followers: false
start: {gap: 5.0}
)";

sim::RunResult run_text(const std::string& text, int record_inputs_of = 0) {
  sim::RunOptions o;
  o.record = true;
  o.record_inputs_of = record_inputs_of;
  return sim::run(sim::parse_scenario(text, "faults.yaml"), params(), o);
}

const sim::Sample& at(const sim::RunResult& r, int truck, double t) {
  return r.series[static_cast<std::size_t>(truck - 1)][static_cast<std::size_t>(std::lround(t / 0.02)) - 1];
}

double gap(const sim::RunResult& r, int a, int b, double t) {
  const auto &x = at(r, a, t), &y = at(r, b, t);
  return std::hypot(x.px - y.px, x.py - y.py);
}

// Mean rear-axle distance between trucks a and b over [t0, t1].
double mean_gap(const sim::RunResult& r, int a, int b, double t0, double t1) {
  double sum = 0;
  int n = 0;
  for (double t = t0; t <= t1; t += 0.02, ++n) sum += gap(r, a, b, t);
  return sum / n;
}

}  // namespace

TEST(SimulatorFaults, LeaderSpeedProfileReachesTruckOneOnlyAndTheFollowersFollowWhatItDoes) {
  const std::string text = kStraight + "leader_speed_profile: [[0, 5.0], [10, 5.0], [10.02, 0.0]]\n";
  const sim::Scenario sc = sim::parse_scenario(text, "faults.yaml");
  const sim::RunResult r1 = run_text(text, 1);
  const sim::RunResult r2 = run_text(text, 2);
  ASSERT_FALSE(r1.inputs.empty());
  ASSERT_EQ(r1.inputs.size(), r2.inputs.size());
  for (std::size_t k = 0; k < r1.inputs.size(); ++k) {
    const double t = sim::seconds(r1.inputs[k].t_ns);
    ASSERT_EQ(r1.inputs[k].mission_target_speed, sim::target_speed_at(sc, t)) << "truck 1, t = " << t;
    ASSERT_EQ(r2.inputs[k].mission_target_speed, 0.0) << "truck 2 is given no mission speed, t = " << t;
  }
  // The followers drove and stopped behind the leader, from what they heard of it.
  EXPECT_GT(at(r2, 3, 9.0).v, 4.0);
  for (int truck = 1; truck <= 3; ++truck) EXPECT_LT(at(r2, truck, 19.0).v, sim::kStoppedSpeed) << truck;
  EXPECT_EQ(r2.collisions, 0);
  // The same as speed_profile: in both, only truck 1 reads it (followers never did).
  std::string shared = text;
  shared.replace(shared.find("leader_speed_profile"), 20, "speed_profile");
  EXPECT_EQ(sim::to_json(run_text(shared), false).dump(), sim::to_json(run_text(text), false).dump());
}

TEST(SimulatorFaults, LinkTimeoutOverridesTheTrucksNeighbourTimeout) {
  // A 0.3 s outage of every link: within the trucks' 0.5 s timeout nobody notices; with
  // link.timeout_s 0.2 both followers and the leader lose their neighbours.
  const std::string base = kStraight + "link: {outages: [[10, 10.3]]";
  const sim::RunResult quiet = run_text(base + "}\n");
  const sim::RunResult noticed = run_text(base + ", timeout_s: 0.2}\n");
  const auto degraded = [](const sim::RunResult& r, int truck) {
    for (const auto& s : r.series[static_cast<std::size_t>(truck - 1)]) {
      if (s.t > 10.0 && s.t < 11.0 && s.mode == static_cast<int>(stack::RunMode::kDegraded)) return true;
    }
    return false;
  };
  for (int truck = 1; truck <= 3; ++truck) {
    EXPECT_FALSE(degraded(quiet, truck)) << truck;
    EXPECT_TRUE(degraded(noticed, truck)) << truck;
  }
  EXPECT_GT(quiet.link.outage, 0u);
}

TEST(SimulatorFaults, DropOneDeliversNothingSoNoFollowerEverStarts) {
  const sim::RunResult r = run_text(kStraight + "link: {drop: 1.0}\n");
  EXPECT_GT(r.link.sent, 0u);
  EXPECT_EQ(r.link.dropped, r.link.sent);
  for (const auto m : r.final_modes) EXPECT_EQ(m, stack::RunMode::kWaitNeighbours);
  for (int truck = 1; truck <= 3; ++truck) EXPECT_LT(at(r, truck, 19.0).v, sim::kStoppedSpeed);
}

TEST(SimulatorFaults, AStalledTruckStopsCommandingItsVehicleBrakesOnTheTimeoutAndItsNeighboursStop) {
  const sim::RunResult r = run_text(kStraight + "faults: [{kind: stall, truck: 2, at_s: 10, for_s: 4}]\n");
  // Within the motor controller's command timeout (vesc.command_timeout_ms, 0.1 s) its
  // vehicle drives on at its last setpoint...
  const double timeout = sim::SimParams{}.vehicle_command_timeout_s;
  ASSERT_DOUBLE_EQ(timeout, 0.1);
  EXPECT_GT(at(r, 2, 10.0 + 0.6 * timeout).v, 4.0);
  // ...then brakes at the vehicle's limit (6 m/s^2): from 5 m/s it stands within a second.
  EXPECT_LT(at(r, 2, 10.0 + timeout + 1.0).v, sim::kStoppedSpeed);
  EXPECT_GT(at(r, 2, 10.0 + timeout + 0.4).v, 1.0);  // braking, not a wall
  // Its recorded command is frozen: it did not step.
  EXPECT_DOUBLE_EQ(at(r, 2, 10.5).cmd_speed, at(r, 2, 13.5).cmd_speed);
  // Its neighbours lost it. Truck 3, on breadcrumbs and without a LiDAR, closes up to its
  // lead's worst case and stands; truck 1 degrades and drives on at half its v_t of 5.
  EXPECT_EQ(at(r, 1, 11.0).mode, static_cast<int>(stack::RunMode::kDegraded));
  EXPECT_EQ(at(r, 3, 11.0).mode, static_cast<int>(stack::RunMode::kDegraded));
  EXPECT_NEAR(at(r, 1, 13.9).v, 2.5, 0.3);
  EXPECT_LT(at(r, 3, 13.9).v, sim::kStoppedSpeed);
  EXPECT_EQ(r.collisions, 0);
  // After the stall it steps again and the convoy drives on.
  EXPECT_GT(at(r, 3, 19.9).v, 1.0);
  for (const auto m : r.final_modes) EXPECT_EQ(m, stack::RunMode::kConvoy);
}

TEST(SimulatorFaults, AnOdometryJumpMovesTheTruckByItAgainstItsNeighbours) {
  const std::string jump = kStraight + "faults: [{kind: odometry_jump, truck: 2, at_s: 8, dx: 1.0}]\n";
  const sim::RunResult r = run_text(jump);
  const sim::RunResult clean = run_text(kStraight);
  // Truck 2 believes it is 1 m further on: it falls back 1 m behind truck 1, and truck 3,
  // keeping its distance to what truck 2 reports, closes in by 1 m.
  EXPECT_NEAR(mean_gap(r, 1, 2, 15, 19) - mean_gap(clean, 1, 2, 15, 19), 1.0, 0.3);
  EXPECT_NEAR(mean_gap(r, 2, 3, 15, 19) - mean_gap(clean, 2, 3, 15, 19), -1.0, 0.3);
  // Before it, the runs are the same.
  EXPECT_DOUBLE_EQ(gap(r, 1, 2, 7.9), gap(clean, 1, 2, 7.9));
  EXPECT_EQ(r.collisions, 0);
}

TEST(SimulatorFaults, AnInjectedSolverDivergenceTakesTheFallbackAndLatchesSafeStop) {
  const sim::RunResult clean = run_text(kStraight);
  EXPECT_EQ(clean.fallbacks, 0);
  const sim::RunResult r = run_text(kStraight + "faults: [{kind: solver_divergence, truck: 2, at_s: 10, for_s: 2}]\n");
  // Every period a fallback until fallbacks_to_stop (25) latch SAFE_STOP.
  EXPECT_EQ(r.fallbacks, stack::TruckParams{}.fallbacks_to_stop);
  EXPECT_EQ(at(r, 2, 9.9).mode, static_cast<int>(stack::RunMode::kConvoy));
  EXPECT_EQ(at(r, 2, 10.3).mode, static_cast<int>(stack::RunMode::kDegraded));  // falling back
  EXPECT_EQ(at(r, 2, 11.0).mode, static_cast<int>(stack::RunMode::kSafeStop));
  EXPECT_EQ(r.final_modes[1], stack::RunMode::kSafeStop);
  EXPECT_LT(at(r, 2, 14.0).v, sim::kStoppedSpeed);
  EXPECT_LT(at(r, 3, 16.0).v, sim::kStoppedSpeed);  // its follower stops behind it
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.nonfinite_commands, 0u);
  // The base controller has no solver: nothing to inject, nothing happens.
  sim::RunOptions o;
  o.controller = sim::ControllerKind::kBase;
  const auto sc = sim::parse_scenario(kStraight + "faults: [{kind: solver_divergence, truck: 2, at_s: 10, for_s: 2}]\n", "f.yaml");
  EXPECT_EQ(sim::run(sc, params(), o).fallbacks, 0);
}

// The simulated LiDAR and perception in the loop (scenario key `lidar`): a truck whose
// published position is 1.5 m off (its pose estimate jumped sideways) is caught by its
// neighbours' LiDAR check and they stop; without the LiDAR nobody notices and the convoy
// drives on. And with honest trucks the LiDAR changes nothing: every check agrees or
// cannot see, none disagrees.
TEST(SimulatorLidar, TheNeighboursLidarsCatchAFalsePositionThatTheMessagesDoNotShow) {
  const std::string jump = "faults:\n  - {kind: odometry_jump, truck: 2, at_s: 10.0, dx: 0.0, dy: 1.5}\n";
  const sim::RunResult with = run_text(kStraight + "lidar: true\n" + jump);
  const sim::RunResult without = run_text(kStraight + jump);
  EXPECT_GT(with.perception.scans, 0u);
  EXPECT_GE(with.perception.untrusted_events, 2u);  // truck 1 of its follower, truck 3 of its lead
  EXPECT_GT(with.perception.disagreements, 0u);
  for (int truck : {1, 3}) {
    EXPECT_LT(at(with, truck, 19.0).v, sim::kStoppedSpeed) << "truck " << truck << " with the LiDAR";
    EXPECT_GT(at(without, truck, 19.0).v, 4.0) << "truck " << truck << " without it";
  }
  EXPECT_EQ(without.perception.scans, 0u);
  EXPECT_EQ(with.collisions, 0);
}

TEST(SimulatorLidar, HonestTrucksAreNeverDistrustedAndTheRunIsUnchanged) {
  const sim::RunResult with = run_text(kStraight + "lidar: true\n");
  const sim::RunResult without = run_text(kStraight);
  EXPECT_GT(with.perception.agreements, 0u);
  EXPECT_EQ(with.perception.disagreements, 0u);
  EXPECT_EQ(with.perception.untrusted_events, 0u);
  EXPECT_GT(with.perception.points_masked, 0u);  // the neighbours were in view and masked
  // The physics is stepped the same way, and nothing reached the trucks: same run.
  EXPECT_EQ(with.em1_mean, without.em1_mean);
  EXPECT_EQ(with.em2_mean, without.em2_mean);
  EXPECT_EQ(with.min_gap_m, without.min_gap_m);
}

// The braking of a commanded stop (the convoy-quality issue, section 2): from 8 m/s, the
// target speed to 0 at 20 s. Every truck brakes at the deceleration limit (6 m/s^2) once
// it hears the stop: it stands within 1.3 v0^2 / (2 a) plus one period at v0, stays
// standing, and the gaps keep their margin. Then the target comes back: the convoy drives
// again (stop and go).
TEST(SimulatorFaults, ACommandedStopBrakesAtTheLimitStandsStillAndTheConvoyGoesAgain) {
  const std::string text = R"(name: stop
duration_s: 40
trucks: 3
target_speed: 8.0
leader_speed_profile: [[0, 8.0], [20.0, 8.0], [20.02, 0.0], [30.0, 0.0], [30.02, 6.0]]
path: {type: line, length: 600}
path_known_to_followers: false
start: {gap: 5.0}
)";
  const sim::RunResult r = run_text(text);
  const double decel = -params().controller.vehicle.accel_min;
  ASSERT_DOUBLE_EQ(decel, 6.0);
  for (int truck = 1; truck <= 3; ++truck) {
    const sim::Sample& s0 = at(r, truck, 20.0);
    ASSERT_GT(s0.v, 7.5) << "truck " << truck << " drove at 8 m/s before the stop";
    double stood_at = -1.0;
    for (double t = 20.0; t < 30.0 - 1e-9; t += 0.02) {
      const sim::Sample& s = at(r, truck, t);
      if (stood_at < 0.0 && s.v < 0.01) stood_at = t;
      if (stood_at >= 0.0) {
        ASSERT_LT(s.v, 0.01) << "truck " << truck << " moved again at " << t << " s";
      }
    }
    ASSERT_GE(stood_at, 0.0) << "truck " << truck << " never stood";
    const double distance = std::hypot(at(r, truck, stood_at).px - s0.px, at(r, truck, stood_at).py - s0.py);
    EXPECT_LT(distance, 1.3 * s0.v * s0.v / (2.0 * decel) + s0.v * 0.02) << "truck " << truck;
    // Stood by v0 / a plus the speed loop's settling from its lag (a tau = 0.9 m/s at
    // 6 m/s^2 to 0.01 m/s with tau 0.15 s: 0.67 s) and a truck's hearing the stop later.
    EXPECT_LT(stood_at - 20.0, s0.v / decel + 0.6 + 0.05 * (truck - 1)) << "truck " << truck;
  }
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.min_gap_m, 1.5);  // 2.4 m driving at 8 m/s; braking together keeps most of it
  for (int truck = 1; truck <= 3; ++truck) EXPECT_GT(at(r, truck, 38.0).v, 5.0) << "truck " << truck << " went again";
}

// Closed courses have no seam (the convoy-quality issue, section 5): ten trucks on a
// figure-eight of three laps, the last placed where the course meets itself (its start,
// and its lobes' crossing mid-course), stay on it behind their leads, both controllers.
// Before, the last truck took the end's stretch (and drove off along the tangent) or the
// other lobe, and stood off the course where the others ran into it.
TEST(Simulator, TenTrucksOnAClosedCourseStartedWhereItMeetsItselfStayOnIt) {
  for (const char* start_s : {"0", "125.66370614359172"}) {  // the start; a lap of the first lobe on
    const std::string text = std::string(R"(name: seam
duration_s: 20
trucks: 10
target_speed: 6.0
path: {type: figure_eight, radius: 20, loops: 3}
start: {gap: 4.0, s: )") + start_s + "}\n";
    for (const auto c : {sim::ControllerKind::kConvoy, sim::ControllerKind::kBase}) {
      sim::RunOptions o;
      o.controller = c;
      const sim::RunResult r = sim::run(sim::parse_scenario(text, "seam.yaml"), params(), o);
      const std::string what = std::string(sim::to_string(c)) + " from s = " + start_s;
      EXPECT_EQ(r.collisions, 0) << what;
      EXPECT_LT(r.em1_mean, 0.1) << what;
      EXPECT_LT(r.em2_mean, 0.5) << what;
    }
  }
}

// --- Degrade, don't stop (stack::Truck, runtime.degrade_*) ------------------------------

namespace {

// Three trucks on the infinity loop at 6 m/s, the path known to all, every link silent
// from 10 s for `outage` s; with or without every truck's LiDAR and perception.
std::string degrade_scenario(double outage, bool lidar, double duration = 24.0) {
  return "name: degrade\nduration_s: " + std::to_string(duration) + "\nlidar: " + (lidar ? "true" : "false") +
         "\ntrucks: 3\ntarget_speed: 6.0\npath: {type: figure_eight, radius: 20, loops: 4}\n"
         "path_known_to_followers: true\nstart: {gap: 5.0, s: 0}\n"
         "link: {rate_hz: 50, latency_s: 0.01, drop: 0.02, outages: [[10.0, " +
         std::to_string(10.0 + outage) + "]]}\n";
}

sim::RunResult run_degrade(const std::string& text, const stack::TruckParams& truck = {}) {
  sim::SimParams p = params();
  p.truck = truck;
  sim::RunOptions o;
  o.record = true;
  return sim::run(sim::parse_scenario(text, "degrade.yaml"), p, o);
}

double driven(const sim::RunResult& r, int truck, double t0, double t1) {
  double m = 0.0;
  for (double t = t0 + 0.02; t <= t1; t += 0.02) {
    const auto &a = at(r, truck, t - 0.02), &b = at(r, truck, t);
    m += std::hypot(b.px - a.px, b.py - a.py);
  }
  return m;
}

}  // namespace

// The link silent for 8 s: every truck drives on at half its v_t, the followers behind
// what their LiDARs see of their leads (no longer masked) at a time gap of 1 s beyond K,
// the gaps grow to it, nothing is touched, and the convoy forms again when the link is
// back.
TEST(SimulatorDegrade, ALostLinkWithTheLidarOnTheConvoyDrivesOnAtAWiderGapAndRejoins) {
  const sim::RunResult r = run_degrade(degrade_scenario(8.0, true));
  EXPECT_EQ(r.collisions, 0) << (r.collision_log.empty() ? "" : r.collision_log.front());
  EXPECT_GT(r.min_gap_m, 1.5);
  for (int truck = 1; truck <= 3; ++truck) {
    EXPECT_EQ(at(r, truck, 12.0).mode, static_cast<int>(stack::RunMode::kDegraded)) << truck;
    EXPECT_NEAR(at(r, truck, 17.5).v, 3.0, 0.3) << truck;  // half of 6
    EXPECT_GT(driven(r, truck, 10.0, 18.0), 20.0) << truck;
    EXPECT_EQ(r.final_modes[static_cast<std::size_t>(truck - 1)], stack::RunMode::kConvoy) << truck;
    EXPECT_GT(at(r, truck, 23.9).v, 5.5) << truck;  // back at v_t
  }
  // The time gap: K (2 m) + 1 s x 3 m/s between rear axles, give or take a scan's latency.
  EXPECT_NEAR(mean_gap(r, 1, 2, 16.0, 17.5), 5.0, 1.5);
  EXPECT_NEAR(mean_gap(r, 2, 3, 16.0, 17.5), 5.0, 1.5);
  EXPECT_NEAR(mean_gap(r, 1, 2, 8.0, 9.5), 3.2, 0.2);  // before: d_ref at 6 m/s
}

// No sensor: a follower cannot know the gap. It closes up to where its lead would stand
// had it braked at the limit from its last report, and stands; its leader drives on.
TEST(SimulatorDegrade, WithoutALidarAFollowerStandsBehindItsLeadsWorstCase) {
  const sim::RunResult r = run_degrade(degrade_scenario(8.0, false));
  EXPECT_EQ(r.collisions, 0);
  EXPECT_NEAR(at(r, 1, 17.5).v, 3.0, 0.3);
  EXPECT_LT(at(r, 2, 17.5).v, sim::kStoppedSpeed);
  EXPECT_LT(at(r, 3, 17.5).v, sim::kStoppedSpeed);
  // Within its worst case: 0.5 s at 6 m/s before the timeout, then no farther than the
  // lead's last report braked at 6 m/s^2 (3 m) plus the gap then, less K.
  EXPECT_LT(driven(r, 2, 10.0, 18.0), 3.0 + 3.0 + 3.2 - 2.0 + 0.5);
  for (const auto m : r.final_modes) EXPECT_EQ(m, stack::RunMode::kConvoy);
}

// The bound runs out: after degrade_s the truck stops as it always did; degrade_s 0 stops
// at once.
TEST(SimulatorDegrade, TheBoundRunsOutAndTheTrucksStopAndDegradeZeroStopsAtOnce) {
  stack::TruckParams bounded;
  bounded.degrade_s = 3.0;
  const sim::RunResult r = run_degrade(degrade_scenario(12.0, true, 26.0), bounded);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(at(r, 1, 13.0).v, 2.5);  // lost at 10.5, driving on to 13.5
  for (int truck = 1; truck <= 3; ++truck) EXPECT_LT(at(r, truck, 18.0).v, sim::kStoppedSpeed) << truck;
  stack::TruckParams never;
  never.degrade_s = 0.0;
  const sim::RunResult s = run_degrade(degrade_scenario(8.0, true), never);
  EXPECT_EQ(s.collisions, 0);
  for (int truck = 1; truck <= 3; ++truck) {
    EXPECT_LT(at(s, truck, 14.0).v, sim::kStoppedSpeed) << truck;
    EXPECT_LT(driven(s, truck, 10.0, 18.0), 10.0) << truck;
  }
}
