#include "convoy/runtime/histogram.hpp"

#include <cmath>

namespace convoy::runtime {

std::int64_t LatencyHistogram::percentile_us(double q) const noexcept {
  // Count from the buckets themselves, so a live read stays self-consistent.
  std::uint64_t n = 0;
  for (const auto& c : counts_) n += c.load(std::memory_order_relaxed);
  if (n == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n)));
  const std::uint64_t target = rank == 0 ? 1 : rank;
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    seen += counts_[b].load(std::memory_order_relaxed);
    if (seen >= target) return lower_edge_us(b);
  }
  return lower_edge_us(kBuckets - 1);
}

void LatencyHistogram::reset() noexcept {
  for (auto& c : counts_) c.store(0, std::memory_order_relaxed);
  samples_.store(0, std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
  sum_ns_.store(0, std::memory_order_relaxed);
}

}  // namespace convoy::runtime
