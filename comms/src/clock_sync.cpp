#include "convoy/comms/clock_sync.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace convoy::comms {

const char* to_string(ClockState s) {
  switch (s) {
    case ClockState::kUnknown: return "unknown";
    case ClockState::kSynced: return "synced";
    case ClockState::kNoisy: return "noisy";
    case ClockState::kJumped: return "jumped";
  }
  return "unknown";
}

namespace {

constexpr double kNs = 1e9;

// Stamps come off the network: differences are taken wide, so that no value overflows.
__extension__ typedef __int128 Wide;

}  // namespace

ClockTook ClockEstimate::add(std::int64_t t1, std::int64_t t2, std::int64_t t3, std::int64_t t4) {
  exchanges_.fetch_add(1, std::memory_order_relaxed);
  const Wide turnaround = Wide{t3} - t2;
  const Wide rtt = (Wide{t4} - t1) - turnaround;
  if (turnaround < 0 || rtt < 0 || static_cast<double>(rtt) > l_.max_rtt_s * kNs) {
    slow_.fetch_add(1, std::memory_order_relaxed);
    return ClockTook::kSlow;
  }
  const Wide offset_w = ((Wide{t2} - t1) + (Wide{t3} - t4)) / 2;
  // A wire clock reads the wall clock (57 years since 1970) against a monotonic clock
  // since boot: 146 years either way is more than any real pair of clocks differs.
  constexpr Wide kFar = Wide{1} << 62;
  if (offset_w > kFar || offset_w < -kFar) {
    slow_.fetch_add(1, std::memory_order_relaxed);
    return ClockTook::kSlow;
  }
  const Exchange e{static_cast<std::int64_t>(offset_w), static_cast<std::int64_t>(rtt)};
  ClockTook took = ClockTook::kUsed;
  // After a silence the window's exchanges are old, and the clocks have drifted since
  // (50 ppm is 30 ms in 10 min): the estimate starts again from this one.
  if (n_ > 0 && static_cast<double>(t4 - last_used_ns_.load(std::memory_order_relaxed)) > l_.max_silence_s * kNs) {
    n_ = 0;
    next_ = 0;
    outliers_in_row_ = 0;
  }
  if (n_ >= l_.min_exchanges) {
    const double far = l_.jump_s * kNs + static_cast<double>(e.rtt_ns) / 2 +
                       static_cast<double>(error_ns_.load(std::memory_order_relaxed));
    if (std::abs(static_cast<double>(e.offset_ns - offset_ns_.load(std::memory_order_relaxed))) > far) {
      outliers_.fetch_add(1, std::memory_order_relaxed);
      if (++outliers_in_row_ < l_.jumps_to_reset) {
        // Evidence against the estimate (its round trip is short): not used until an
        // exchange agrees with it again, or enough disagree to start over.
        jumped_pub_.store(true, std::memory_order_release);
        return ClockTook::kOutlier;
      }
      n_ = 0;
      next_ = 0;
      jumped_ = true;
      resets_.fetch_add(1, std::memory_order_relaxed);
      took = ClockTook::kReset;
    }
  }
  outliers_in_row_ = 0;
  window_[static_cast<std::size_t>(next_)] = e;
  next_ = (next_ + 1) % kClockWindow;
  if (n_ < kClockWindow) ++n_;
  publish(t4);
  return took;
}

void ClockEstimate::publish(std::int64_t now_mono_ns) {
  const Exchange* best = &window_[0];
  for (int i = 1; i < n_; ++i) {
    if (window_[static_cast<std::size_t>(i)].rtt_ns < best->rtt_ns) best = &window_[static_cast<std::size_t>(i)];
  }
  double sq = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double d = static_cast<double>(window_[static_cast<std::size_t>(i)].offset_ns - best->offset_ns);
    sq += d * d;
  }
  // Offsets within 2^62 of zero differ by less than 2^63; the bound stays in range.
  const double jitter = std::min(std::sqrt(sq / n_), 0x1p61);
  if (n_ >= l_.min_exchanges) jumped_ = false;
  offset_ns_.store(best->offset_ns, std::memory_order_relaxed);
  error_ns_.store(best->rtt_ns / 2 + static_cast<std::int64_t>(jitter), std::memory_order_relaxed);
  rtt_ns_.store(best->rtt_ns, std::memory_order_relaxed);
  last_used_ns_.store(now_mono_ns, std::memory_order_relaxed);
  jumped_pub_.store(jumped_, std::memory_order_relaxed);
  used_.store(n_, std::memory_order_release);
}

ClockView ClockEstimate::view(std::int64_t now_mono_ns) const {
  ClockView v;
  const int n = used_.load(std::memory_order_acquire);
  v.offset_ns = offset_ns_.load(std::memory_order_relaxed);
  v.error_ns = error_ns_.load(std::memory_order_relaxed);
  v.rtt_ns = rtt_ns_.load(std::memory_order_relaxed);
  if (jumped_pub_.load(std::memory_order_acquire)) {
    v.state = ClockState::kJumped;
  } else if (n < l_.min_exchanges ||
             static_cast<double>(now_mono_ns - last_used_ns_.load(std::memory_order_relaxed)) > l_.max_silence_s * kNs) {
    v.state = ClockState::kUnknown;
  } else if (static_cast<double>(v.error_ns) > l_.max_error_s * kNs) {
    v.state = ClockState::kNoisy;
  } else {
    v.state = ClockState::kSynced;
  }
  return v;
}

}  // namespace convoy::comms
