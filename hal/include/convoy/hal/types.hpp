#pragma once
// What a truck's devices report and accept. The real drivers (CAN motor controller,
// IMU/odometry) and the mock world emit and take exactly these structs, so the per-truck
// stack cannot tell a laptop from a truck.
#include <cstdint>

namespace convoy::hal {

enum class HalStatus : std::uint8_t {
  kOk,
  kNoData,  // nothing new since the last read
  kStale,   // data older than the device's timeout
  kFault,   // device reports a fault; see the fault flags
};

// Ego state estimate (odometry / state estimator), world frame, rear-axle reference.
struct Odometry {
  double t = 0.0;     // sample time [s], the source's monotonic clock
  double px = 0.0;    // [m]
  double py = 0.0;    // [m]
  double yaw = 0.0;   // [rad], counter-clockwise from +x, continuous (not wrapped)
  double v = 0.0;     // forward speed [m/s]
};

// Motor controller feedback.
struct MotorStatus {
  double t = 0.0;          // sample time [s]
  double speed = 0.0;      // measured wheel speed [m/s]
  double steer = 0.0;      // measured (servo) steering angle [rad]
  std::uint32_t faults = 0;
};

// Command to the motor controller: a speed setpoint and a steering angle.
struct ActuatorCommand {
  double speed = 0.0;  // [m/s], >= 0
  double steer = 0.0;  // [rad], positive turns left
};

}  // namespace convoy::hal
