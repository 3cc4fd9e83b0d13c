#pragma once
// convoy-log replay: the recorded inputs of a field log, period by period, through a
// stack::Truck built from the config files the log carries (or a changed controller
// file), and every command compared bit for bit with the one the truck sent.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/log_file.hpp"

namespace convoy::logtool {

struct ReplayOptions {
  std::string controller_text;  // not empty: replaces the logged controller.yaml
  std::string controller_source = "the log's controller.yaml";
  std::string truck_text;       // not empty: replaces the logged truck.yaml (its controller_file is not read)
  std::string truck_source = "the log's truck.yaml";
};

struct ReplayMismatch {
  std::uint64_t period = 0;
  double t = 0.0;
  double recorded_speed = 0, recorded_steer = 0, replayed_speed = 0, replayed_steer = 0;
  std::uint8_t recorded_mode = 0, replayed_mode = 0;
};

struct ReplayResult {
  std::uint64_t records = 0;          // periods replayed
  std::uint64_t mismatches = 0;       // ...whose command differs in any bit
  std::uint64_t mode_mismatches = 0;  // ...whose mode differs
  std::optional<ReplayMismatch> first_mismatch;
  std::uint64_t gaps = 0;             // periods missing from the log (dropped): replay is exact only before the first
  std::optional<std::uint64_t> first_gap;  // the period after which one was missing
  std::uint64_t missing_grids = 0;    // grids a period used that the log does not hold
  std::uint64_t missing_missions = 0;
  std::string recorded_version, controller_source, truck_source;
  std::string recorded_arch, replaying_arch;  // uname -m there and here: libm may round differently across them
};

// Throws std::runtime_error naming what is missing (config files, a first segment).
[[nodiscard]] ReplayResult replay(const std::vector<fieldlog::LogFile>& segments, const ReplayOptions& o);
[[nodiscard]] nlohmann::ordered_json to_json(const ReplayResult& r);

}  // namespace convoy::logtool
