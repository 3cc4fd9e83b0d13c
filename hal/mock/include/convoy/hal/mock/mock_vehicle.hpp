#pragma once
// One truck's devices, simulated: the motor controller and the odometry of a single
// vehicle in the mock world, behind the same interfaces the real drivers implement.
// convoyd's HAL I/O task owns it and advances its physics to the current time.
#include <cstdint>

#include "convoy/hal/devices.hpp"
#include "convoy/hal/mock/world.hpp"

namespace convoy::hal::mock {

class MockVehicle final : public MotorController, public OdometrySource {
 public:
  MockVehicle(const WorldParams& world, const TruckParams& truck, const TruckTruth& start);

  // Physics up to time t [s] (the world's clock starts at 0), at most `max_steps`
  // steps per call so a late caller cannot stall on catch-up.
  void advance_to(double t, int max_steps = 400);

  [[nodiscard]] HalStatus send(const ActuatorCommand& cmd) override;
  [[nodiscard]] HalStatus read(MotorStatus& out) override;
  [[nodiscard]] HalStatus read(Odometry& out) override;

  [[nodiscard]] const TruckTruth& truth() const { return world_.truth(0); }
  [[nodiscard]] double time() const { return world_.time(); }
  [[nodiscard]] std::uint64_t commands() const { return commands_; }
  [[nodiscard]] const ActuatorCommand& last_command() const { return last_; }
  [[nodiscard]] std::size_t collisions() const { return world_.collisions().size(); }

 private:
  World world_;
  ActuatorCommand last_{};
  std::uint64_t commands_ = 0;
  double last_odometry_t_ = -1.0;
};

}  // namespace convoy::hal::mock
