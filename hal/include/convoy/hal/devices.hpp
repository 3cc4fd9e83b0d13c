#pragma once
// One small interface per device. The real drivers and the mock world implement the
// same calls with the same structs (types.hpp), so the runtime cannot tell them apart.
// Every call is non-blocking and returns a status; none throws or allocates after init.
#include "convoy/hal/types.hpp"

namespace convoy::hal {

class MotorController {
 public:
  virtual ~MotorController() = default;
  // Sends one command. The caller guarantees it is finite and within limits.
  [[nodiscard]] virtual HalStatus send(const ActuatorCommand& cmd) = 0;
  // The newest feedback, kNoData if nothing arrived since the last read.
  [[nodiscard]] virtual HalStatus read(MotorStatus& out) = 0;
};

class OdometrySource {
 public:
  virtual ~OdometrySource() = default;
  [[nodiscard]] virtual HalStatus read(Odometry& out) = 0;
};

}  // namespace convoy::hal
