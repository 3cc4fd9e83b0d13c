// Scenario files: the shipped eight load; bad files are refused with file, line, key
// and allowed values.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "convoy/sim/scenario.hpp"

using convoy::sim::parse_scenario;
using convoy::sim::ScenarioError;

namespace {

const std::string kGood = R"(name: t
duration_s: 10
trucks: 3
target_speed: 4.0
path: {type: line, length: 100}
start: {gap: 5.0}
)";

std::string error_of(const std::string& text) {
  try {
    (void)parse_scenario(text, "my.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Scenario, ShippedEnvironmentsLoadAndBuildPaths) {
  int n = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(CONVOY_CONFIG_DIR) + "/scenarios")) {
    if (!f.is_regular_file()) continue;  // scenarios/faults/ (FaultScenariosLoadAndEachHasACheck)
    const auto sc = convoy::sim::load_scenario(f.path().string());
    auto path = std::make_unique<convoy::control::Path>();
    convoy::control::build_path(sc.path, *path);
    EXPECT_GT(path->length(), 50.0) << f.path();
    ++n;
  }
  EXPECT_EQ(n, 12);  // the paper's eight, Algorithm 1's three and string_stability
}

TEST(Scenario, GoodMinimalFileParses) {
  const auto sc = parse_scenario(kGood, "my.yaml");
  EXPECT_EQ(sc.trucks, 3);
  EXPECT_DOUBLE_EQ(sc.start_gap, 5.0);
  EXPECT_TRUE(sc.path_known_to_followers);
}

TEST(Scenario, SpeedProfileIsLinearInTimeAndHeldAtItsEnds) {
  const auto sc = parse_scenario(kGood + "speed_profile: [[2, 1.0], [4, 5.0], [10, 5.0], [12, 0.0]]\n", "my.yaml");
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 3.0), 3.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 7.0), 5.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 11.0), 2.5);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 30.0), 0.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(parse_scenario(kGood, "my.yaml"), 3.0), 4.0);
  EXPECT_NE(error_of(kGood + "speed_profile: [[2, 1.0], [1, 5.0]]\n").find("times must increase"), std::string::npos);
  EXPECT_NE(error_of(kGood + "speed_profile: [[2, 11.0]]\n").find("allowed [0, 10] m/s"), std::string::npos);
}

TEST(Scenario, ASinusoidalProfileIsTheMeanUntilFromThenTheSineThenTheMeanAgain) {
  // kGood runs 10 s: the sine from 2 s to 8 s.
  const auto sc = parse_scenario(
      kGood + "leader_speed_profile: {mean: 5.0, amplitude: 1.0, frequency_hz: 0.25, from_s: 2, to_s: 8}\n", "my.yaml");
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 0.0), 5.0);
  EXPECT_NEAR(convoy::sim::target_speed_at(sc, 2.0), 5.0, 1e-12);
  EXPECT_NEAR(convoy::sim::target_speed_at(sc, 3.0), 6.0, 1e-3);  // a quarter period in: the top
  EXPECT_NEAR(convoy::sim::target_speed_at(sc, 5.0), 4.0, 1e-3);  // three quarters: the bottom
  for (double t = 2.0; t < 8.0; t += 0.0137) {
    EXPECT_NEAR(convoy::sim::target_speed_at(sc, t), 5.0 + std::sin(2.0 * M_PI * 0.25 * (t - 2.0)), 5e-4) << t;
  }
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 9.0), 5.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 100.0), 5.0);
  // Without to_s it runs to the end of the run.
  const auto open = parse_scenario(kGood + "speed_profile: {mean: 3, amplitude: 2, frequency_hz: 0.5}\n", "my.yaml");
  EXPECT_NEAR(convoy::sim::target_speed_at(open, 9.5), 3.0 + 2.0 * std::sin(2.0 * M_PI * 0.5 * 9.5), 5e-4);
}

