// The controller YAML: the shipped file loads; bad files are refused with file, line,
// key and allowed range in the message. Also the YAML reader every file goes through
// (keys given twice), and the struct defaults against the shipped file.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "convoy/config/controller_config.hpp"
#include "convoy/config/truck_config.hpp"
#include "convoy/config/yaml_reader.hpp"

using convoy::config::ConfigError;
using convoy::config::parse_controller_config;

namespace {

const std::string kDir = CONVOY_CONFIG_DIR;

std::string file_text(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f) << path;
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string shipped() { return file_text(kDir + "/controller.yaml"); }

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_controller_config(text, "truck.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

// `text` with `line` inserted as a new line right after the line holding `needle`.
std::string with_line_after(std::string text, const std::string& needle, const std::string& line) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return text.insert(text.find('\n', pos) + 1, line + "\n");
}

// The truck file parsed as if it were config/truck.yaml, so controller_file resolves.
std::string truck_error_of(const std::string& text) {
  try {
    (void)convoy::config::parse_truck_config(text, kDir + "/truck.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ControllerConfig, ShippedFileLoadsWithItsValues) {
  const auto p = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  EXPECT_DOUBLE_EQ(p.vehicle.wheelbase_m, 0.33);
  EXPECT_DOUBLE_EQ(p.dt, 0.02);
  EXPECT_EQ(p.horizon, 40);
  EXPECT_EQ(p.solver.max_iterations, 1);
  EXPECT_DOUBLE_EQ(p.gains.q_lead(1), 4.0);
  EXPECT_DOUBLE_EQ(p.gains.r(1), 40.0);
}

TEST(ControllerConfig, EverySchemaKeyIsDocumentedInTheShippedFile) {
  const std::string text = shipped();
  for (const auto& s : convoy::config::controller_schema()) {
    const std::string key = std::string(s.key).substr(std::string(s.key).rfind('.') + 1);
    const auto pos = text.find("  " + key + ":");
    ASSERT_NE(pos, std::string::npos) << s.key;
    const std::string line = text.substr(pos, text.find('\n', pos) - pos);
    EXPECT_NE(line.find("allowed"), std::string::npos) << "no range comment for " << s.key;
  }
}

TEST(ControllerConfig, OutOfRangeNamesFileLineKeyAndRange) {
  const std::string text = replaced(shipped(), "wheelbase_m: 0.33", "wheelbase_m: 7.5");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(line_of(text, "wheelbase_m: 7.5"))), std::string::npos) << e;
  EXPECT_NE(e.find("vehicle.wheelbase_m"), std::string::npos) << e;
  EXPECT_NE(e.find("[0.1, 2] m"), std::string::npos) << e;
}

TEST(ControllerConfig, VectorElementOutOfRangeNamesTheIndex) {
  const std::string text = replaced(shipped(), "q_lead: [4.0, 4.0, 0.0, 0.2]", "q_lead: [4.0, 4.0, -1.0, 0.2]");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("cost.q_lead[2]"), std::string::npos) << e;
  EXPECT_NE(e.find(":" + std::to_string(line_of(text, "q_lead:"))), std::string::npos) << e;
}

