#include "convoy/comms/station_check.hpp"

#include <algorithm>
#include <cmath>

namespace convoy::comms {

const char* to_string(CommandReject r) {
  switch (r) {
    case CommandReject::kForeignConvoy: return "foreign_convoy";
    case CommandReject::kNonFinite: return "non_finite";
    case CommandReject::kKind: return "unknown_kind";
    case CommandReject::kSpeed: return "speed";
    case CommandReject::kSteer: return "steer";
    case CommandReject::kWaypointCount: return "waypoint_count";
    case CommandReject::kWaypointRange: return "waypoint_range";
    case CommandReject::kWaypointSpacing: return "waypoint_spacing";
    case CommandReject::kRateLimit: return "rate_limit";
    case CommandReject::kCount: break;
  }
  return "unknown";
}

std::uint64_t StationCheck::rejected_total() const {
  std::uint64_t n = 0;
  for (auto c : rejected_) n += c;
  return n;
}

std::optional<CommandReject> StationCheck::check(std::uint32_t convoy_id, std::uint8_t kind, double target_speed,
                                                 double steer, const std::vector<std::pair<double, double>>& waypoints,
                                                 std::int64_t recv_mono_ns) {
  if (convoy_id != convoy_id_) return reject(CommandReject::kForeignConvoy);
  // The rate limit first: a flood of commands must not cost more than it allows.
  if (!started_) {
    started_ = true;
    tokens_ = l_.burst;
    tokens_ns_ = recv_mono_ns;
  }
  const double refill = static_cast<double>(recv_mono_ns - tokens_ns_) * 1e-9 * l_.max_rate_hz;
  if (refill > 0.0) {
    tokens_ = std::min(l_.burst, tokens_ + refill);
    tokens_ns_ = recv_mono_ns;
  }
  if (tokens_ < 1.0) return reject(CommandReject::kRateLimit);
  tokens_ -= 1.0;

  if (!std::isfinite(target_speed) || !std::isfinite(steer)) return reject(CommandReject::kNonFinite);
  if (kind != 0 && kind != 1) return reject(CommandReject::kKind);
  if (target_speed < 0.0 || target_speed > l_.speed_max) return reject(CommandReject::kSpeed);
  if (kind == 1 && std::abs(steer) > l_.steer_max) return reject(CommandReject::kSteer);
  if (waypoints.empty()) return std::nullopt;
  if (waypoints.size() < 2 || waypoints.size() > l_.max_waypoints) return reject(CommandReject::kWaypointCount);
  for (std::size_t k = 0; k < waypoints.size(); ++k) {
    const auto& [x, y] = waypoints[k];
    if (!std::isfinite(x) || !std::isfinite(y) || std::hypot(x, y) > l_.max_coordinate_m) {
      return reject(CommandReject::kWaypointRange);
    }
    if (k > 0) {
      const double d = std::hypot(x - waypoints[k - 1].first, y - waypoints[k - 1].second);
      if (d < l_.min_spacing_m || d > l_.max_spacing_m) return reject(CommandReject::kWaypointSpacing);
    }
  }
  return std::nullopt;
}

}  // namespace convoy::comms