TEST(Scenario, ASinusoidalProfileOutOfRangeOrBackwardsIsRefusedNamingTheKey) {
  const std::string key = "leader_speed_profile: ";
  EXPECT_NE(error_of(kGood + key + "{mean: 9.5, amplitude: 1, frequency_hz: 0.2}\n").find("mean +- amplitude must stay within [0, 10] m/s"),
            std::string::npos);
  EXPECT_NE(error_of(kGood + key + "{mean: 0.5, amplitude: 1, frequency_hz: 0.2}\n").find("leader_speed_profile.amplitude"),
            std::string::npos);
  EXPECT_NE(error_of(kGood + key + "{mean: 5, amplitude: 1, frequency_hz: 0.2, from_s: 12}\n").find("from_s must come before"),
            std::string::npos);
  EXPECT_NE(error_of(kGood + key + "{mean: 5, amplitude: 1, frequency_hz: 0}\n").find("frequency_hz"), std::string::npos);
  EXPECT_NE(error_of(kGood + key + "{mean: 5, amplitude: 1, frequency_hz: 0.2, phase: 1}\n").find("phase"), std::string::npos);
  EXPECT_NE(error_of(kGood + key + "{mean: 5, frequency_hz: 0.2}\n").find("amplitude"), std::string::npos);
  EXPECT_EQ(error_of(kGood + key + "{mean: 5, amplitude: 1, frequency_hz: 0.2}\n"), "");
}

