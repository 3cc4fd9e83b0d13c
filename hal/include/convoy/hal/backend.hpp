#pragma once
// A HAL backend: the set of devices of one truck, chosen by name (factory.hpp), with the
// lifecycle of ros2_control's hardware components:
//
//   configure(config)  parse, allocate, open devices; may fail, error() says why
//   activate(epoch)    start streaming; from now on device calls are real-time safe
//   deactivate()       stop streaming and release what activate started (idempotent)
//
// convoyd sees only this interface and the device interfaces (devices.hpp).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convoy/config/truck_config.hpp"
#include "convoy/hal/can_tap.hpp"
#include "convoy/hal/devices.hpp"
#include "convoy/hal/lidar_mount.hpp"
#include "convoy/lockfree/seqlock.hpp"
#include "convoy/world/world.hpp"

namespace convoy::hal {

enum class ReturnType : std::uint8_t { kOk, kError };  // ros2_control's return_type

// The other trucks where the simulated world has them, for a simulated LiDAR to see.
// convoyd --hal mock fills it from the other trucks' SimTruth topic (their simulated
// ground truth), never from the states they publish: the LiDAR check of what the
// neighbours claim must not see what they claim.
inline constexpr int kMaxSceneTrucks = 16;
struct SceneTrucks {
  int n = 0;
  std::array<int, kMaxSceneTrucks> index{};             // 1-based truck index
  std::array<world::TruckTruth, kMaxSceneTrucks> truth{};
  std::array<double, kMaxSceneTrucks> t{};              // mission clock of each sample [s]
};

// For simulated backends: the world this truck lives in and where it starts.
struct SimulatedTruck {
  world::WorldParams world;
  world::TruckParams truck;
  world::TruckTruth start;
  std::string can_capture;  // not empty: write the simulated bus's frames here (candump -l)
  double bus_off_at_s = -1.0;   // fault injection: the bus goes off at this time...
  double bus_off_for_s = 0.0;   // ...for this long, then restarts
  // The other trucks (written by the host, read by the world thread); null: none.
  const lockfree::Seqlock<SceneTrucks>* others = nullptr;
  // The simulated LiDAR (a VLP-16 on the truck at `lidar_mount`) sends its data packets to
  // 127.0.0.1:lidar_port, where the host's driver listens; 0: no LiDAR.
  std::uint16_t lidar_port = 0;
  LidarMount lidar_mount{};
  double lidar_dropout = 0.0;  // probability a ray that hits something gives no return, [0, 1)
};

struct BackendConfig {
  int truck_index = 1;
  double speed_max = 10.0;  // [m/s] the vehicle's limit (vehicle.speed_max)
  double steer_max = 0.45;  // [rad]
  config::VescParams vesc;        // the motor controller, drive train and servo
  config::DeviceParams devices;   // where the real devices are
  std::optional<SimulatedTruck> simulated;  // required by the mock backend
  CanTap* can_tap = nullptr;  // shown the motor controller's CAN frames (the field log); null: none
};

class Backend {
 public:
  virtual ~Backend() = default;
  [[nodiscard]] virtual std::string_view name() const = 0;

  [[nodiscard]] virtual ReturnType configure(const BackendConfig& config) = 0;
  // `epoch_ns`: CLOCK_MONOTONIC at mission time 0; sample times count from it.
  [[nodiscard]] virtual ReturnType activate(std::int64_t epoch_ns) = 0;
  virtual ReturnType deactivate() = 0;
  // Why the last configure or activate failed.
  [[nodiscard]] const std::string& error() const { return error_; }

  // Valid after a successful configure.
  [[nodiscard]] virtual MotorController& motor() = 0;
  [[nodiscard]] virtual Steering& steering() = 0;
  [[nodiscard]] virtual Imu& imu() = 0;
  [[nodiscard]] virtual OdometrySource& odometry() = 0;
  // Ground truth where the backend knows it (simulation); false otherwise. Real-time safe.
  [[nodiscard]] virtual bool truth(GroundTruth& /*out*/) { return false; }
  // Named figures for the run report, read after deactivate (may allocate).
  [[nodiscard]] virtual std::vector<std::pair<std::string, double>> diagnostics() const { return {}; }

 protected:
  ReturnType fail(std::string why) {
    error_ = std::move(why);
    return ReturnType::kError;
  }

 private:
  std::string error_;
};

}  // namespace convoy::hal
