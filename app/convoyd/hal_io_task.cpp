// The HAL task: reads the devices, publishes the ego state, and is the one place that
// commands the actuators. It forwards control's command unless the stall guard has
// tripped, the command is stale, or the process is stopping; then it stops the truck
// itself, so a wedged control task cannot keep the truck moving.
#include <algorithm>
#include <cmath>

#include "convoy/stack/controlled_stop.hpp"
#include "convoyd/process.hpp"

namespace convoy::convoyd {

namespace {

// The last line before the actuators: finite and within the vehicle's limits.
hal::ActuatorCommand within_limits(hal::ActuatorCommand c, const control::VehicleParams& v, FaultCounters& f) {
  if (!std::isfinite(c.speed) || !std::isfinite(c.steer)) {
    f.nonfinite_at_hal.fetch_add(1, std::memory_order_relaxed);
    return {0.0, 0.0};
  }
  c.speed = std::clamp(c.speed, 0.0, v.speed_max);
  c.steer = std::clamp(c.steer, -v.steer_max, v.steer_max);
  return c;
}

// What hal_io keeps between periods: the newest reading of each device.
struct DeviceState {
  EgoSample ego;
  std::uint32_t motor_faults = 0, steering_faults = 0;
  std::uint32_t odom_faults = 0;  // held, so a control period (4 of ours) cannot miss them
  double odom_faults_until = -1.0;  // [s] mission time
};

// The odometry's faults are reported on one sample; control reads every fourth.
constexpr double kHoldOdometryFaultsS = 0.1;

void read_devices(hal::Backend& hal, DeviceState& d, Channels& ch) {
  hal::MotorStatus ms;
  if (hal.motor().read(ms) == hal::HalStatus::kOk) {
    d.ego.speed_measured = ms.speed;
    d.motor_faults = ms.faults;
  }
  hal::SteeringStatus ss;
  if (hal.steering().read(ss) == hal::HalStatus::kOk) {
    d.ego.steer_measured = ss.angle;
    d.steering_faults = ss.faults;
  }
  d.ego.faults = d.motor_faults | d.steering_faults;
  (void)hal.imu().read(d.ego.imu);
  if (hal.odometry().read(d.ego.odom) == hal::HalStatus::kOk) {
    if (d.ego.odom.faults != 0) {
      d.odom_faults = d.ego.odom.faults;
      d.odom_faults_until = d.ego.odom.t + kHoldOdometryFaultsS;
    }
    if (d.ego.odom.t <= d.odom_faults_until) d.ego.odom.faults |= d.odom_faults;
    ch.ego.store(d.ego);
  }
  hal::GroundTruth truth;
  if (hal.truth(truth)) ch.truth.store(truth);
}

}  // namespace

void hal_io_task(Process& p) {
  const Setup& su = p.setup;
  hal::Backend& hal = *su.backend;
  const double dt = static_cast<double>(task(TaskId::kHalIo).spec.period_ns) * 1e-9;
  const auto stale_ns = static_cast<std::int64_t>(su.cfg.runtime.stall_ms * 1e6);
  const auto& vehicle = su.cfg.controller.vehicle;
  stack::ControlledStop stop;
  bool commanded = false;
  DeviceState dev;
  const EgoSample& ego = dev.ego;
  Channels& ch = p.ch;
  periodic(p, TaskId::kHalIo, task(TaskId::kHalIo).spec.period_ns, [&](std::int64_t) {
    read_devices(hal, dev, ch);
    CommandSample c;
    const bool have = ch.command.load(c);
    const bool fresh = have && runtime::now_ns() - c.release_ns <= stale_ns;
    hal::ActuatorCommand out{};
    if (p.lifecycle() >= Lifecycle::kStopping) {
      out = {0.0, ego.steer_measured};  // stop now; the speed loop brakes within traction
      p.faults.shutdown_stops.fetch_add(1, std::memory_order_relaxed);
    } else if (ch.guard_trip.load(std::memory_order_acquire) != 0 || (commanded && !fresh)) {
      if (!stop.active()) stop.start(ego.speed_measured, ego.steer_measured, su.cfg.runtime.stop_decel);
      out = stop.next(dt);
      // Never more than the truck has now: after a stall (the process stopped) the stop
      // starts from the speed read before it, while the VESC's own timeout has braked the
      // truck meanwhile, and the ramp would drive a standing truck off again.
      out.speed = std::min(out.speed, std::max(0.0, ego.speed_measured));
    } else if (fresh) {
      stop.clear();
      out = c.cmd;
    } else {
      return;  // control has not commanded yet: the actuators stay untouched
    }
    commanded = true;
    out = within_limits(out, vehicle, p.faults);
    const bool ok = hal.motor().command_speed(out.speed) == hal::HalStatus::kOk &&
                    hal.steering().command_angle(out.steer) == hal::HalStatus::kOk;
    if (!ok) p.faults.hal_send_errors.fetch_add(1, std::memory_order_relaxed);
  });
}

}  // namespace convoy::convoyd
