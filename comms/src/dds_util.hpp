#pragma once
// What every file of comms/src that speaks DDS shares: the clocks the link stamps with and
// an owning handle for a Cyclone QoS object. Internal to comms/src.
#include <time.h>

#include <cstdint>
#include <memory>

#include <dds/dds.h>

namespace convoy::comms::dds {

inline std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

inline std::int64_t real_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

}  // namespace convoy::comms::dds
