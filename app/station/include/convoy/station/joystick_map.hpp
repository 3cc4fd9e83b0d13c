#pragma once
// The joystick's evdev events turned into truck 1's joystick command (LeaderCmd kind 1:
// speed and steering). Pure and allocation-free: the station's device reader
// (joystick_device.hpp) feeds it every event it reads with the time it read it, and the
// tests feed it recorded sequences of struct input_event.
//
// Frames: evdev groups events into frames closed by SYN_REPORT; values are taken only
// when their frame closes. SYN_DROPPED (the kernel's buffer overflowed) throws away the
// open frame and stops the truck until the next SYN_REPORT (the device reader then
// hands over the device's current state as one frame, which is taken).
//
// The dead-man button: while it is not held the command is speed 0, steering 0.
//
// Losing the joystick (the reader calls lose() on ENODEV, a read error or end of
// stream; tick() finds no event for longer than timeout_s while the dead-man is held)
// is State::kLost: the command is a stop, and the station sends it once and then nothing
// (truck 1's own station-silence timeout then holds it stopped). A lost device stays
// lost; after a timeout the joystick is taken again once a frame shows the dead-man
// released (the operator lets go and presses again), never straight back into driving.
#include <linux/input.h>

#include <cstdint>

namespace convoy::station {

struct AxisMapping {
  std::uint16_t code = ABS_Y;  // EV_ABS code
  bool inverted = false;       // true: the axis' minimum is full deflection
  double full = 0.0;           // command at full deflection: speed [m/s] or steering [rad]
};

struct JoystickMapping {
  AxisMapping speed{ABS_Y, true, 2.0};   // forward only: the other half of the stick is 0
  AxisMapping steer{ABS_X, true, 0.45};  // positive steering is to the left
  std::uint16_t deadman = BTN_TL;        // EV_KEY code
  double dead_zone = 0.1;                // [-] fraction of the half range around the centre
  double timeout_s = 0.5;                // [s] no event this long with the dead-man held: lost; 0: off
};

// An axis' range as the device reports it (struct input_absinfo's minimum and maximum).
struct AxisRange {
  std::int32_t min = -32768;
  std::int32_t max = 32767;
};

struct JoyCommand {
  double speed = 0.0;  // [m/s], >= 0
  double steer = 0.0;  // [rad]
  bool operator==(const JoyCommand&) const = default;
};

class JoystickMap {
 public:
  enum class State : std::uint8_t {
    kWaiting,  // no frame yet, or a SYN_DROPPED's until the next SYN_REPORT: stop
    kStopped,  // the dead-man released: stop
    kDriving,  // the dead-man held: the sticks drive
    kLost,     // see above: stop once, then silence
  };
  enum class Lost : std::uint8_t { kNone, kDevice, kTimeout };

  JoystickMap(const JoystickMapping& m, AxisRange speed, AxisRange steer);

  // The device's state when it was opened (absinfo values, the button's state): taken as
  // a frame at t [s].
  void start(std::int32_t speed_value, std::int32_t steer_value, bool deadman_held, double t);

  // One event read at t [s] (the reader's monotonic clock, not the event's time stamp).
  // True when the command or the state changed.
  bool feed(const input_event& ev, double t);

  // The timeout at t [s]; true when it made the joystick lost just now.
  bool tick(double t);

  // The device is gone (ENODEV, a read error, end of stream).
  void lose();

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] Lost lost_by() const { return lost_; }
  // The command to send: the sticks' while driving, else a stop.
  [[nodiscard]] JoyCommand command() const;
  // The sticks alone, as mapped from the last frame taken (dead zone, inversion, scale).
  [[nodiscard]] JoyCommand sticks() const;
  [[nodiscard]] bool deadman_held() const { return held_; }

  // One axis value mapped to [-1, 1] around the centre of its range, dead zone removed
  // and the rest rescaled to reach 1 at full deflection; inverted flips the sign.
  [[nodiscard]] static double deflection(std::int32_t value, AxisRange r, bool inverted, double dead_zone);

 private:
  void commit(double t);

  JoystickMapping m_;
  AxisRange speed_range_, steer_range_;
  // Taken (last SYN_REPORT) and pending (the open frame) values.
  std::int32_t speed_value_ = 0, steer_value_ = 0;
  bool held_ = false;
  std::int32_t pend_speed_ = 0, pend_steer_ = 0;
  bool pend_held_ = false;
  bool dropped_ = false;  // after SYN_DROPPED, until the next SYN_REPORT
  bool need_release_ = false;  // held at start or at a timeout: drive only after a release
  State state_ = State::kWaiting;
  Lost lost_ = Lost::kNone;
  double last_event_t_ = 0.0;
};

[[nodiscard]] const char* to_string(JoystickMap::State s);

}  // namespace convoy::station
