// The controller YAML: the shipped file loads; bad files are refused with file, line,
// key and allowed range in the message.
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "convoy/config/controller_config.hpp"

using convoy::config::ConfigError;
using convoy::config::parse_controller_config;

namespace {

std::string shipped() {
  std::ifstream f(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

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

}  // namespace

TEST(ControllerConfig, ShippedFileLoadsWithItsValues) {
  const auto p = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  EXPECT_DOUBLE_EQ(p.vehicle.wheelbase_m, 0.33);
  EXPECT_DOUBLE_EQ(p.dt, 0.02);
  EXPECT_EQ(p.horizon, 40);
  EXPECT_EQ(p.solver.max_iterations, 1);
  EXPECT_DOUBLE_EQ(p.gains.q_lead(1), 4.0);
  EXPECT_DOUBLE_EQ(p.gains.r(1), 20.0);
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
  e = error_of(replaced(base, "r: [0.1, 20.0]", "r: [0.1]"));
  EXPECT_NE(e.find("list of 2 numbers"), std::string::npos) << e;
  e = error_of("vehicle: [1, 2\n");
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  EXPECT_THROW((void)convoy::config::load_controller_config("/nonexistent/controller.yaml"), ConfigError);
}
