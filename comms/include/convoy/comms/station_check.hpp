#pragma once
// The receive side of the station's commands to truck 1, without DDS: every command is
// checked here and taken whole or refused whole, with a reason, counted. A refused
// command changes nothing: the truck keeps the command it had. Pure and allocation-free
// (the waypoints are only read), so it is unit-tested on its own.
#include <array>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace convoy::comms {

enum class CommandReject : std::uint8_t {
  kForeignConvoy,    // convoy_id is not ours
  kNonFinite,        // NaN/Inf in the speed or steering
  kKind,             // neither a speed command (0) nor a joystick (1)
  kSpeed,            // target speed outside [0, this truck's speed_max]
  kSteer,            // joystick steering beyond this truck's steer_max
  kWaypointCount,    // more waypoints than a path holds, or a mission of one
  kWaypointRange,    // a waypoint not finite or farther than max_coordinate_m from the origin
  kWaypointSpacing,  // two consecutive waypoints closer than min_spacing_m or farther apart than max_spacing_m
  kRateLimit,        // more commands than max_rate_hz allows
  kCount
};
inline constexpr std::size_t kCommandRejectReasons = static_cast<std::size_t>(CommandReject::kCount);
[[nodiscard]] const char* to_string(CommandReject r);

struct CommandLimits {
  double speed_max = 10.0;         // [m/s] this truck's vehicle.speed_max
  double steer_max = 0.45;         // [rad] its vehicle.steer_max
  std::size_t max_waypoints = 512;  // control::kMaxWaypoints
  double min_spacing_m = 0.05;     // [m]
  double max_spacing_m = 50.0;     // [m] a mission in rooms and corridors; a longer leg is a typo or worse
  double max_coordinate_m = 1e5;   // [m]
  double max_rate_hz = 10.0;       // [1/s] the station sends twice a second, an operator a few more...
  double burst = 5.0;              // ...and this many at once
};

class StationCheck {
 public:
  StationCheck(std::uint32_t convoy_id, const CommandLimits& limits) : convoy_id_(convoy_id), l_(limits) {}

  // The command as received at recv_mono_ns (CLOCK_MONOTONIC): nothing when it may be
  // taken, else why not (counted).
  std::optional<CommandReject> check(std::uint32_t convoy_id, std::uint8_t kind, double target_speed, double steer,
                                     const std::vector<std::pair<double, double>>& waypoints,
                                     std::int64_t recv_mono_ns);

  [[nodiscard]] std::uint64_t rejected(CommandReject r) const { return rejected_[static_cast<std::size_t>(r)]; }
  [[nodiscard]] std::uint64_t rejected_total() const;
  [[nodiscard]] const CommandLimits& limits() const { return l_; }

 private:
  std::optional<CommandReject> reject(CommandReject r) {
    ++rejected_[static_cast<std::size_t>(r)];
    return r;
  }

  std::uint32_t convoy_id_;
  CommandLimits l_;
  std::array<std::uint64_t, kCommandRejectReasons> rejected_{};
  double tokens_ = 0.0;
  std::int64_t tokens_ns_ = 0;
  bool started_ = false;
};

}  // namespace convoy::comms
