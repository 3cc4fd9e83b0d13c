#include <gtest/gtest.h>

#include <memory>

#include "convoy/runtime/histogram.hpp"

namespace {

using convoy::runtime::LatencyHistogram;

TEST(LatencyHistogram, PercentilesOfAKnownSpread) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int us = 1; us <= 1000; ++us) h->record(static_cast<std::int64_t>(us) * 1000 + 300);  // 1.3 .. 1000.3 us
  EXPECT_EQ(h->count(), 1000u);
  EXPECT_EQ(h->percentile_us(0.5), 500);
  EXPECT_EQ(h->percentile_us(0.99), 990);
  EXPECT_EQ(h->percentile_us(0.999), 999);
  EXPECT_EQ(h->percentile_us(1.0), 1000);
  EXPECT_EQ(h->max_ns(), 1'000'300);
  EXPECT_NEAR(h->mean_us(), 500.8, 1e-9);
}

TEST(LatencyHistogram, CoarseRangeOverflowAndNegatives) {
  auto h = std::make_unique<LatencyHistogram>();
  h->record(-5);               // a clock read before the deadline counts as 0
  h->record(2'345'000);        // 2345 us -> the 2300 us bucket (100 us wide)
  h->record(5'000'000'000);    // 5 s -> overflow, reported at the 200 ms edge
  EXPECT_EQ(h->percentile_us(0.3), 0);
  EXPECT_EQ(h->percentile_us(0.6), 2300);
  EXPECT_EQ(h->percentile_us(1.0), LatencyHistogram::kCoarseLimitUs);
  EXPECT_EQ(h->max_ns(), 5'000'000'000);  // the maximum is exact
  h->reset();
  EXPECT_EQ(h->count(), 0u);
  EXPECT_EQ(h->percentile_us(0.5), 0);
}

}  // namespace
