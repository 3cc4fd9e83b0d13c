#include "convoy/station/joystick_map.hpp"

#include <algorithm>
#include <cmath>

namespace convoy::station {

JoystickMap::JoystickMap(const JoystickMapping& m, AxisRange speed, AxisRange steer)
    : m_(m), speed_range_(speed), steer_range_(steer) {}

double JoystickMap::deflection(std::int32_t value, AxisRange r, bool inverted, double dead_zone) {
  const double half = (static_cast<double>(r.max) - static_cast<double>(r.min)) / 2.0;
  if (!(half > 0.0)) return 0.0;
  const double centre = (static_cast<double>(r.max) + static_cast<double>(r.min)) / 2.0;
  double n = std::clamp((static_cast<double>(value) - centre) / half, -1.0, 1.0);
  if (inverted) n = -n;
  const double a = std::abs(n);
  if (a <= dead_zone) return 0.0;
  return std::copysign((a - dead_zone) / (1.0 - dead_zone), n);
}

JoyCommand JoystickMap::sticks() const {
  const double v = deflection(speed_value_, speed_range_, m_.speed.inverted, m_.dead_zone);
  const double s = deflection(steer_value_, steer_range_, m_.steer.inverted, m_.dead_zone);
  return {std::max(0.0, v) * m_.speed.full, s * m_.steer.full};
}

JoyCommand JoystickMap::command() const { return state_ == State::kDriving ? sticks() : JoyCommand{}; }

void JoystickMap::start(std::int32_t speed_value, std::int32_t steer_value, bool deadman_held, double t) {
  pend_speed_ = speed_value;
  pend_steer_ = steer_value;
  pend_held_ = deadman_held;
  // Held already when the station opens the device: not a press the operator made for
  // this station. Driving waits for a release and a press.
  need_release_ = deadman_held;
  state_ = State::kWaiting;
  lost_ = Lost::kNone;
  commit(t);
}

void JoystickMap::commit(double t) {
  speed_value_ = pend_speed_;
  steer_value_ = pend_steer_;
  held_ = pend_held_;
  dropped_ = false;
  last_event_t_ = t;
  if (state_ == State::kLost) {
    if (lost_ == Lost::kDevice || held_) return;  // a timeout is over only with the dead-man released
    lost_ = Lost::kNone;
  }
  if (!held_) need_release_ = false;
  state_ = held_ && !need_release_ ? State::kDriving : State::kStopped;
}

bool JoystickMap::feed(const input_event& ev, double t) {
  if (state_ == State::kLost && lost_ == Lost::kDevice) return false;
  const State before_state = state_;
  const JoyCommand before = command();
  last_event_t_ = t;
  if (ev.type == EV_SYN && ev.code == SYN_DROPPED) {
    // The open frame is incomplete: forget it, stop until a whole frame is read.
    pend_speed_ = speed_value_;
    pend_steer_ = steer_value_;
    pend_held_ = held_;
    dropped_ = true;
    if (state_ != State::kLost) state_ = State::kWaiting;
  } else if (ev.type == EV_SYN && ev.code == SYN_REPORT) {
    commit(t);
  } else if (ev.type == EV_ABS) {
    if (ev.code == m_.speed.code) pend_speed_ = ev.value;
    if (ev.code == m_.steer.code) pend_steer_ = ev.value;
  } else if (ev.type == EV_KEY && ev.code == m_.deadman) {
    pend_held_ = ev.value != 0;  // 1 pressed, 2 auto-repeat (held), 0 released
  }
  return state_ != before_state || !(command() == before);
}

bool JoystickMap::tick(double t) {
  if (state_ != State::kDriving || !(m_.timeout_s > 0.0) || t - last_event_t_ <= m_.timeout_s) return false;
  state_ = State::kLost;
  lost_ = Lost::kTimeout;
  return true;
}

void JoystickMap::lose() {
  state_ = State::kLost;
  lost_ = Lost::kDevice;
}

const char* to_string(JoystickMap::State s) {
  switch (s) {
    case JoystickMap::State::kWaiting: return "waiting";
    case JoystickMap::State::kStopped: return "stopped";
    case JoystickMap::State::kDriving: return "driving";
    case JoystickMap::State::kLost: return "lost";
  }
  return "?";
}

}  // namespace convoy::station
