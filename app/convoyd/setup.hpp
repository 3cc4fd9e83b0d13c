#pragma once
// convoyd's command line and init: everything that parses, allocates, opens or can fail
// happens here, before any actuator is touched.
#include <cstdint>
#include <string>

#include "convoy/config/config_dir.hpp"
#include "convoyd/process.hpp"

namespace convoy::convoyd {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;  // the process cannot vouch for itself (self-test failed)
inline constexpr int kExitStartup = 2;   // bad command line, config, scenario or device

struct Options {
  std::string config_file = config::default_config_dir() + "/truck.yaml";
  std::string hal;               // empty: the truck file's `hal`
  std::string scenario_file = config::default_config_dir() + "/scenarios/infinity.yaml";
  double profile_s = 0.0;
  std::string profile_json;
  std::string log_file;          // FILE.mcap: the field log; FILE.csv: one line per control period
  std::string log_dir;           // a new field log in DIR, named by truck and start time
  std::string command_line;      // for the log's metadata
  bool status = false;
  std::uint64_t seed = 1;
  int truck = 0;                 // > 0 overrides truck.index
  int convoy_size = 0;           // > 0 overrides truck.convoy_size
  std::uint32_t convoy_id = 1;
  std::uint32_t domain = 42;     // the convoy's DDS domain, apart from the ROS 2 side's (devices.odometry_domain, 0)
  std::string dds_config;        // Cyclone XML file; empty = Cyclone's defaults
  std::string comms = "dds";     // dds | off
  // DDS Security: this truck's identity directory (toolchain/convoy-keys makes one per
  // truck); empty: /etc/convoy/dds/truck-<index>. no_security: a plain participant.
  std::string security_dir;
  bool no_security = false;
  std::string inject_stall;      // "T:MS"
  double inject_alloc_s = -1.0;  // fault injection: one heap allocation in control at T
  std::string inject_bus_off;    // "T:MS": the simulated CAN bus goes off (mock HAL)
  std::string can_capture;       // mock HAL: write the simulated CAN bus as candump -l
  double inject_slow_start_ms = 0.0;  // fault injection: init takes this much longer (a slow device)
  std::string mock_start;        // mock HAL: "X,Y,YAW" where the vehicle stands at start (a restarted truck)
};

// A start-up failure, phrased for the operator.
struct StartupError {
  std::string message;
};

// Throws StartupError.
[[nodiscard]] Setup init(const Options& o);

}  // namespace convoy::convoyd
