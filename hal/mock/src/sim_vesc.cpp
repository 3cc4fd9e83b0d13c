#include "convoy/hal/mock/sim_vesc.hpp"

#include <linux/can/error.h>
#include <time.h>

#include <algorithm>
#include <cmath>

#include "convoy/hal/socketcan/candump.hpp"

namespace convoy::hal::mock {

namespace {
constexpr double kStatusPeriodS = 0.02;   // the VESC's default CAN status rate, 50 Hz
constexpr double kInputVoltage = 11.1;    // [V] a 3S LiPo

void put_i32(can_frame& f, int at, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int k = 0; k < 4; ++k) f.data[at + k] = static_cast<std::uint8_t>(u >> (24 - 8 * k));
}
void put_i16(can_frame& f, int at, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  f.data[at] = static_cast<std::uint8_t>(u >> 8);
  f.data[at + 1] = static_cast<std::uint8_t>(u);
}
can_frame status_frame(vesc::Packet p, std::uint8_t id) {
  can_frame f{};
  f.can_id = vesc::make_id(p, id) | CAN_EFF_FLAG;
  f.len = 8;
  return f;
}
}  // namespace

SimVesc::SimVesc(int fd, const config::VescParams& p, double steer_max, const std::string& capture_file)
    : bus_(fd), id_(static_cast<std::uint8_t>(p.id)), drive_{p.gear_ratio, p.wheel_radius_m, p.motor_pole_pairs},
      p_(p), steer_max_(steer_max), command_timeout_s_(p.command_timeout_ms * 1e-3) {
  if (!capture_file.empty()) {
    capture_.reset(std::fopen(capture_file.c_str(), "w"));
    capture_failed_ = !capture_;
    // Its buffer now: stdio would allocate one at the first write, on the world thread.
    capture_buffer_.resize(1 << 16);
    if (capture_) std::setvbuf(capture_.get(), capture_buffer_.data(), _IOFBF, capture_buffer_.size());
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    epoch_realtime_s_ = static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  }
}

SimVescSetpoint SimVesc::step(double t, double wheel_speed, double dt, std::int64_t arrived_by_ns) {
  distance_m_ += wheel_speed * dt;
  bus_fault(t);
  // While the bus is off nothing crosses it; frames the driver sent wait in the socket
  // and are lost, as a real controller's TX queue is flushed at bus-off.
  for (;;) {
    if (!holding_) {
      if (bus_.receive(held_, held_at_ns_) != HalStatus::kOk) break;
      holding_ = true;
    }
    if (held_at_ns_ > arrived_by_ns) break;  // not sent yet at this step's time: later
    holding_ = false;
    if (bus_state_ != Bus::kOff) take(held_, t);
  }
  // The VESC's own timeout: no command for that long and it brakes to a stand.
  if (last_command_t_ >= 0.0 && t - last_command_t_ > command_timeout_s_) set_.speed = 0.0;
  if (bus_state_ != Bus::kOff && t + 1e-9 >= next_status_t_) {
    next_status_t_ = t + kStatusPeriodS;
    send_status(t, wheel_speed);
  }
  return set_;
}

void SimVesc::take(const can_frame& f, double t) {
  capture(f, t, "T");
  const vesc::Decoded d = vesc::decode(f);
  if (d.status != vesc::DecodeStatus::kOk || d.vesc_id != id_) return;
  switch (d.packet()) {
    case vesc::Packet::kSetRpm:
      set_.speed = std::max(0.0, vesc::speed_from_erpm(drive_, d.get(vesc::Field::kErpm)));
      break;
    case vesc::Packet::kSetCurrentBrake:
    case vesc::Packet::kSetCurrentHandbrake:
      set_.speed = 0.0;  // the speed loop brakes to a stand
      break;
    case vesc::Packet::kProcessShortBuffer:
      if (d.has(vesc::Field::kServo) && std::abs(p_.servo_per_rad) > 1e-9) {
        const double angle = (d.get(vesc::Field::kServo) - p_.servo_center) / p_.servo_per_rad;
        set_.steer = std::clamp(angle, -steer_max_, steer_max_);
      }
      return;  // the servo does not reset the motor's timeout
    default:
      return;
  }
  last_command_t_ = t;
  last_speed_command_ = set_.speed;
  ++commands_;
}

void SimVesc::send(const can_frame& f, double t) {
  capture(f, t, "R");
  (void)bus_.send(f);
}

void SimVesc::send_status(double t, double wheel_speed) {
  const double erpm = vesc::erpm_from_speed(drive_, wheel_speed);
  can_frame s = status_frame(vesc::Packet::kStatus, id_);
  put_i32(s, 0, static_cast<std::int32_t>(std::lround(erpm)));
  put_i16(s, 4, 0);  // motor current [A x 10]
  put_i16(s, 6, static_cast<std::int16_t>(std::lround(std::clamp(wheel_speed / 12.0, -1.0, 1.0) * 1000.0)));
  send(s, t);
  can_frame s5 = status_frame(vesc::Packet::kStatus5, id_);
  const double steps = distance_m_ / (2.0 * M_PI * drive_.wheel_radius_m) * drive_.gear_ratio *
                       drive_.motor_pole_pairs * vesc::kTachoStepsPerErev;
  put_i32(s5, 0, static_cast<std::int32_t>(std::lround(steps)));
  put_i16(s5, 4, static_cast<std::int16_t>(std::lround(kInputVoltage * 10.0)));
  send(s5, t);
}

// The kernel's part of a bus-off: an error frame, silence, then a restart notice.
void SimVesc::bus_fault(double t) {
  if (off_at_ < 0.0) return;
  can_frame e{};
  e.len = CAN_ERR_DLC;
  if (bus_state_ == Bus::kOn && t >= off_at_ && t < off_until_) {
    bus_state_ = Bus::kOff;
    e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
    send(e, t);
  } else if (bus_state_ == Bus::kOff && t >= off_until_) {
    bus_state_ = Bus::kRestarted;
    e.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
    send(e, t);
  }
}

void SimVesc::capture(const can_frame& f, double t, const char* dir) {
  if (!capture_) return;
  const auto text = candump::format_frame(f);
  // candump -l -x: "(time) iface id#data R|T"; R = received by the truck, T = sent by it.
  std::fprintf(capture_.get(), "(%.6f) can0 %.*s %s\n", epoch_realtime_s_ + t, static_cast<int>(text.size),
               text.chars.data(), dir);
}

}  // namespace convoy::hal::mock