TEST(ControllerConfig, UnknownMissingWrongTypeAndUnsupported) {
  const std::string base = shipped();
  std::string e = error_of(replaced(base, "  lambda1:", "  lambda_one:"));
  EXPECT_NE(e.find("unknown key 'convoy.lambda_one'"), std::string::npos) << e;
  e = error_of(replaced(base, "  lambda1: 0.2 ", "  "));
  EXPECT_NE(e.find("missing key 'convoy.lambda1'"), std::string::npos) << e;
  e = error_of(replaced(base, "horizon: 40", "horizon: forty"));
  EXPECT_NE(e.find("must be a number"), std::string::npos) << e;
  EXPECT_NE(e.find("control.horizon"), std::string::npos) << e;
  e = error_of(replaced(base, "horizon: 40", "horizon: 30"));
  EXPECT_NE(e.find("allowed 20, 40 or 80"), std::string::npos) << e;
  e = error_of(replaced(base, "max_iterations: 1 ", "max_iterations: 2.5 "));
  EXPECT_NE(e.find("whole numbers"), std::string::npos) << e;
  e = error_of(replaced(base, "r: [0.1, 40.0]", "r: [0.1]"));
  EXPECT_NE(e.find("list of 2 numbers"), std::string::npos) << e;
  e = error_of("vehicle: [1, 2\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  EXPECT_THROW((void)convoy::config::load_controller_config("/nonexistent/controller.yaml"), ConfigError);
}

// yaml-cpp keeps the first of two equal keys and nothing reads the second: without the
// check, the truck below would run with stall_ms 100 and the 99999 would never even be
// range-checked. Refused, naming both lines.
TEST(DuplicateKeys, ScalarGivenTwiceInATruckFileNamesTheKeyAndBothLines) {
  const std::string text = with_line_after(file_text(kDir + "/truck.yaml"), "  stall_ms: 100.0", "  stall_ms: 99999");
  const int first = line_of(text, "stall_ms: 100.0");
  const std::string e = truck_error_of(text);
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(first + 1) + ": key 'runtime.stall_ms' given twice (first at line " +
                   std::to_string(first) + ")"),
            std::string::npos)
      << e;
}

TEST(DuplicateKeys, TopLevelScalarGivenTwice) {
  const std::string text = with_line_after(file_text(kDir + "/truck.yaml"), "controller_file: controller.yaml",
                                           "controller_file: other.yaml");
  const int first = line_of(text, "controller_file: controller.yaml");
  const std::string e = truck_error_of(text);
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(first + 1) + ": key 'controller_file' given twice (first at line " +
                   std::to_string(first) + ")"),
            std::string::npos)
      << e;
}

TEST(DuplicateKeys, NestedKeyGivenTwiceInTheControllerFile) {
  const std::string text = with_line_after(shipped(), "  wheelbase_m: 0.33", "  wheelbase_m: 0.5");
  const int first = line_of(text, "wheelbase_m: 0.33");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(first + 1) +
                   ": key 'vehicle.wheelbase_m' given twice (first at line " + std::to_string(first) + ")"),
            std::string::npos)
      << e;
}

// A second `vehicle:` section was read as nothing at all: its keys are known, so nothing
// complained, and every lookup found the first section.
TEST(DuplicateKeys, SectionGivenTwice) {
  std::string text = shipped();
  const int first = line_of(text, "vehicle:");
  text += "\nvehicle:\n  wheelbase_m: 0.5\n";
  const int second = static_cast<int>(std::count(text.begin(), text.end(), '\n')) - 1;
  const std::string e = error_of(text);
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(second) + ": key 'vehicle' given twice (first at line " +
                   std::to_string(first) + ")"),
            std::string::npos)
      << e;
  // The same in a truck file: a second runtime section.
  std::string truck = file_text(kDir + "/truck.yaml");
  const int truck_first = line_of(truck, "runtime:");
  truck += "runtime:\n  stall_ms: 99999\n";
  const int truck_second = static_cast<int>(std::count(truck.begin(), truck.end(), '\n')) - 1;
  const std::string te = truck_error_of(truck);
  EXPECT_NE(te.find("truck.yaml:" + std::to_string(truck_second) + ": key 'runtime' given twice (first at line " +
                    std::to_string(truck_first) + ")"),
            std::string::npos)
      << te;
}

