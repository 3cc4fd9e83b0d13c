#pragma once
// The joystick's mapping file (config/joystick.yaml) for convoy-station --joystick, read
// through config's strict YAML reader: every key required, unknown keys refused, errors
// name the file, the line, the key and the allowed range (config::ConfigError).
// Start-up code only.
#include <string>

#include "convoy/station/joystick_map.hpp"

namespace convoy::station {

// The speed and steering the station itself allows (its `joy V STEER` command's bounds,
// the wire's): truck 1 refuses more than its own vehicle.speed_max and steer_max.
inline constexpr double kMaxJoySpeed = 12.0;  // [m/s]
inline constexpr double kMaxJoySteer = 0.8;   // [rad]

[[nodiscard]] JoystickMapping parse_joystick_config(const std::string& text, const std::string& source);
[[nodiscard]] JoystickMapping load_joystick_config(const std::string& path);

// "ABS_Y", "BTN_TL": libevdev's names of evdev codes.
[[nodiscard]] std::string abs_name(unsigned code);
[[nodiscard]] std::string key_name(unsigned code);

}  // namespace convoy::station