TEST(Scenario, ErrorsNameFileLineKeyAndRange) {
  std::string e = error_of(kGood + "colour: red\n");
  EXPECT_NE(e.find("my.yaml:7: unknown key 'colour'"), std::string::npos) << e;
  e = error_of(std::string(kGood).replace(kGood.find("trucks: 3"), 9, "trucks: 300"));
  EXPECT_NE(e.find("my.yaml:3: key 'trucks' = 300 is out of range; allowed [1, 100]"), std::string::npos) << e;
  e = error_of(std::string(kGood).replace(kGood.find("target_speed: 4.0"), 17, "target_speed: fast"));
  EXPECT_NE(e.find("my.yaml:4: key 'target_speed' must be a number, got 'fast'"), std::string::npos) << e;
  e = error_of(std::string(kGood).replace(kGood.find("duration_s: 10\n"), 15, ""));
  EXPECT_NE(e.find("missing key 'duration_s'"), std::string::npos) << e;
  e = error_of(std::string(kGood).replace(kGood.find("length: 100"), 11, "length: 100, wiggle: 2"));
  EXPECT_NE(e.find("unknown key 'path.wiggle'"), std::string::npos) << e;
  e = error_of(std::string(kGood).replace(kGood.find("type: line"), 10, "type: spiral"));
  EXPECT_NE(e.find("allowed line, sine, figure_eight, waypoints"), std::string::npos) << e;
  e = error_of(kGood + "ground: [{kind: lava, rect: [0, 0, 1, 1]}]\n");
  EXPECT_NE(e.find("ground kind 'lava' is unknown"), std::string::npos) << e;
  e = error_of(kGood + "obstacles: {walls: [[0, 0, 1]]}\n");
  EXPECT_NE(e.find("obstacles.walls[0]"), std::string::npos) << e;
  e = error_of(kGood + "speed_caps: [{truck: 4, max_speed: 3}]\n");
  EXPECT_NE(e.find("speed_caps[0].truck"), std::string::npos) << e;
  e = error_of("name: [unclosed\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  EXPECT_THROW((void)convoy::sim::load_scenario("/nonexistent.yaml"), ScenarioError);
}

// A key given twice kept its first value and the second was never checked: `trucks: 5`
// below ran three trucks. Refused at every depth with the key and both lines.
TEST(Scenario, KeyGivenTwiceIsRefusedWithBothLines) {
  std::string e = error_of(kGood + "trucks: 5\n");
  EXPECT_NE(e.find("my.yaml:7: key 'trucks' given twice (first at line 3)"), std::string::npos) << e;
  // A whole section again.
  e = error_of(kGood + "path: {type: sine, length: 50, amplitude: 2, wavelength: 20}\n");
  EXPECT_NE(e.find("my.yaml:7: key 'path' given twice (first at line 5)"), std::string::npos) << e;
  // Inside a nested map, block style...
  e = error_of(std::string(kGood).replace(kGood.find("start: {gap: 5.0}"), 17, "start:\n  gap: 5.0\n  gap: 50.0"));
  EXPECT_NE(e.find("my.yaml:8: key 'start.gap' given twice (first at line 7)"), std::string::npos) << e;
  // ...flow style, where both are on one line...
  e = error_of(std::string(kGood).replace(kGood.find("length: 100"), 11, "length: 100, length: 5"));
  EXPECT_NE(e.find("my.yaml:5: key 'path.length' given twice (first at line 5)"), std::string::npos) << e;
  // ...and in a map inside a list.
  e = error_of(kGood + "speed_caps:\n  - {truck: 2, max_speed: 3}\n  - truck: 3\n    max_speed: 2\n    max_speed: 9\n");
  EXPECT_NE(e.find("my.yaml:11: key 'speed_caps[1].max_speed' given twice (first at line 10)"), std::string::npos)
      << e;
  // Through the file loader too, as a ScenarioError naming the file.
  // Per process: other checkouts may run this test on the same machine at the same time.
  const std::string file =
      (std::filesystem::temp_directory_path() / ("convoy_duplicate_" + std::to_string(::getpid()) + ".yaml")).string();
  {
    std::ofstream(file) << kGood << "duration_s: 20\n";
  }
  e.clear();
  try {
    (void)convoy::sim::load_scenario(file);
  } catch (const ScenarioError& err) {
    e = err.what();
  }
  std::filesystem::remove(file);
  EXPECT_NE(e.find(file + ":7: key 'duration_s' given twice (first at line 2)"), std::string::npos) << e;
}

namespace {

// Waypoints live in fixed storage (control/ does not allocate): more than it holds is
// refused, naming the limit; exactly that many is a path.
TEST(Scenario, MoreWaypointsThanThePathHoldsAreRefused) {
  auto with_points = [](std::size_t n) {
    std::string pts;
    for (std::size_t k = 0; k < n; ++k) pts += (k ? ", [" : "[") + std::to_string(k) + ", 0]";
    return "name: t\nduration_s: 10\ntrucks: 3\ntarget_speed: 4.0\npath: {type: waypoints, points: [" + pts + "]}\n";
  };
  const auto sc = parse_scenario(with_points(convoy::control::kMaxWaypoints), "my.yaml");
  EXPECT_EQ(sc.path.waypoints.size(), convoy::control::kMaxWaypoints);
  const std::string e = error_of(with_points(convoy::control::kMaxWaypoints + 1));
  EXPECT_NE(e.find("key 'path.points' has more than 512 points"), std::string::npos) << e;
}

}  // namespace

namespace {

std::string with_path(const std::string& path) {
  return "name: t\nduration_s: 10\ntrucks: 3\ntarget_speed: 4.0\npath: " + path + "\n";
}

// A path is kept whole or refused: one over the path's capacity used to lose its start in
// silence (the trucks began up to 2.7 km from the course), naming the limit.
TEST(Scenario, APathLongerThanThePathHoldsIsRefusedNamingTheLimit) {
  for (const char* p : {"{type: sine, length: 10000, amplitude: 3, wavelength: 40}", "{type: line, length: 1100}",
                        "{type: figure_eight, radius: 20, loops: 5}",
                        "{type: waypoints, closed: true, loops: 50, points: [[0, 0], [90000, 0], [90000, 5000]]}"}) {
    const std::string e = error_of(with_path(p));
    EXPECT_NE(e.find("my.yaml:5: key 'path': the path needs "), std::string::npos) << p << ": " << e;
    EXPECT_NE(e.find("more than a path holds (4096 points, 1023.75 m): make it shorter or use fewer loops"),
              std::string::npos)
        << e;
  }
  // Just inside: 1000 m of line is 4001 points.
  const auto sc = parse_scenario(with_path("{type: line, length: 1000}"), "my.yaml");
  auto path = std::make_unique<convoy::control::Path>();
  EXPECT_TRUE(convoy::control::build_path(sc.path, *path).ok());
  EXPECT_NEAR(path->length(), 1000.0, 1e-9);
}

TEST(Scenario, DegenerateWaypointsAreRefusedNamingThePoints) {
  std::string e = error_of(with_path("{type: waypoints, points: [[0, 0], [0, 0]]}"));
  EXPECT_NE(e.find("my.yaml:5: key 'path': the path waypoints 1 and 2 (counted from 1) are 0 m apart; consecutive "
                   "waypoints must be at least 0.1 m apart"),
            std::string::npos)
      << e;
  // A closed path's last point on its first: the join is a zero-length segment.
  e = error_of(with_path("{type: waypoints, closed: true, points: [[0, 0], [10, 0], [10, 10], [0, 0]]}"));
  EXPECT_NE(e.find("waypoints 4 and 1 (counted from 1) are 0 m apart"), std::string::npos) << e;
  e = error_of(with_path("{type: waypoints, points: [[0, 0], [0.5, 0]]}"));
  EXPECT_NE(e.find("the path is 0.5 m long; at least 1 m"), std::string::npos) << e;
}

}  // namespace

// The fault keys (app/sim/README.md, "Scenario files"): link.burst, link.outages,
// link.timeout_s, drop up to 1, leader_speed_profile, faults and check.
TEST(Scenario, FaultKeysAreRead) {
  const auto sc = parse_scenario(kGood + R"(link:
  drop: 1.0
  burst: {p_good_bad: 0.1, p_bad_good: 0.25, drop_bad: 0.9}
  outages: [[2, 3], {truck: 2, from_s: 4, to_s: 5.5}]
  timeout_s: 0.3
leader_speed_profile: [[0, 4.0], [5, 4.0], [5.1, 0.0]]
faults:
  - {kind: stall, truck: 2, at_s: 3, for_s: 2}
  - {kind: odometry_jump, truck: 3, at_s: 4, dx: 1.0, dy: -0.5}
  - {kind: solver_divergence, truck: 1, at_s: 5, for_s: 1}
check:
  min_gap_m: 0.4
  max_offset_m: 0.6
  stops:
    - {trucks: [1, 3], from_s: 5, by_s: 9, decel: 6, allowance_m: 2}
    - {trucks: [2], from_s: 5, by_s: 9.5, allowance_m: 3}
)",
                                 "my.yaml");
  EXPECT_DOUBLE_EQ(sc.link.drop, 1.0);
  EXPECT_TRUE(sc.link.burst.enabled);
  EXPECT_DOUBLE_EQ(sc.link.burst.p_good_bad, 0.1);
  EXPECT_DOUBLE_EQ(sc.link.burst.p_bad_good, 0.25);
  EXPECT_DOUBLE_EQ(sc.link.burst.drop_bad, 0.9);
  ASSERT_EQ(sc.link.outages.size(), 2u);
  EXPECT_EQ(sc.link.outages[0].truck, 0);  // every truck
  EXPECT_DOUBLE_EQ(sc.link.outages[0].from_s, 2.0);
  EXPECT_DOUBLE_EQ(sc.link.outages[0].to_s, 3.0);
  EXPECT_EQ(sc.link.outages[1].truck, 2);
  EXPECT_DOUBLE_EQ(sc.link.outages[1].to_s, 5.5);
  ASSERT_TRUE(sc.neighbour_timeout_s.has_value());
  EXPECT_DOUBLE_EQ(*sc.neighbour_timeout_s, 0.3);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 2.0), 4.0);
  EXPECT_DOUBLE_EQ(convoy::sim::target_speed_at(sc, 6.0), 0.0);
  ASSERT_EQ(sc.faults.size(), 3u);
  using Kind = convoy::sim::Fault::Kind;
  EXPECT_EQ(sc.faults[0].kind, Kind::kStall);
  EXPECT_EQ(sc.faults[0].truck, 2);
  EXPECT_TRUE(sc.faults[0].active(4.9));
  EXPECT_FALSE(sc.faults[0].active(5.0));
  EXPECT_EQ(sc.faults[1].kind, Kind::kOdometryJump);
  EXPECT_DOUBLE_EQ(sc.faults[1].dy, -0.5);
  EXPECT_TRUE(sc.faults[1].active(100.0));  // a jump stays
  EXPECT_EQ(sc.faults[2].kind, Kind::kSolverDivergence);
  ASSERT_TRUE(sc.check.has_value());
  EXPECT_DOUBLE_EQ(sc.check->min_gap_m, 0.4);
  EXPECT_DOUBLE_EQ(sc.check->max_offset_m, 0.6);
  ASSERT_EQ(sc.check->stops.size(), 2u);
  EXPECT_EQ(sc.check->stops[0].trucks, (std::vector<int>{1, 3}));
  EXPECT_DOUBLE_EQ(sc.check->stops[0].decel, 6.0);
  EXPECT_DOUBLE_EQ(sc.check->stops[1].decel, 0.0);  // the vehicle's limit
  EXPECT_DOUBLE_EQ(sc.check->stops[1].by_s, 9.5);

  // Without them: the link as before, no faults, no check, the truck file's timeout.
  const auto plain = parse_scenario(kGood, "my.yaml");
  EXPECT_FALSE(plain.link.burst.enabled);
  EXPECT_TRUE(plain.link.outages.empty());
  EXPECT_FALSE(plain.neighbour_timeout_s.has_value());
  EXPECT_TRUE(plain.faults.empty());
  EXPECT_FALSE(plain.check.has_value());
}

