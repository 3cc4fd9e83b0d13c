// Scenario files: the shipped eight load; bad files are refused with file, line, key
// and allowed values.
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
    const auto sc = convoy::sim::load_scenario(f.path().string());
    auto path = std::make_unique<convoy::control::Path>();
    convoy::control::build_path(sc.path, *path);
    EXPECT_GT(path->length(), 50.0) << f.path();
    ++n;
  }
  EXPECT_EQ(n, 8);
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
