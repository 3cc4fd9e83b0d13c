#pragma once
// The words for a path that check_path refuses, the same wherever a path comes from (a
// scenario file, the station's command line). Allocates: start-up and tools only.
#include <cstdio>
#include <string>

#include "convoy/control/path_spec.hpp"

namespace convoy::stack {

// Empty when the path is fine.
[[nodiscard]] inline std::string path_problem(const control::PathCheck& c) {
  using P = control::PathCheck::Problem;
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  switch (c.problem) {
    case P::kNone:
      return "";
    case P::kTooFewWaypoints:
      return "needs at least 2 waypoints, has " + num(c.value);
    case P::kWaypointsTooClose:
      return "waypoints " + std::to_string(c.index + 1) + " and " + std::to_string(c.next + 1) + " (counted from 1) are " +
             num(c.value) + " m apart; consecutive waypoints must be at least " + num(control::kMinWaypointSpacing) +
             " m apart";
    case P::kTooShort:
      return "is " + num(c.value) + " m long; at least " + num(control::kMinPathLength) + " m";
    case P::kTooLong:
      return "needs " + std::to_string(c.points) + " points at " + num(control::kPathSpacing) + " m (about " +
             num(c.value) + " m), more than a path holds (" + std::to_string(control::Path::kCapacity) + " points, " +
             num(static_cast<double>(control::Path::kCapacity - 1) * control::kPathSpacing) +
             " m): make it shorter or use fewer loops";
  }
  return "";
}

}  // namespace convoy::stack