// The reader itself, below the depth any schema reaches: maps in maps, maps in lists,
// flow style (both on one line).
TEST(DuplicateKeys, ReaderRefusesThemAtEveryDepth) {
  auto parse_error = [](const std::string& text) {
    try {
      (void)convoy::config::yaml::Document::parse(text, "x.yaml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(parse_error("a:\n  b:\n    c: 1\n    d: 2\n    c: 3\n"),
            "x.yaml:5: key 'a.b.c' given twice (first at line 3)");
  EXPECT_EQ(parse_error("a:\n  - {k: 1}\n  - {k: 1, j: 2, k: 3}\n"),
            "x.yaml:3: key 'a[1].k' given twice (first at line 3)");
  EXPECT_EQ(parse_error("a: 1\nb: {c: {d: 1}}\n\"a\": 2\n"), "x.yaml:3: key 'a' given twice (first at line 1)");
  // Equal names in different maps are not duplicates.
  EXPECT_EQ(parse_error("a: {k: 1}\nb: {k: 1}\nc: [{k: 1}, {k: 2}]\n"), "");
  // Keys that are not names, and an alias that contains itself (yaml-cpp builds a cycle).
  EXPECT_NE(parse_error("? [a, b]\n: 1\n").find("x.yaml:1: a key must be a plain name"), std::string::npos);
  EXPECT_NE(parse_error("a: &x {b: *x}\n").find("key 'a.b' is an alias of a list or map that contains it"),
            std::string::npos);
}

// Every shipped file still loads through the stricter reader (the scenarios also load in
// test_scenario).
TEST(DuplicateKeys, ShippedFilesHaveNone) {
  const auto truck = convoy::config::load_truck_config(kDir + "/truck.yaml");
  EXPECT_EQ(truck.controller_file, kDir + "/controller.yaml");
  (void)convoy::config::load_controller_config(kDir + "/controller.yaml");
  int scenarios = 0;
  for (const auto& f : std::filesystem::directory_iterator(kDir + "/scenarios")) {
    if (!f.is_regular_file()) continue;  // scenarios/faults/: test_scenario loads those
    EXPECT_NO_THROW((void)convoy::config::yaml::Document::parse(file_text(f.path().string()), f.path().string()))
        << f.path();
    ++scenarios;
  }
  EXPECT_EQ(scenarios, 12);  // the paper's eight, Algorithm 1's three and string_stability
}

// Defaults in one place: the struct defaults in control/ are controller.yaml's values,
// so code that starts from ControllerParams{} runs the trucks' tuning. The file is the
// truth; when it is retuned, this fails until the defaults follow.
TEST(ControllerConfig, DefaultConstructedParamsEqualTheShippedFile) {
  const convoy::control::ControllerParams shipped_params =
      convoy::config::load_controller_config(kDir + "/controller.yaml");
  const convoy::control::ControllerParams defaults{};
  EXPECT_TRUE(defaults.vehicle == shipped_params.vehicle) << "VehicleParams";
  EXPECT_TRUE(defaults.gains == shipped_params.gains) << "ConvoyGains";
  EXPECT_TRUE(defaults.solver == shipped_params.solver) << "ControllerParams::solver";
  EXPECT_TRUE(defaults == shipped_params);
}

namespace {

// Only a regular file of bounded size is read, and nothing blocks: /dev/zero would grow
// without end, a FIFO with no writer would hang in open().
TEST(ReadFile, RefusesDevicesFifosDirectoriesAndHugeFiles) {
  using convoy::config::ConfigError;
  using convoy::config::yaml::read_file;
  auto error_of = [](const std::string& path) {
    try {
      (void)read_file(path, "truck config");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of("/dev/zero"), "/dev/zero: truck config is not a regular file");
  EXPECT_EQ(error_of("/tmp"), "/tmp: truck config is not a regular file");
  const std::string fifo = ::testing::TempDir() + "convoy_fifo_" + std::to_string(getpid());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_of(fifo), fifo + ": truck config is not a regular file");
  unlink(fifo.c_str());
  const std::string big = ::testing::TempDir() + "convoy_big_" + std::to_string(getpid()) + ".yaml";
  { std::ofstream(big) << std::string(convoy::config::yaml::kMaxFileBytes + 1, '#'); }
  EXPECT_NE(error_of(big).find("is larger than"), std::string::npos);
  unlink(big.c_str());
  EXPECT_NE(error_of("/nonexistent/x.yaml").find("/nonexistent/x.yaml: cannot open truck config"), std::string::npos);
}

}  // namespace

// --- planner ----------------------------------------------------------------------------

TEST(ControllerConfig, PlannerKeyOutOfRangeNamesFileLineKeyAndRange) {
  struct Case {
    const char* from;
    const char* to;
    const char* key;
    const char* range;
  };
  const Case cases[] = {
      {"margin_m: 0.10 ", "margin_m: 1.5 ", "planner.margin_m", "[0, 1] m"},
      {"steer_max: 0.25 ", "steer_max: 0.9 ", "planner.steer_max", "[0.01, 0.8] rad"},
      {"free_checks_to_leave: 5 ", "free_checks_to_leave: 0 ", "planner.free_checks_to_leave", "[1, 1000]"},
      {"lambda3: 0.1 ", "lambda3: -0.1 ", "planner.lambda3", "[0, 10] 1/m"},
      {"solver_iterations: 2 ", "solver_iterations: 101 ", "planner.solver_iterations", "[1, 100]"},
      {"enabled: 1 ", "enabled: 2 ", "planner.enabled", "[0, 1]"},
  };
  for (const Case& c : cases) {
    const std::string text = replaced(shipped(), c.from, c.to);
    const std::string e = error_of(text);
    EXPECT_NE(e.find("truck.yaml:" + std::to_string(line_of(text, c.to))), std::string::npos) << c.key << ": " << e;
    EXPECT_NE(e.find(std::string("'") + c.key + "'"), std::string::npos) << e;
    EXPECT_NE(e.find(c.range), std::string::npos) << c.key << ": " << e;
  }
  // A vector element: the index named.
  const std::string text = replaced(shipped(), "q_path: [4.0, 4.0, 1.0, 1.0]", "q_path: [4.0, 4.0, 1.0, -1.0]");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("planner.q_path[3]"), std::string::npos) << e;
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(line_of(text, "q_path:"))), std::string::npos) << e;
}

