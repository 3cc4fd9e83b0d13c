#pragma once
// The one place where the wire form of the neighbour state (comms::WireState, field for
// field the IDL) and the truck's own (stack::NeighbourState) are converted.
#include <algorithm>
#include <cstdint>
#include <limits>

#include "convoy/comms/neighbour_table.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "convoy/stack/neighbour_state.hpp"

namespace convoy::convoyd {

// The table refuses modes and fault bits no truck sends: its limits are the stack's.
static_assert(comms::kMaxMode == static_cast<std::uint8_t>(stack::RunMode::kPlanner),
              "a new RunMode: raise comms::kMaxMode");
// NeighbourState.faults bits (stack/neighbour_state.hpp): 1 HAL fault, 2 stall guard, 4 HAL link lost.
static_assert(comms::kKnownFaultBits == (1u | 2u | 4u), "a new fault bit: add it to comms::kKnownFaultBits");

// A time on a neighbour's clock moved onto ours by the clock estimate's offset (theirs
// minus ours), saturating: the sample time is the sender's word alone.
[[nodiscard]] inline std::int64_t onto_our_clock(std::int64_t their_ns, std::int64_t offset_ns) {
  std::int64_t ours = 0;
  if (__builtin_sub_overflow(their_ns, offset_ns, &ours)) {
    return offset_ns > 0 ? std::numeric_limits<std::int64_t>::min() : std::numeric_limits<std::int64_t>::max();
  }
  return ours;
}

// A received state in this truck's mission clock: t_sample = t_now - age, the age on the
// sender's clock (`now_sender_ns`: our receive time there, by the clock estimate), never
// negative (a sample is not from the future).
[[nodiscard]] inline stack::NeighbourState from_wire(const comms::WireState& m, double t_now,
                                                     std::int64_t now_sender_ns) {
  const double age = std::max(0.0, static_cast<double>(now_sender_ns - m.sample_time_ns) * 1e-9);
  stack::NeighbourState s;
  s.t_sample = t_now - age;
  s.px = m.px;
  s.py = m.py;
  s.yaw = m.yaw;
  s.v = std::max(0.0, m.speed);
  s.steer = m.steer;
  s.accel = m.accel;
  s.path_s = m.path_s;
  s.target_speed = m.target_speed;
  s.mode = m.mode;
  s.faults = m.faults;
  s.mission_seq = m.mission_seq;
  return s;
}

// Our state for the wire. `t0_real_ns`: CLOCK_REALTIME at mission time 0, so the sample
// time is on the wire clock (the wall clock at start plus the monotonic time since).
[[nodiscard]] inline comms::WireState to_wire(const stack::NeighbourState& s, std::uint8_t truck,
                                              std::uint32_t convoy_id, std::uint32_t seq, std::int64_t t0_real_ns) {
  comms::WireState w;
  w.truck = truck;
  w.convoy_id = convoy_id;
  w.seq = seq;
  w.sample_time_ns = t0_real_ns + static_cast<std::int64_t>(s.t_sample * 1e9);
  w.px = s.px;
  w.py = s.py;
  w.yaw = s.yaw;
  w.speed = s.v;
  w.steer = s.steer;
  w.accel = s.accel;
  w.path_s = s.path_s;
  w.target_speed = s.target_speed;
  w.mode = s.mode;
  w.faults = s.faults;
  w.mission_seq = s.mission_seq;
  return w;
}

}  // namespace convoy::convoyd
