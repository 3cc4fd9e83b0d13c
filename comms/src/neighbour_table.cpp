#include "convoy/comms/neighbour_table.hpp"

#include <algorithm>
#include <cmath>

namespace convoy::comms {

const char* to_string(Reject r) {
  switch (r) {
    case Reject::kForeignConvoy: return "foreign_convoy";
    case Reject::kOwnIndex: return "own_index";
    case Reject::kBadIndex: return "bad_index";
    case Reject::kNonFinite: return "non_finite";
    case Reject::kSpeed: return "implausible_speed";
    case Reject::kAccel: return "implausible_accel";
    case Reject::kSteer: return "implausible_steer";
    case Reject::kPositionJump: return "position_jump";
    case Reject::kDuplicate: return "duplicate";
    case Reject::kOutOfOrder: return "out_of_order";
    case Reject::kStale: return "stale";
    case Reject::kFuture: return "future";
    case Reject::kUnknownMode: return "unknown_mode";
    case Reject::kUnknownFaults: return "unknown_faults";
    case Reject::kSequenceJump: return "sequence_jump";
    case Reject::kRestartTooSoon: return "restart_too_soon";
    case Reject::kRateLimit: return "rate_limit";
    case Reject::kWrongPartition: return "wrong_partition";
    case Reject::kClockUnknown: return "clock_unknown";
    case Reject::kCount: break;
  }
  return "unknown";
}

NeighbourTable::NeighbourTable(int self_index, int convoy_size, std::uint32_t convoy_id, const Plausibility& p)
    : self_(self_index), size_(convoy_size), convoy_id_(convoy_id), p_(p) {}

std::uint64_t NeighbourTable::rejected_total() const {
  std::uint64_t n = 0;
  for (auto c : rejected_) n += c;
  return n;
}

NeighbourTable::Verdict NeighbourTable::offer(const WireState& m, std::int64_t recv_mono_ns, std::int64_t now_sender_ns,
                                              Reject* why, bool clock_known) {
  if (m.convoy_id != convoy_id_) return reject(Reject::kForeignConvoy, why);
  if (m.heard_in != 0 && m.heard_in != m.truck) return reject(Reject::kWrongPartition, why);
  if (m.truck == self_) return reject(Reject::kOwnIndex, why);
  if (m.truck == 0 || m.truck > size_) return reject(Reject::kBadIndex, why);
  NeighbourSlot* slot = nullptr;
  if (m.truck + 1 == self_) slot = &slots_[0];
  if (m.truck == self_ + 1) slot = &slots_[1];
  if (!slot) {
    ++not_neighbour_;
    return Verdict::kNotNeighbour;
  }
  const double nums[] = {m.px, m.py, m.yaw, m.speed, m.steer, m.accel, m.path_s, m.target_speed};
  for (double v : nums) {
    if (!std::isfinite(v)) return reject(Reject::kNonFinite, why);
  }
  if (m.speed < -0.1 || m.speed > p_.max_speed || m.target_speed < 0.0 || m.target_speed > p_.max_speed) {
    return reject(Reject::kSpeed, why);
  }
  if (std::abs(m.accel) > p_.max_accel) return reject(Reject::kAccel, why);
  if (std::abs(m.steer) > p_.max_steer) return reject(Reject::kSteer, why);
  if (m.mode > kMaxMode) return reject(Reject::kUnknownMode, why);
  if ((m.faults & ~kKnownFaultBits) != 0) return reject(Reject::kUnknownFaults, why);
  if (!clock_known) return reject(Reject::kClockUnknown, why);
  const double age = (static_cast<double>(now_sender_ns) - static_cast<double>(m.sample_time_ns)) * 1e-9;
  if (age > p_.max_age_s) return reject(Reject::kStale, why);
  if (age < -p_.max_future_s) return reject(Reject::kFuture, why);

  // The rate limit: a token bucket per neighbour on our own clock, spent by every
  // plausible sample, so a flood cannot take more than max_rate_hz of our attention.
  if (!slot->bucket_started) {
    slot->bucket_started = true;
    slot->tokens = p_.rate_burst;
    slot->tokens_mono_ns = recv_mono_ns;
  }
  const double refill = static_cast<double>(recv_mono_ns - slot->tokens_mono_ns) * 1e-9 * p_.max_rate_hz;
  if (refill > 0.0) {
    slot->tokens = std::min(p_.rate_burst, slot->tokens + refill);
    slot->tokens_mono_ns = recv_mono_ns;
  }
  if (slot->tokens < 1.0) return reject(Reject::kRateLimit, why);
  slot->tokens -= 1.0;

  bool restart = false;
  if (slot->valid) {
    const WireState& last = slot->last;
    const bool newer_sample = m.sample_time_ns > last.sample_time_ns;
    if (m.seq == last.seq) return reject(Reject::kDuplicate, why);
    const double dt = (static_cast<double>(m.sample_time_ns) - static_cast<double>(last.sample_time_ns)) * 1e-9;
    if (m.seq < last.seq) {
      // A smaller sequence number with a newer sample is the sender restarting: at most
      // once in restart_min_interval_s, and where the truck can be (below).
      if (!newer_sample) return reject(Reject::kOutOfOrder, why);
      if (slot->restart_mono_ns != 0 &&
          static_cast<double>(recv_mono_ns - slot->restart_mono_ns) * 1e-9 < p_.restart_min_interval_s) {
        return reject(Reject::kRestartTooSoon, why);
      }
      restart = true;
    } else if (!newer_sample) {
      return reject(Reject::kOutOfOrder, why);
    } else {
      // The sequence advances once per sample: not faster than the sample times allow.
      const double allowed = dt * p_.seq_rate_hz + static_cast<double>(p_.seq_slack);
      if (static_cast<double>(m.seq - last.seq) > allowed) return reject(Reject::kSequenceJump, why);
    }
    // Only against a recent sample: after a long silence the truck may be anywhere.
    if (dt < 2.0) {
      const double moved = std::hypot(m.px - last.px, m.py - last.py);
      if (moved > p_.max_speed * dt + p_.jump_margin_m) return reject(Reject::kPositionJump, why);
    }
    if (m.seq > last.seq + 1) slot->seq_gaps += m.seq - last.seq - 1;
  }
  if (restart) {
    ++slot->restarts;
    slot->restart_mono_ns = recv_mono_ns;
  }
  slot->valid = true;
  slot->last = m;
  slot->recv_mono_ns = recv_mono_ns;
  ++slot->accepted;
  return Verdict::kAccepted;
}

}  // namespace convoy::comms
