// config/truck.yaml: the shipped file loads with its controller file; bad files are
// refused with file, line, key and allowed range.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "convoy/config/truck_config.hpp"

using convoy::config::ConfigError;
using convoy::config::parse_truck_config;

namespace {

const std::string kDir = CONVOY_CONFIG_DIR;

std::string shipped() {
  std::ifstream f(kDir + "/truck.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// Parsed as if it were a file in config/, so controller_file resolves.
std::string error_of(const std::string& text) {
  try {
    (void)parse_truck_config(text, kDir + "/edited.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TruckConfig, ShippedFileLoadsWithItsControllerFile) {
  const auto c = parse_truck_config(shipped(), kDir + "/truck.yaml");
  EXPECT_EQ(c.runtime.truck_index, 1);
  EXPECT_EQ(c.runtime.convoy_size, 1);
  EXPECT_EQ(c.runtime.stall_missed_deadlines, 3);
  EXPECT_DOUBLE_EQ(c.runtime.stall_ms, 100.0);
  EXPECT_EQ(c.controller_file, kDir + "/controller.yaml");
  EXPECT_DOUBLE_EQ(c.controller.dt, 0.02);  // the controller file was read
}

// Code built on VescParams{} runs the shipped drive train, not another one.
TEST(TruckConfig, VescDefaultsEqualTheShippedFile) {
  const auto c = parse_truck_config(shipped(), kDir + "/truck.yaml");
  EXPECT_EQ(c.vesc, convoy::config::VescParams{});
  EXPECT_EQ(c.devices, convoy::config::DeviceParams{});
  EXPECT_EQ(c.lidar, convoy::config::LidarParams{});
  EXPECT_EQ(c.perception, convoy::config::PerceptionParams{});
  EXPECT_EQ(c.hal, "mock");
}

TEST(TruckConfig, PerceptionKeysAreCheckedTogether) {
  std::string e = error_of(replaced(shipped(), "  grid_cell_m: 0.1 ", "  grid_cell_m: 0.05"));
  EXPECT_NE(e.find("perception.grid_cell_m is 400 cells, more than the grid's 256 per side"), std::string::npos) << e;
  e = error_of(replaced(replaced(shipped(), "  max_range_m: 100.0 ", "  max_range_m: 2 "), "  min_range_m: 0.4 ", "  min_range_m: 3 "));
  EXPECT_NE(e.find("key 'lidar.min_range_m' must be below lidar.max_range_m"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "  enabled: 1 ", "  enabled: 2 "));
  EXPECT_NE(e.find("perception.enabled"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "  cloud_topic: convoy/points_masked", "  cloud_topic:"));
  EXPECT_NE(e.find("perception.cloud_topic"), std::string::npos) << e;
}

TEST(TruckConfig, DeviceNamesAreRequiredAndMustBeNames) {
  std::string e = error_of(replaced(shipped(), "  can_interface: can0", "  # gone"));
  EXPECT_NE(e.find("missing key 'devices.can_interface'"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "imu_device: /dev/ttyACM0", "imu_device: [a, b]"));
  EXPECT_NE(e.find("key 'devices.imu_device' must be a name"), std::string::npos) << e;
}

TEST(TruckConfig, ServoLimitsOutOfOrderAreRefused) {
  const std::string e = error_of(replaced(shipped(), "servo_min: 0.1 ", "servo_min: 0.95"));
  EXPECT_NE(e.find("key 'vesc.servo_min' must be below vesc.servo_max"), std::string::npos) << e;
  EXPECT_NE(error_of(replaced(shipped(), "id: 5 ", "id: 254")).find("key 'vesc.id' = 254 is out of range"),
            std::string::npos);
}

// The VESC's own command timeout, as set in VESC Tool: 0 (the firmware's "never") and
// anything beyond 10 s are refused; the firmware's default of 1 s is allowed.
TEST(TruckConfig, CommandTimeoutIsRequiredAndBounded) {
  std::string e = error_of(replaced(shipped(), "command_timeout_ms: 100.0", "command_timeout_ms: 0"));
  EXPECT_NE(e.find("edited.yaml:44: key 'vesc.command_timeout_ms' = 0 is out of range; allowed [20, 10000] ms"),
            std::string::npos)
      << e;
  e = error_of(replaced(shipped(), "command_timeout_ms: 100.0", "command_timeout_ms: .nan"));
  EXPECT_NE(e.find("vesc.command_timeout_ms"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "  command_timeout_ms: 100.0", "  # gone"));
  EXPECT_NE(e.find("missing key 'vesc.command_timeout_ms'"), std::string::npos) << e;
  const auto c = parse_truck_config(replaced(shipped(), "command_timeout_ms: 100.0", "command_timeout_ms: 1000"),
                                    kDir + "/edited.yaml");
  EXPECT_DOUBLE_EQ(c.vesc.command_timeout_ms, 1000.0);
}

TEST(TruckConfig, OutOfRangeValueNamesLineKeyAndRange) {
  const std::string e = error_of(replaced(shipped(), "stall_missed_deadlines: 3", "stall_missed_deadlines: 0"));
  EXPECT_NE(e.find("edited.yaml:13: key 'runtime.stall_missed_deadlines' = 0 is out of range; allowed whole "
                   "numbers in [1, 50]"),
            std::string::npos)
      << e;
}

TEST(TruckConfig, IndexBeyondConvoySizeIsRefused) {
  const std::string e = error_of(replaced(shipped(), "index: 1 ", "index: 3 "));
  EXPECT_NE(e.find("key 'truck.index' = 3 exceeds truck.convoy_size = 1"), std::string::npos) << e;
}

TEST(TruckConfig, UnknownMissingKeysAndMissingControllerFile) {
  std::string e = error_of(replaced(shipped(), "stop_decel:", "stop_decl:"));
  EXPECT_NE(e.find("unknown key 'runtime.stop_decl'"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "  shutdown_stop_s: 0.2", "  # removed"));
  EXPECT_NE(e.find("missing key 'runtime.shutdown_stop_s'"), std::string::npos) << e;
  e = error_of(replaced(shipped(), "controller_file: controller.yaml", "controller_file: nope.yaml"));
  EXPECT_NE(e.find(kDir + "/nope.yaml: cannot open controller config"), std::string::npos) << e;
  // An error in the controller file names that file.
  e = error_of(replaced(shipped(), "controller_file: controller.yaml", "controller_file: truck.yaml"));
  EXPECT_NE(e.find(kDir + "/truck.yaml"), std::string::npos) << e;
}

}  // namespace
