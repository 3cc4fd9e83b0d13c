#pragma once
// The station's joystick device: the thin part over libevdev. It opens an evdev device
// (/dev/input/eventN), checks it has the mapped axes and dead-man button, reads their
// ranges and current state, and hands every event it reads to a JoystickMap
// (joystick_map.hpp), which holds every decision.
#include <linux/input.h>

#include <array>
#include <memory>
#include <stdexcept>
#include <string>

#include "convoy/station/joystick_map.hpp"

struct libevdev;

namespace convoy::station {

// Opening or finding a device failed; the message names the path.
class JoystickError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where the reader loop (pump) takes events from: non-blocking, one at a time.
class EventSource {
 public:
  enum class Read { kEvent, kNone, kGone };
  virtual ~EventSource() = default;
  // kEvent: `ev` holds the next event; kNone: nothing ready now; kGone: the device or
  // stream ended or failed (`why` says how).
  virtual Read next(input_event& ev, std::string& why) = 0;
  [[nodiscard]] virtual int fd() const = 0;
};

class EvdevJoystick final : public EventSource {
 public:
  // JoystickError: "PATH: cannot open (No such file or directory)", "PATH: not an evdev
  // device (...)", "PATH (NAME): has no ABS_RX (steer.axis)".
  static std::unique_ptr<EvdevJoystick> open(const std::string& path, const JoystickMapping& m);
  // The first DIR/event* (by number) that has the mapping's axes and button.
  static std::unique_ptr<EvdevJoystick> open_auto(const JoystickMapping& m, const std::string& dir = "/dev/input");

  ~EvdevJoystick() override;
  EvdevJoystick(const EvdevJoystick&) = delete;
  EvdevJoystick& operator=(const EvdevJoystick&) = delete;

  // Reads through libevdev. After a SYN_DROPPED, libevdev re-reads the device
  // (LIBEVDEV_READ_FLAG_SYNC) and hands out what changed, with a SYN_REPORT only when
  // something did; the events before the drop it had already taken are in its state but
  // were never in a whole frame. So the re-read always ends with one frame of our own:
  // the mapped axes' and the button's values as libevdev now holds them, then SYN_REPORT.
  Read next(input_event& ev, std::string& why) override;
  [[nodiscard]] int fd() const override { return fd_; }

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] AxisRange speed_range() const { return speed_range_; }
  [[nodiscard]] AxisRange steer_range() const { return steer_range_; }
  // The state at open, for JoystickMap::start.
  [[nodiscard]] std::int32_t speed_value() const { return speed_value_; }
  [[nodiscard]] std::int32_t steer_value() const { return steer_value_; }
  [[nodiscard]] bool deadman_held() const { return deadman_held_; }

 private:
  EvdevJoystick() = default;
  int fd_ = -1;
  ::libevdev* dev_ = nullptr;
  bool syncing_ = false;
  std::uint16_t speed_code_ = 0, steer_code_ = 0, deadman_code_ = 0;
  std::array<input_event, 4> state_frame_{};  // see next()
  std::size_t state_next_ = 0, state_size_ = 0;
  std::string path_, name_;
  AxisRange speed_range_, steer_range_;
  std::int32_t speed_value_ = 0, steer_value_ = 0;
  bool deadman_held_ = false;
};

// Seconds on CLOCK_MONOTONIC: the clock pump and JoystickMap run on.
[[nodiscard]] double mono_s();

struct PumpResult {
  bool changed = false;   // the command or the state changed
  bool lost_now = false;  // the joystick was lost in this call
  std::string why;        // how, when lost_now
};

// One turn of the reader loop: waits up to wait_ms for the source, feeds every event
// ready to `map` at the time it was read, then checks the timeout. A lost device is
// not read again.
PumpResult pump(EventSource& src, JoystickMap& map, int wait_ms);

}  // namespace convoy::station
