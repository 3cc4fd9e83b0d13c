#pragma once
// Fixed latency histogram: no allocation, one writer (the task it measures), readers at
// any time (relaxed atomics: a live report may be one sample behind, never torn).
//
// Buckets: 1 us wide up to 2 ms, 100 us wide up to 200 ms, then one overflow bucket.
// Percentiles are reported as the bucket's lower edge in whole microseconds, the same
// resolution cyclictest reports; the maximum is kept exactly.
#include <array>
#include <atomic>
#include <cstdint>

namespace convoy::runtime {

class LatencyHistogram {
 public:
  static constexpr std::int64_t kFineLimitUs = 2000;    // 1 us buckets below this
  static constexpr std::int64_t kCoarseWidthUs = 100;   // then 100 us buckets
  static constexpr std::int64_t kCoarseLimitUs = 200000;
  static constexpr std::size_t kBuckets =
      static_cast<std::size_t>(kFineLimitUs + (kCoarseLimitUs - kFineLimitUs) / kCoarseWidthUs + 1);

  // Records one sample [ns]. Negative samples (a clock read before the deadline) count as 0.
  void record(std::int64_t ns) noexcept {
    if (ns < 0) ns = 0;
    bump(counts_[bucket(ns / 1000)]);
    bump(samples_);
    if (ns > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(ns, std::memory_order_relaxed);
    sum_ns_.store(sum_ns_.load(std::memory_order_relaxed) + ns, std::memory_order_relaxed);
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return samples_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_.load(std::memory_order_relaxed); }
  [[nodiscard]] double mean_us() const noexcept {
    const auto n = count();
    return n ? static_cast<double>(sum_ns_.load(std::memory_order_relaxed)) / 1000.0 / static_cast<double>(n) : 0.0;
  }
  // The q-quantile (0 < q <= 1) in whole microseconds: the lower edge of the bucket that
  // holds the ceil(q * count)-th sample. 0 when empty.
  [[nodiscard]] std::int64_t percentile_us(double q) const noexcept;

  void reset() noexcept;

 private:
  static constexpr std::size_t bucket(std::int64_t us) noexcept {
    if (us < kFineLimitUs) return static_cast<std::size_t>(us);
    if (us < kCoarseLimitUs) return static_cast<std::size_t>(kFineLimitUs + (us - kFineLimitUs) / kCoarseWidthUs);
    return kBuckets - 1;
  }
  static constexpr std::int64_t lower_edge_us(std::size_t b) noexcept {
    const auto i = static_cast<std::int64_t>(b);
    if (i < kFineLimitUs) return i;
    return kFineLimitUs + (i - kFineLimitUs) * kCoarseWidthUs;
  }
  static void bump(std::atomic<std::uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  std::array<std::atomic<std::uint64_t>, kBuckets> counts_{};
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::int64_t> max_ns_{0};
  std::atomic<std::int64_t> sum_ns_{0};
};

// Everything one task measures about itself.
struct TaskStats {
  LatencyHistogram wakeup;  // actual wake-up minus scheduled release
  LatencyHistogram exec;    // run time of one activation
  std::atomic<std::uint64_t> activations{0};
  std::atomic<std::uint64_t> overruns{0};          // run time above the task's budget
  std::atomic<std::uint64_t> missed_deadlines{0};  // releases skipped because the task was late
  std::atomic<std::uint32_t> missed_in_a_row{0};   // current run of consecutive misses
};

}  // namespace convoy::runtime
