#pragma once
// A neighbour's clock against ours, from two-way time stamps, as NTP and IEEE 1588 do.
// We send a request at t1 (our CLOCK_MONOTONIC); the neighbour takes it at t2 and replies
// at t3 (its wire clock, the clock its sample times are in); we take the reply at t4:
//
//   offset = ((t2 - t1) + (t3 - t4)) / 2    their wire clock minus our monotonic clock
//   delay  = (t4 - t1) - (t3 - t2)          the round trip without their turnaround
//
// Whatever the paths' asymmetry, the true offset lies within delay / 2 of that. A
// neighbour's sample taken at its time s was taken at s - offset on our clock, so its age
// depends on neither truck's wall clock: a wall clock stepped by NTP, by hand or by an
// attacker moves nothing.
//
// Filtered as NTP's clock filter does: of the last kClockWindow exchanges, the one with
// the smallest round trip gives the offset. Its bound (the error) is that round trip / 2
// plus the jitter (RMS of the window's offsets about it). An exchange far from the
// estimate is an outlier and left out; several in a row mean the neighbour's clock really
// moved (it rebooted), and the estimate starts again.
//
// Pure and allocation-free. One writer (Cyclone's receive thread, which takes the
// replies) calls add(); any thread may call view(): the published numbers are atomics.
#include <array>
#include <atomic>
#include <cstdint>

namespace convoy::comms {

struct ClockLimits {
  double max_rtt_s = 0.05;     // [s] an exchange with a longer round trip is not used
  double max_error_s = 0.01;   // [s] an estimate less certain than this is noisy (0.08 m at 8 m/s)
  double jump_s = 0.02;        // [s] an exchange this far from the estimate, beyond both bounds, is an outlier
  int jumps_to_reset = 3;      // so many outliers in a row: the neighbour's clock moved; start again
  int min_exchanges = 3;       // exchanges before the estimate is used
  double max_silence_s = 2.0;  // [s] no usable exchange for this long: the estimate is unknown again
};

enum class ClockState : std::uint8_t {
  kUnknown,  // too few exchanges yet, or none for max_silence_s
  kSynced,   // the offset is known within max_error_s: ages are computed from it
  kNoisy,    // exchanges come, but the bound is above max_error_s
  kJumped,   // the neighbour's clock moved; re-estimating
};
[[nodiscard]] const char* to_string(ClockState s);

// What an exchange did.
enum class ClockTook : std::uint8_t {
  kUsed,     // in the window
  kSlow,     // round trip above max_rtt_s, or negative (inconsistent stamps): ignored
  kOutlier,  // too far from the estimate: ignored (so far)
  kReset,    // the jumps_to_reset-th outlier in a row: the window starts again from it
};

inline constexpr int kClockWindow = 8;

struct ClockView {
  ClockState state = ClockState::kUnknown;
  std::int64_t offset_ns = 0;  // their wire clock minus our CLOCK_MONOTONIC
  std::int64_t error_ns = 0;   // bound on the offset's error
  std::int64_t rtt_ns = 0;     // round trip of the exchange the offset comes from
  [[nodiscard]] bool usable() const { return state == ClockState::kSynced; }
};

class ClockEstimate {
 public:
  ClockEstimate() = default;
  explicit ClockEstimate(const ClockLimits& l) : l_(l) {}
  void set_limits(const ClockLimits& l) { l_ = l; }

  // One exchange: t1, t4 on our CLOCK_MONOTONIC, t2, t3 on the neighbour's wire clock [ns].
  ClockTook add(std::int64_t t1, std::int64_t t2, std::int64_t t3, std::int64_t t4);
  // The estimate as of our monotonic time now.
  [[nodiscard]] ClockView view(std::int64_t now_mono_ns) const;

  // Counters (since construction).
  [[nodiscard]] std::uint64_t exchanges() const { return exchanges_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t slow() const { return slow_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t outliers() const { return outliers_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t resets() const { return resets_.load(std::memory_order_relaxed); }

 private:
  struct Exchange {
    std::int64_t offset_ns = 0, rtt_ns = 0;
  };
  void publish(std::int64_t now_mono_ns);

  ClockLimits l_;
  // The writer's own state.
  std::array<Exchange, kClockWindow> window_{};
  int n_ = 0, next_ = 0, outliers_in_row_ = 0;
  bool jumped_ = false;
  // Published for view().
  std::atomic<std::int64_t> offset_ns_{0}, error_ns_{0}, rtt_ns_{0}, last_used_ns_{0};
  std::atomic<int> used_{0};
  std::atomic<bool> jumped_pub_{false};
  std::atomic<std::uint64_t> exchanges_{0}, slow_{0}, outliers_{0}, resets_{0};
};

}  // namespace convoy::comms