TEST(Scenario, FaultKeyErrorsNameFileLineAndKey) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"link: {drop: 1.5}\n", "my.yaml:7: key 'link.drop' = 1.5 is out of range; allowed [0, 1]"},
      {"link: {burst: {p_good_bad: 0.1, p_bad_good: 0.2}}\n", "my.yaml:7: missing key 'link.burst.drop_bad'"},
      {"link: {burst: {p_good_bad: 2, p_bad_good: 0.2, drop_bad: 1}}\n",
       "my.yaml:7: key 'link.burst.p_good_bad' = 2 is out of range; allowed [0, 1]"},
      {"link: {burst: {p_good_bad: 0.1, p_bad_good: 0, drop_bad: 1}}\n", "key 'link.burst.p_bad_good' = 0 is out of range"},
      {"link: {burst: {p_good_bad: 0.1, p_bad_good: 0.2, drop_bad: 1, drop_good: 0}}\n",
       "unknown key 'link.burst.drop_good'"},
      {"link: {burst: 0.3}\n", "my.yaml:7: key 'link.burst' must be a map"},
      {"link: {outages: [[3, 2]]}\n", "my.yaml:7: key 'link.outages[0]' needs to_s > from_s"},
      {"link: {outages: [[1, 2, 3]]}\n", "my.yaml:7: key 'link.outages[0]' must be [from_s, to_s] in seconds"},
      {"link: {outages: [[20, 30]]}\n", "my.yaml:7: key 'link.outages[0]' starts at or after duration_s"},
      {"link: {outages: [[1, nan]]}\n", "key 'link.outages[0][1]'"},
      {"link: {outages: [{truck: 4, from_s: 1, to_s: 2}]}\n",
       "my.yaml:7: key 'link.outages[0].truck' = 4 is out of range; allowed [1, 3]"},
      {"link: {outages: [{truck: 2, from: 1, to_s: 2}]}\n", "unknown key 'link.outages[0].from'"},
      {"link: {outages: 3}\n", "key 'link.outages' must be a list"},
      {"link: {timeout_s: 0.01}\n", "my.yaml:7: key 'link.timeout_s' = 0.01 is out of range; allowed [0.05, 5] s"},
      {"leader_speed_profile: [[2, 1.0], [1, 5.0]]\n", "my.yaml:7: key 'leader_speed_profile': times must increase"},
      {"leader_speed_profile: [[2, 11.0]]\n", "key 'leader_speed_profile': speeds are allowed [0, 10] m/s"},
      {"speed_profile: [[0, 1]]\nleader_speed_profile: [[0, 2]]\n",
       "my.yaml:8: keys 'speed_profile' and 'leader_speed_profile' both given"},
      {"faults: [{kind: meteor, truck: 2, at_s: 1}]\n",
       "my.yaml:7: key 'faults[0].kind' = meteor is not a fault kind; allowed stall, odometry_jump, solver_divergence, brake"},
      {"faults: [{kind: stall, at_s: 1, for_s: 1}]\n", "my.yaml:7: missing key 'faults[0].truck'"},
      {"faults: [{kind: stall, truck: 4, at_s: 1, for_s: 1}]\n",
       "my.yaml:7: key 'faults[0].truck' = 4 is out of range; allowed [1, 3]"},
      {"faults: [{kind: stall, truck: 2, at_s: 11, for_s: 1}]\n",
       "my.yaml:7: key 'faults[0].at_s' = 11 is out of range; allowed [0, 10] s"},
      {"faults: [{kind: stall, truck: 2, at_s: 1}]\n", "missing key 'faults[0].for_s'"},
      {"faults: [{kind: stall, truck: 2, at_s: 1, for_s: 1, dx: 1}]\n", "unknown key 'faults[0].dx'"},
      {"faults: [{kind: odometry_jump, truck: 2, at_s: 1, dx: 1000}]\n",
       "key 'faults[0].dx' = 1000 is out of range; allowed [-100, 100] m"},
      {"faults: [{kind: solver_divergence, truck: 2, at_s: 1, for_s: 0}]\n", "key 'faults[0].for_s' = 0 is out of range"},
      {"faults:\n  - kind: stall\n    truck: 2\n    truck: 3\n", "my.yaml:10: key 'faults[0].truck' given twice (first at line 9)"},
      {"faults: {kind: stall}\n", "key 'faults' must be a list"},
      {"check: {max_offset_m: 1}\n", "my.yaml:7: missing key 'check.min_gap_m'"},
      {"check: {min_gap_m: -1}\n", "key 'check.min_gap_m' = -1 is out of range; allowed [0, 100] m"},
      {"check: {min_gap_m: 1, gap: 2}\n", "unknown key 'check.gap'"},
      {"check: {min_gap_m: 1, stops: [{trucks: [1], from_s: 5, by_s: 4, allowance_m: 1}]}\n",
       "my.yaml:7: key 'check.stops[0].by_s' must be later than from_s"},
      {"check: {min_gap_m: 1, stops: [{trucks: [5], from_s: 5, by_s: 6, allowance_m: 1}]}\n",
       "key 'check.stops[0].trucks[0]' = 5 is out of range"},
      {"check: {min_gap_m: 1, stops: [{trucks: [], from_s: 5, by_s: 6, allowance_m: 1}]}\n",
       "key 'check.stops[0].trucks' must be a list of truck numbers"},
      {"check: {min_gap_m: 1, stops: [{trucks: [1], from_s: 5, by_s: 6}]}\n", "missing key 'check.stops[0].allowance_m'"},
      {"check: {min_gap_m: 1, stops: [{trucks: [1], from_s: 5, by_s: 6, allowance_m: 1, decel: 0}]}\n",
       "key 'check.stops[0].decel' = 0 is out of range; allowed [0.1, 20] m/s^2"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(kGood + c.text);
    EXPECT_NE(e.find(c.expect), std::string::npos) << "scenario tail:\n" << c.text << "error: " << e;
  }
}

// config/scenarios/faults/: the campaign's cases, plain scenario files with a check each.
TEST(Scenario, FaultScenariosLoadAndEachHasACheck) {
  int n = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(CONVOY_CONFIG_DIR) + "/scenarios/faults")) {
    const auto sc = convoy::sim::load_scenario(f.path().string());
    EXPECT_TRUE(sc.check.has_value()) << f.path();
    EXPECT_FALSE(sc.description.empty()) << f.path();
    ++n;
  }
  EXPECT_GE(n, 8);
}
