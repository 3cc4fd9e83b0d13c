#pragma once
// An observer of the CAN frames a backend's bus carries (the motor controller's), for the
// field log: every frame the kernel took for sending and every data frame received, with
// its time. Called on the HAL task's thread, inside the real-time path: an implementation
// must not block, allocate or throw (convoyd's copies the frame into an SPSC ring).
#include <cstdint>

namespace convoy::hal {

class CanTap {
 public:
  virtual ~CanTap() = default;
  // `id` with SocketCAN's flag bits (CAN_EFF_FLAG for the VESC's extended frames).
  virtual void on_frame(std::uint32_t id, std::uint8_t len, const std::uint8_t* data, std::int64_t t_mono_ns,
                        bool received) noexcept = 0;
};

}  // namespace convoy::hal
