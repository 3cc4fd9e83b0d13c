#include "convoy/station/joystick_config.hpp"

#include <libevdev/libevdev.h>

#include "convoy/config/yaml_reader.hpp"

namespace convoy::station {
namespace {

namespace yaml = config::yaml;

// An evdev code by its name, of the given type; the message says what was expected.
std::uint16_t code_of(const yaml::MapView& v, const char* name, unsigned type, const char* what) {
  const std::string text = v.text(name);
  const int code = libevdev_event_code_from_name(type, text.c_str());
  if (code < 0) {
    v.fail(v.get(name), "key '" + v.key(name) + "' = '" + text + "' is not " + what);
  }
  return static_cast<std::uint16_t>(code);
}

bool flag(const yaml::MapView& v, const char* name) {
  (void)v.get(name);  // required: "missing key"
  return v.boolean_or(name, false);
}

AxisMapping axis(const yaml::MapView& v, const char* full_key, double max, const char* unit) {
  v.allow_only({"axis", "inverted", full_key});
  AxisMapping a;
  a.code = code_of(v, "axis", EV_ABS, "an evdev absolute axis (ABS_X, ABS_Y, ABS_RX, ABS_RY, ...)");
  a.inverted = flag(v, "inverted");
  a.full = v.number(full_key, yaml::Range{0.01, max, unit});
  return a;
}

}  // namespace

std::string abs_name(unsigned code) {
  const char* n = libevdev_event_code_get_name(EV_ABS, code);
  return n ? n : "ABS_" + std::to_string(code);
}

std::string key_name(unsigned code) {
  const char* n = libevdev_event_code_get_name(EV_KEY, code);
  return n ? n : "KEY_" + std::to_string(code);
}

JoystickMapping parse_joystick_config(const std::string& text, const std::string& source) {
  const yaml::Document doc = yaml::Document::parse(text, source);
  if (!doc.root().IsMap()) doc.fail("expected a map with speed, steer, deadman, dead_zone and timeout_s");
  const yaml::MapView root(doc, doc.root(), "");
  root.allow_only({"speed", "steer", "deadman", "dead_zone", "timeout_s"});
  JoystickMapping m;
  m.speed = axis(root.map("speed"), "full_speed", kMaxJoySpeed, "m/s");
  m.steer = axis(root.map("steer"), "full_steer", kMaxJoySteer, "rad");
  if (m.speed.code == m.steer.code) {
    root.fail(root.map("steer").get("axis"),
              "key 'steer.axis' = '" + abs_name(m.steer.code) + "' is the speed axis too (speed.axis)");
  }
  m.deadman = code_of(root, "deadman", EV_KEY, "an evdev button (BTN_TL, BTN_TR, BTN_SOUTH, ...)");
  m.dead_zone = root.number("dead_zone", yaml::Range{0.0, 0.5, "-"});
  m.timeout_s = root.number("timeout_s", yaml::Range{0.0, 5.0, "s"});
  if (m.timeout_s > 0.0 && m.timeout_s < 0.05) {
    root.fail(root.get("timeout_s"), "key 'timeout_s' = " + root.get("timeout_s").Scalar() +
                                         " is out of range; allowed 0 (off) or [0.05, 5] s");
  }
  return m;
}

JoystickMapping load_joystick_config(const std::string& path) {
  return parse_joystick_config(yaml::read_file(path, "joystick config"), path);
}

}  // namespace convoy::station