TEST(ControllerConfig, MoreThan256PlannerPathsAreRefusedNamingSecondSteerLevels) {
  // 64 x 5 = 320 paths, each level count within its own range.
  std::string text = replaced(shipped(), "first_steer_levels: 9 ", "first_steer_levels: 64 ");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("planner.second_steer_levels"), std::string::npos) << e;
  EXPECT_NE(e.find("320"), std::string::npos) << e;
  EXPECT_NE(e.find("256"), std::string::npos) << e;
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(line_of(text, "second_steer_levels:"))), std::string::npos) << e;
  // Exactly 256 (64 x 4) is allowed.
  text = replaced(text, "second_steer_levels: 5 ", "second_steer_levels: 4 ");
  EXPECT_EQ(error_of(text), "");
  const auto p = parse_controller_config(text, "truck.yaml");
  EXPECT_EQ(p.planner.paths.first_steer_levels * p.planner.paths.second_steer_levels, 256);
}

TEST(ControllerConfig, TooManyPlannerSamplesAreRefusedNamingTheSpacing) {
  const std::string text = replaced(replaced(shipped(), "path_length_m: 4.0 ", "path_length_m: 20.0 "),
                                    "sample_spacing_m: 0.1 ", "sample_spacing_m: 0.05 ");  // 401 samples
  const std::string e = error_of(text);
  EXPECT_NE(e.find("planner.sample_spacing_m"), std::string::npos) << e;
  EXPECT_NE(e.find("truck.yaml:" + std::to_string(line_of(text, "sample_spacing_m:"))), std::string::npos) << e;
}

// The planner's section of the defaults: PlannerParams{} is the file's (the whole-struct
// comparison above covers it too; this names the part that differs).
TEST(ControllerConfig, DefaultPlannerParamsEqualTheShippedFile) {
  const auto shipped_params = convoy::config::load_controller_config(kDir + "/controller.yaml");
  const convoy::control::PlannerParams defaults{};
  EXPECT_TRUE(defaults.paths == shipped_params.planner.paths) << "LocalPlannerParams";
  EXPECT_TRUE(defaults == shipped_params.planner) << "PlannerParams";
  // ...and the file's values are the ones read, not the defaults left untouched.
  EXPECT_DOUBLE_EQ(shipped_params.planner.paths.steer_max, 0.25);
  EXPECT_EQ(shipped_params.planner.paths.first_steer_levels, 9);
  EXPECT_DOUBLE_EQ(shipped_params.planner.previous_weight, 0.1);
  const std::string text = replaced(shipped(), "previous_weight: 0.1 ", "previous_weight: 0.7 ");
  EXPECT_DOUBLE_EQ(parse_controller_config(text, "truck.yaml").planner.previous_weight, 0.7);
  const std::string off = replaced(shipped(), "enabled: 1 ", "enabled: 0 ");
  EXPECT_FALSE(parse_controller_config(off, "truck.yaml").planner.enabled);
}
