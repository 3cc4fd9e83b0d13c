// The neighbour clock estimate (comms/clock_sync.hpp): two-way exchanges, the filter,
// outliers and jumps, silence, noise and stamps an attacker would send.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "convoy/comms/clock_sync.hpp"

namespace convoy::comms {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// A neighbour whose wire clock reads ours + offset; the request takes `up`, the reply
// `down`, the neighbour turns it around in 50 us.
struct Link {
  std::int64_t offset = 10'000 * kMs;  // 10 s
  std::int64_t up = kMs / 5, down = kMs / 5;
  std::int64_t now = 1'000 * kMs;      // our monotonic clock
  ClockTook exchange(ClockEstimate& c) {
    const std::int64_t t1 = now;
    const std::int64_t t2 = t1 + up + offset;
    const std::int64_t t3 = t2 + 50'000;
    const std::int64_t t4 = t3 - offset + down;
    now += 100 * kMs;  // 10 Hz
    return c.add(t1, t2, t3, t4);
  }
};

TEST(ClockSync, UnknownUntilEnoughExchangesThenExact) {
  ClockEstimate c;
  Link l;
  EXPECT_EQ(c.view(l.now).state, ClockState::kUnknown);
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  EXPECT_EQ(c.view(l.now).state, ClockState::kUnknown);  // 2 of min_exchanges 3
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  const ClockView v = c.view(l.now);
  EXPECT_EQ(v.state, ClockState::kSynced);
  EXPECT_EQ(v.offset_ns, l.offset);  // symmetric paths: exact
  EXPECT_EQ(v.rtt_ns, 2 * kMs / 5);
  EXPECT_EQ(v.error_ns, kMs / 5);    // rtt / 2, no jitter
  EXPECT_TRUE(v.usable());
}

// A wire clock reads the wall clock, ours is monotonic since boot: the offset is the
// time since 1970, 57 years, and must be taken as it is.
TEST(ClockSync, AWallClockAgainstAMonotonicOneIsFiftySevenYearsApart) {
  ClockEstimate c;
  Link l;
  l.offset = std::int64_t{1'797'874'199} * 1'000 * kMs;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  EXPECT_EQ(c.view(l.now).state, ClockState::kSynced);
  EXPECT_EQ(c.view(l.now).offset_ns, l.offset);
}

TEST(ClockSync, AsymmetricPathsStayWithinTheBound) {
  ClockEstimate c;
  Link l;
  l.up = 3 * kMs;
  l.down = kMs / 10;
  for (int i = 0; i < 5; ++i) l.exchange(c);
  const ClockView v = c.view(l.now);
  ASSERT_EQ(v.state, ClockState::kSynced);
  EXPECT_NE(v.offset_ns, l.offset);
  EXPECT_LE(std::abs(v.offset_ns - l.offset), v.error_ns);
}

TEST(ClockSync, TheShortestRoundTripOfTheWindowGivesTheOffset) {
  ClockEstimate c;
  Link l;
  l.up = 4 * kMs;  // queued: a biased estimate...
  for (int i = 0; i < 4; ++i) l.exchange(c);
  l.up = kMs / 10;  // ...until one gets through quickly
  l.down = kMs / 10;
  l.exchange(c);
  l.up = 4 * kMs;
  l.down = kMs / 5;
  l.exchange(c);
  EXPECT_EQ(c.view(l.now).offset_ns, l.offset);
  EXPECT_EQ(c.view(l.now).rtt_ns, kMs / 5);
}

TEST(ClockSync, SlowAndInconsistentExchangesAreIgnored) {
  ClockEstimate c;
  Link l;
  for (int i = 0; i < 3; ++i) l.exchange(c);
  l.up = 60 * kMs;  // above max_rtt_s 50 ms
  EXPECT_EQ(l.exchange(c), ClockTook::kSlow);
  // A reply sent before the request was taken, and one that came back before it left.
  EXPECT_EQ(c.add(l.now, l.now + l.offset, l.now + l.offset - 1, l.now + kMs), ClockTook::kSlow);
  EXPECT_EQ(c.add(l.now, l.now + l.offset, l.now + l.offset, l.now - kMs), ClockTook::kSlow);
  EXPECT_EQ(c.slow(), 3u);
  EXPECT_EQ(c.view(l.now).offset_ns, l.offset);
  EXPECT_EQ(c.view(l.now).state, ClockState::kSynced);
}

TEST(ClockSync, StampsAtTheEndsOfTheRangeDoNotOverflow) {
  ClockEstimate c;
  constexpr auto lo = std::numeric_limits<std::int64_t>::min();
  constexpr auto hi = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(c.add(0, hi, hi, 0), ClockTook::kSlow);
  EXPECT_EQ(c.add(hi, lo, lo, hi), ClockTook::kSlow);
  EXPECT_EQ(c.add(lo, hi, hi, lo + kMs), ClockTook::kSlow);
  EXPECT_EQ(c.add(0, lo, hi, 0), ClockTook::kSlow);
  EXPECT_EQ(c.view(0).state, ClockState::kUnknown);
}

TEST(ClockSync, OneOutlierSuspendsTheEstimateUntilAnExchangeAgreesAgain) {
  ClockEstimate c;
  Link l;
  for (int i = 0; i < 4; ++i) l.exchange(c);
  l.offset += 300 * kMs;
  EXPECT_EQ(l.exchange(c), ClockTook::kOutlier);
  EXPECT_EQ(c.view(l.now).state, ClockState::kJumped);  // never aged on a doubtful clock
  l.offset -= 300 * kMs;
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  EXPECT_EQ(c.view(l.now).state, ClockState::kSynced);
  EXPECT_EQ(c.view(l.now).offset_ns, l.offset);
  EXPECT_EQ(c.outliers(), 1u);
}

TEST(ClockSync, AClockThatMovedIsEstimatedAgain) {
  ClockEstimate c;
  Link l;
  for (int i = 0; i < 4; ++i) l.exchange(c);
  l.offset -= 10'000 * kMs;  // the neighbour rebooted: its clock is 10 s back
  EXPECT_EQ(l.exchange(c), ClockTook::kOutlier);
  EXPECT_EQ(l.exchange(c), ClockTook::kOutlier);
  EXPECT_EQ(l.exchange(c), ClockTook::kReset);
  EXPECT_EQ(c.view(l.now).state, ClockState::kJumped);
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  EXPECT_EQ(c.view(l.now).state, ClockState::kJumped);
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);
  const ClockView v = c.view(l.now);
  EXPECT_EQ(v.state, ClockState::kSynced);
  EXPECT_EQ(v.offset_ns, l.offset);
  EXPECT_EQ(c.resets(), 1u);
}

TEST(ClockSync, SilenceMakesItUnknown) {
  ClockEstimate c;
  Link l;
  for (int i = 0; i < 3; ++i) l.exchange(c);
  EXPECT_EQ(c.view(l.now + 1'900 * kMs).state, ClockState::kSynced);
  EXPECT_EQ(c.view(l.now + 2'100 * kMs).state, ClockState::kUnknown);
}

TEST(ClockSync, AfterASilenceTheOldExchangesAreLeftBehind) {
  ClockEstimate c;
  Link l;
  for (int i = 0; i < 4; ++i) l.exchange(c);
  // Ten minutes without an exchange (a cut link): the clocks drifted 30 ms (50 ppm).
  l.now += 600'000 * kMs;
  l.offset += 30 * kMs;
  EXPECT_EQ(l.exchange(c), ClockTook::kUsed);  // neither an outlier nor a jump: a new start
  EXPECT_EQ(c.view(l.now).state, ClockState::kUnknown);
  l.exchange(c);
  l.exchange(c);
  EXPECT_EQ(c.view(l.now).state, ClockState::kSynced);
  EXPECT_EQ(c.view(l.now).offset_ns, l.offset);
  EXPECT_EQ(c.outliers(), 0u);
}

TEST(ClockSync, JitterAboveTheBoundIsNoisy) {
  ClockLimits lim;
  lim.jump_s = 1.0;  // no outliers: just a wandering estimate
  ClockEstimate c(lim);
  Link l;
  for (int i = 0; i < 8; ++i) {
    l.offset += (i % 2 ? 1 : -1) * 30 * kMs;
    l.exchange(c);
  }
  const ClockView v = c.view(l.now);
  EXPECT_EQ(v.state, ClockState::kNoisy);
  EXPECT_GT(v.error_ns, 10 * kMs);
}

}  // namespace
}  // namespace convoy::comms
