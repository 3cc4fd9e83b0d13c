#pragma once
// The receive side of the neighbour link, without DDS: every incoming neighbour state
// is validated here and either accepted into the table or rejected with a reason, and
// every rejection is counted. Pure and allocation-free, so it is unit-tested and fuzzed
// on its own (tests/fuzz/fuzz_neighbour.cpp); comms/src/dds_link.cpp feeds it.
#include <array>
#include <cstdint>
#include <optional>

namespace convoy::comms {

// The wire message (comms/idl/convoy.idl NeighbourState), field for field.
struct WireState {
  std::uint8_t truck = 0;
  std::uint32_t convoy_id = 0;
  std::uint32_t seq = 0;
  std::int64_t sample_time_ns = 0;  // sender's CLOCK_REALTIME
  std::int64_t publish_time_ns = 0; // sender's CLOCK_REALTIME when handed to DDS
  double px = 0, py = 0, yaw = 0, speed = 0, steer = 0, accel = 0, path_s = 0, target_speed = 0;
  std::uint8_t mode = 0;
  std::uint32_t faults = 0;
  std::uint32_t mission_seq = 0;    // the station's mission being driven (0: the configured path)
  // Receive side, not on the wire: the truck whose partition ("convoy-<id>.truck-<k>") the
  // sample came through, 0 where that is not known (observers read all partitions at once).
  // With DDS Security only truck k's identity may write there.
  std::uint8_t heard_in = 0;
};

enum class Reject : std::uint8_t {
  kForeignConvoy,  // convoy_id is not ours
  kOwnIndex,       // another sender claims our own index
  kBadIndex,       // index 0 or beyond the convoy
  kNonFinite,      // NaN/Inf in any number
  kSpeed,          // speed outside [0, max_speed]
  kAccel,          // |accel| above max_accel
  kSteer,          // |steer| above max_steer
  kPositionJump,   // moved farther than max_speed allows in the elapsed sample time
  kDuplicate,      // same sequence number again
  kOutOfOrder,     // older sequence number and older sample
  kStale,          // older than max_age on arrival
  kFuture,         // sample time ahead of our clock by more than max_future
  // Appended later (the earlier values keep their numbers in logs and reports):
  kUnknownMode,    // mode beyond the RunModes there are
  kUnknownFaults,  // fault bits no truck sets
  kSequenceJump,   // the sequence number ran ahead of what the sample times allow
  kRestartTooSoon, // a second "restart" (smaller sequence number) within restart_min_interval_s
  kRateLimit,      // more samples from this truck than max_rate_hz allows
  kWrongPartition, // a sample for truck k in another truck's partition (that truck's identity speaking for k)
  kClockUnknown,   // the sender's clock offset is not known well enough to age the sample (clock_sync.hpp)
  kCount
};
inline constexpr std::size_t kRejectReasons = static_cast<std::size_t>(Reject::kCount);
[[nodiscard]] const char* to_string(Reject r);

struct Plausibility {
  double max_speed = 12.0;      // [m/s]
  double max_accel = 20.0;      // [m/s^2]
  double max_steer = 0.8;       // [rad]
  double jump_margin_m = 0.5;   // allowed beyond max_speed * elapsed [m]
  double max_age_s = 1.0;       // [s]
  // [s] how far ahead of our clock a sample may seem: the offset estimate's bound
  // (ClockLimits::max_error_s, 0.01 s) twice over. Ages no longer depend on wall clocks.
  double max_future_s = 0.02;
  // A truck publishes once per control period (50 Hz): twice that is its most.
  double max_rate_hz = 100.0;        // [1/s] samples taken from one truck, on average...
  double rate_burst = 10.0;          // ...with this many at once
  double seq_rate_hz = 100.0;        // [1/s] the sequence may advance this fast in sample time...
  std::uint32_t seq_slack = 50;      // ...plus this many
  double restart_min_interval_s = 5.0;  // [s] a sender restarts (reboots) at most this often
};

// What a truck may say in NeighbourState.mode and .faults (app/convoyd/wire.hpp checks
// both against the stack's own definitions).
inline constexpr std::uint8_t kMaxMode = 6;             // stack::RunMode::kPlanner
inline constexpr std::uint32_t kKnownFaultBits = 0x7u;  // HAL fault, stall guard, HAL link lost

// One neighbour as last accepted.
struct NeighbourSlot {
  bool valid = false;
  WireState last{};
  std::int64_t recv_mono_ns = 0;  // our CLOCK_MONOTONIC when it arrived
  std::uint64_t accepted = 0;
  std::uint64_t seq_gaps = 0;     // samples lost on the way (accepted anyway)
  std::uint64_t restarts = 0;     // the sender's sequence restarted (it rebooted)
  std::int64_t restart_mono_ns = 0;  // when the last restart was taken (0: never)
  double tokens = 0.0;               // the rate limit's bucket
  std::int64_t tokens_mono_ns = 0;   // ...last refilled
  bool bucket_started = false;
};

class NeighbourTable {
 public:
  NeighbourTable(int self_index, int convoy_size, std::uint32_t convoy_id, const Plausibility& p = {});

  enum class Verdict : std::uint8_t { kAccepted, kRejected, kNotNeighbour };
  // Offers one sample that arrived at recv_mono_ns (CLOCK_MONOTONIC); `now_sender_ns` is
  // that instant on the sender's clock (the one its sample times are in: recv_mono_ns plus
  // the estimated offset). `clock_known` false: the offset is not known well enough, and a
  // sample that passes the checks of who sent it is rejected as kClockUnknown rather than
  // aged on a guess. On rejection `why` says why.
  Verdict offer(const WireState& m, std::int64_t recv_mono_ns, std::int64_t now_sender_ns, Reject* why = nullptr,
                bool clock_known = true);

  [[nodiscard]] const NeighbourSlot& lead() const { return slots_[0]; }
  [[nodiscard]] const NeighbourSlot& follow() const { return slots_[1]; }
  [[nodiscard]] bool has_lead() const { return self_ > 1; }
  [[nodiscard]] bool has_follow() const { return self_ < size_; }
  [[nodiscard]] std::uint64_t rejected(Reject r) const { return rejected_[static_cast<std::size_t>(r)]; }
  [[nodiscard]] std::uint64_t rejected_total() const;
  [[nodiscard]] std::uint64_t not_neighbour() const { return not_neighbour_; }

 private:
  Verdict reject(Reject r, Reject* why) {
    ++rejected_[static_cast<std::size_t>(r)];
    if (why) *why = r;
    return Verdict::kRejected;
  }

  int self_, size_;
  std::uint32_t convoy_id_;
  Plausibility p_;
  std::array<NeighbourSlot, 2> slots_{};  // [0] = truck self-1, [1] = truck self+1
  std::array<std::uint64_t, kRejectReasons> rejected_{};
  std::uint64_t not_neighbour_ = 0;
};

}  // namespace convoy::comms
