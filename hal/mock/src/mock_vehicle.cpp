#include "convoy/hal/mock/mock_vehicle.hpp"

#include <cmath>

namespace convoy::hal::mock {

MockVehicle::MockVehicle(const WorldParams& world, const TruckParams& truck, const TruckTruth& start)
    : world_(world, {truck}, {start}) {}

void MockVehicle::advance_to(double t, int max_steps) {
  const double dt = world_.params().dt;
  for (int k = 0; k < max_steps && world_.time() + 0.5 * dt <= t; ++k) world_.advance(dt);
}

HalStatus MockVehicle::send(const ActuatorCommand& cmd) {
  // A real motor controller refuses a frame it cannot parse; so does this one.
  if (!std::isfinite(cmd.speed) || !std::isfinite(cmd.steer) || cmd.speed < 0.0) return HalStatus::kFault;
  world_.command(0, cmd);
  last_ = cmd;
  ++commands_;
  return HalStatus::kOk;
}

HalStatus MockVehicle::read(MotorStatus& out) {
  out = world_.motor(0);
  return HalStatus::kOk;
}

HalStatus MockVehicle::read(Odometry& out) {
  if (world_.time() <= last_odometry_t_) return HalStatus::kNoData;
  out = world_.odometry(0);
  last_odometry_t_ = out.t;
  return HalStatus::kOk;
}

}  // namespace convoy::hal::mock
