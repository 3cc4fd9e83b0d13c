#pragma once
// A simulated VESC on the far end of the mock backend's CAN socketpair: it decodes the
// frames the real driver (socketcan::VescLink) sends, turns them into the simulated
// truck's speed and steering setpoints, and answers with STATUS and STATUS_5 frames at
// the VESC's usual 50 Hz. Like the firmware, it brakes the motor to a stand when no
// command came for its timeout (vesc.command_timeout_ms, the firmware's
// APPCONF_TIMEOUT_MSEC, with a timeout brake current set). It can also play the kernel's part of a bus-off
// (an error frame, silence, then CAN_ERR_RESTARTED) and record the bus as `candump -l`.
// Runs on the mock's world thread; not real-time (the capture writes a file).
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "convoy/config/truck_config.hpp"
#include "convoy/hal/socketcan/can_bus.hpp"
#include "convoy/hal/socketcan/vesc_codec.hpp"

namespace convoy::hal::mock {

struct SimVescSetpoint {
  double speed = 0.0;  // [m/s] what the speed loop is told
  double steer = 0.0;  // [rad]
};

class SimVesc {
 public:
  // `fd`: its end of the socketpair (borrowed). `steer_max`: the servo's mechanical limit.
  SimVesc(int fd, const config::VescParams& p, double steer_max, const std::string& capture_file);

  // One physics step at world time t [s] with the truck's true wheel speed: take the
  // frames that came, answer at the status rate. Returns the setpoint now in force.
  // `arrived_by_ns`: the step's end on CLOCK_MONOTONIC. A frame that arrived later waits
  // for the step it arrived in, so a world catching up on a backlog (its process was
  // stopped) does not apply today's commands to the past. Default: every frame waiting.
  SimVescSetpoint step(double t, double wheel_speed, double dt,
                       std::int64_t arrived_by_ns = std::numeric_limits<std::int64_t>::max());

  // Fault injection: from `at` for `duration` seconds the bus is off.
  void inject_bus_off(double at, double duration) {
    off_at_ = at;
    off_until_ = at + duration;
  }

  [[nodiscard]] double last_speed_command() const { return last_speed_command_; }
  [[nodiscard]] std::uint64_t commands() const { return commands_; }
  [[nodiscard]] bool capture_failed() const { return capture_failed_; }

 private:
  void take(const can_frame& f, double t);
  void send(const can_frame& f, double t);
  void send_status(double t, double wheel_speed);
  void bus_fault(double t);
  void capture(const can_frame& f, double t, const char* dir);

  socketcan::CanBus bus_;
  std::uint8_t id_;
  vesc::Drivetrain drive_;
  config::VescParams p_;
  double steer_max_;
  double command_timeout_s_;
  SimVescSetpoint set_;
  can_frame held_{};  // the first frame that arrived after the step being simulated
  std::int64_t held_at_ns_ = 0;
  bool holding_ = false;
  double last_command_t_ = -1.0;
  double next_status_t_ = 0.0;
  double distance_m_ = 0.0;
  double last_speed_command_ = 0.0;
  std::uint64_t commands_ = 0;
  double off_at_ = -1.0, off_until_ = -1.0;
  enum class Bus : std::uint8_t { kOn, kOff, kRestarted } bus_state_ = Bus::kOn;
  std::vector<char> capture_buffer_;  // before the FILE that uses it, so it outlives it
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> capture_;
  bool capture_failed_ = false;
  double epoch_realtime_s_ = 0.0;  // the capture's timestamps: realtime at world time 0
};

}  // namespace convoy::hal::mock
