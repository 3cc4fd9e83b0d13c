// The neighbour table: every rejection reason, sequence handling, receive-side staleness.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "convoy/comms/neighbour_table.hpp"
#include "convoyd/wire.hpp"

namespace {

using convoy::comms::NeighbourTable;
using convoy::comms::Reject;
using convoy::comms::WireState;
using Verdict = NeighbourTable::Verdict;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;  // a realtime clock reading [ns]

// Truck 1 (our lead, we are truck 2 of 3) driving along x at 5 m/s, sampled every 20 ms.
WireState lead_at(std::uint32_t seq) {
  WireState m;
  m.truck = 1;
  m.convoy_id = 7;
  m.seq = seq;
  m.sample_time_ns = kT0 + static_cast<std::int64_t>(seq) * 20 * kMs;
  m.px = 0.1 * seq;
  m.speed = 5.0;
  m.target_speed = 5.0;
  return m;
}
std::int64_t arrival(const WireState& m) { return m.sample_time_ns + 5 * kMs; }  // 5 ms on the way

class Table : public ::testing::Test {
 protected:
  NeighbourTable table{2, 3, 7};
  Verdict offer(const WireState& m, Reject* why = nullptr) { return table.offer(m, arrival(m), arrival(m), why); }
};

TEST_F(Table, AcceptsAStreamAndCountsGapsWithoutRejecting) {
  for (std::uint32_t k = 1; k <= 10; ++k) EXPECT_EQ(offer(lead_at(k)), Verdict::kAccepted);
  EXPECT_EQ(offer(lead_at(14)), Verdict::kAccepted);  // 11..13 lost on the way
  EXPECT_EQ(table.lead().seq_gaps, 3u);
  EXPECT_EQ(table.lead().accepted, 11u);
  EXPECT_EQ(table.rejected_total(), 0u);
  EXPECT_FALSE(table.follow().valid);
}

TEST_F(Table, RejectsEachImplausibleOrForeignSampleByReason) {
  ASSERT_EQ(offer(lead_at(1)), Verdict::kAccepted);
  struct Case {
    Reject reason;
    void (*edit)(WireState&);
  };
  const Case cases[] = {
      {Reject::kForeignConvoy, [](WireState& m) { m.convoy_id = 8; }},
      {Reject::kOwnIndex, [](WireState& m) { m.truck = 2; }},
      {Reject::kBadIndex, [](WireState& m) { m.truck = 0; }},
      {Reject::kBadIndex, [](WireState& m) { m.truck = 4; }},
      {Reject::kNonFinite, [](WireState& m) { m.py = std::numeric_limits<double>::quiet_NaN(); }},
      {Reject::kNonFinite, [](WireState& m) { m.path_s = std::numeric_limits<double>::infinity(); }},
      {Reject::kSpeed, [](WireState& m) { m.speed = 40.0; }},
      {Reject::kSpeed, [](WireState& m) { m.target_speed = -1.0; }},
      {Reject::kAccel, [](WireState& m) { m.accel = 50.0; }},
      {Reject::kSteer, [](WireState& m) { m.steer = 1.5; }},
      {Reject::kPositionJump, [](WireState& m) { m.px += 5.0; }},  // 5 m in 20 ms
      {Reject::kStale, [](WireState& m) { m.sample_time_ns -= 3'000 * kMs; }},
  };
  std::uint32_t seq = 2;
  for (const Case& c : cases) {
    WireState m = lead_at(seq);
    c.edit(m);
    Reject why{};
    const std::int64_t at = arrival(lead_at(seq));  // it arrives now, whatever it claims
    EXPECT_EQ(table.offer(m, at, at, &why), Verdict::kRejected) << to_string(c.reason);
    EXPECT_EQ(why, c.reason) << to_string(c.reason) << " reported as " << to_string(why);
  }
  EXPECT_EQ(table.rejected(Reject::kBadIndex), 2u);
  EXPECT_EQ(table.rejected_total(), std::size(cases));
  EXPECT_EQ(table.lead().accepted, 1u);  // nothing rejected got in
  EXPECT_EQ(offer(lead_at(seq)), Verdict::kAccepted);
}

TEST_F(Table, SampleFromTheFutureIsRejected) {
  WireState m = lead_at(1);
  Reject why{};
  EXPECT_EQ(table.offer(m, arrival(m), m.sample_time_ns - 500 * kMs, &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kFuture);
}

TEST_F(Table, DuplicatesOutOfOrderAndASenderRestart) {
  ASSERT_EQ(offer(lead_at(5)), Verdict::kAccepted);
  Reject why{};
  EXPECT_EQ(offer(lead_at(5), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kDuplicate);
  EXPECT_EQ(offer(lead_at(4), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kOutOfOrder);
  // A larger sequence number with an older sample is out of order too.
  WireState odd = lead_at(6);
  odd.sample_time_ns = lead_at(3).sample_time_ns;
  EXPECT_EQ(offer(odd, &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kOutOfOrder);
  // The sender rebooted: its sequence starts again, its samples are newer.
  WireState again = lead_at(1);
  again.sample_time_ns = lead_at(5).sample_time_ns + 3'000 * kMs;
  again.px = lead_at(5).px + 1.0;
  EXPECT_EQ(table.offer(again, arrival(again), arrival(again)), Verdict::kAccepted);
  EXPECT_EQ(table.lead().restarts, 1u);
}

TEST_F(Table, OtherTrucksAreNotNeighbours) {
  NeighbourTable five(3, 5, 7);
  WireState m = lead_at(1);
  m.truck = 5;  // two behind truck 3
  EXPECT_EQ(five.offer(m, 0, arrival(m)), Verdict::kNotNeighbour);
  EXPECT_EQ(five.not_neighbour(), 1u);
  m.truck = 4;
  EXPECT_EQ(five.offer(m, 1000 * kMs, arrival(m)), Verdict::kAccepted);
  EXPECT_TRUE(five.follow().valid);
  EXPECT_FALSE(five.lead().valid);  // never heard
}

TEST(FromWire, MovesTheSampleTimeIntoTheReceiversClock) {
  WireState m = lead_at(1);
  const auto r = convoy::convoyd::from_wire(m, 12.0, m.sample_time_ns + 30 * kMs);
  EXPECT_NEAR(r.t_sample, 12.0 - 0.030, 1e-12);
  EXPECT_DOUBLE_EQ(r.px, m.px);
  EXPECT_DOUBLE_EQ(r.v, 5.0);
}

}  // namespace

// --- the attack sequences of the security issue, each a case ----------------------------

namespace {

class Attack : public ::testing::Test {
 protected:
  NeighbourTable table{2, 3, 7};
  Verdict offer(const WireState& m, std::int64_t at, Reject* why = nullptr) { return table.offer(m, at, at, why); }
  // The real lead for `n` samples from seq 1, as it arrives.
  void stream(std::uint32_t from, std::uint32_t to) {
    for (std::uint32_t k = from; k <= to; ++k) ASSERT_EQ(offer(lead_at(k), arrival(lead_at(k))), Verdict::kAccepted) << k;
  }
};

TEST_F(Attack, UnknownModesAndFaultBitsAreRefused) {
  stream(1, 3);
  WireState m = lead_at(4);
  m.mode = 255;
  Reject why{};
  EXPECT_EQ(offer(m, arrival(m), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kUnknownMode);
  m = lead_at(4);
  m.faults = 0xFFFFFFFFu;
  EXPECT_EQ(offer(m, arrival(m), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kUnknownFaults);
  m = lead_at(4);
  m.mode = convoy::comms::kMaxMode;
  m.faults = convoy::comms::kKnownFaultBits;
  EXPECT_EQ(offer(m, arrival(m)), Verdict::kAccepted) << "the last mode and every known bit are fine";
}

TEST_F(Attack, ASequenceJumpOfAMillionIsRefusedAndTheRealStreamGoesOn) {
  stream(1, 5);
  WireState forged = lead_at(6);
  forged.seq = 6 + 1'000'000;
  Reject why{};
  EXPECT_EQ(offer(forged, arrival(forged), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kSequenceJump);
  stream(6, 10);  // not pushed out
  EXPECT_EQ(table.rejected(Reject::kSequenceJump), 1u);
}

TEST_F(Attack, ALegitimateJumpAfterALongSilenceIsTaken) {
  stream(1, 5);
  WireState later = lead_at(5 + 1500);  // 30 s of samples lost (a cut link), sample times alike
  later.px = lead_at(5).px + 60.0;      // far away: after 2 s of silence the jump check is off
  EXPECT_EQ(offer(later, arrival(later)), Verdict::kAccepted);
}

TEST_F(Attack, AForgedRestartMustPassTheJumpCheck) {
  stream(1, 10);
  // A smaller sequence number with a newer time, 8 m ahead: it used to count as a restart
  // and skip the position check.
  WireState forged = lead_at(11);
  forged.seq = 1;
  forged.px += 8.0;
  Reject why{};
  EXPECT_EQ(offer(forged, arrival(forged), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kPositionJump);
  EXPECT_EQ(table.lead().restarts, 0u);
  stream(11, 12);
}

TEST_F(Attack, ARestartIsTakenOnceAndASecondSoonAfterIsRefused) {
  stream(1, 10);
  // The lead reboots: sequence from 1 again, its sample times go on, its position too.
  WireState reboot = lead_at(11);
  reboot.seq = 1;
  EXPECT_EQ(offer(reboot, arrival(reboot)), Verdict::kAccepted);
  EXPECT_EQ(table.lead().restarts, 1u);
  WireState next = lead_at(12);
  next.seq = 2;
  EXPECT_EQ(offer(next, arrival(next)), Verdict::kAccepted);
  // A second "restart" 40 ms later: refused.
  WireState again = lead_at(13);
  again.seq = 1;
  Reject why{};
  EXPECT_EQ(offer(again, arrival(again), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kRestartTooSoon);
  // After restart_min_interval_s another one is believed again.
  WireState much_later = lead_at(13 + 300);  // 6 s on
  much_later.seq = 1;
  EXPECT_EQ(offer(much_later, arrival(much_later)), Verdict::kAccepted);
  EXPECT_EQ(table.lead().restarts, 2u);
}

TEST_F(Attack, AFloodGetsNoMoreThanTheRateLimit) {
  // 10 kHz for 1 s of well-formed samples (each its own sequence number and time).
  std::uint64_t accepted = 0;
  for (std::uint32_t k = 1; k <= 10'000; ++k) {
    WireState m;
    m.truck = 1;
    m.convoy_id = 7;
    m.seq = k;
    m.sample_time_ns = kT0 + static_cast<std::int64_t>(k) * 100'000;  // 0.1 ms apart
    m.px = 5.0 * 1e-4 * k;
    m.speed = 5.0;
    m.target_speed = 5.0;
    accepted += offer(m, m.sample_time_ns + 5 * kMs) == Verdict::kAccepted;
  }
  // At most 100 a second and a burst of 10; fewer, since a sample let through after the
  // limit's refusals has run its sequence ahead of its sample time (sequence_jump).
  EXPECT_LE(accepted, 111u);
  EXPECT_GE(accepted, 10u);
  EXPECT_GE(table.rejected(Reject::kRateLimit), 9'800u);
  EXPECT_GT(table.rejected(Reject::kSequenceJump), 0u);
}

TEST_F(Attack, ANormalStreamNeverHitsTheRateLimit) {
  stream(1, 500);  // 10 s at 50 Hz
  EXPECT_EQ(table.rejected_total(), 0u);
}

}  // namespace

// --- the security issue's attacks that the clock exchange and the partitions answer ----

namespace {

class Partition : public ::testing::Test {
 protected:
  NeighbourTable table{2, 3, 7};
};

// A sample dated 0.2 s ahead (forged: a wall clock cannot be trusted) was taken, and the
// real truck's next samples, older than it, were then refused as out_of_order. With ages
// on the sender's estimated clock the bound is 20 ms: the forgery is refused and the real
// stream goes on.
TEST_F(Attack, AFutureDatedForgeryNoLongerPushesOutTheRealTruck) {
  stream(1, 5);
  WireState forged = lead_at(6);
  forged.sample_time_ns += 200 * kMs;
  Reject why{};
  EXPECT_EQ(offer(forged, arrival(lead_at(6)), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kFuture);
  stream(6, 10);
  EXPECT_EQ(table.rejected(Reject::kOutOfOrder), 0u);
  // Within the bound (the clock estimate's error, twice over): taken.
  WireState early = lead_at(11);
  early.sample_time_ns += 15 * kMs;
  EXPECT_EQ(offer(early, early.sample_time_ns - 15 * kMs), Verdict::kAccepted);
}

TEST_F(Partition, ASampleForTruckKFromAnotherTrucksPartitionIsRefused) {
  WireState m = lead_at(1);
  m.heard_in = 3;  // truck 3's identity, speaking for truck 1
  Reject why{};
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kWrongPartition);
  // Even claiming our own index: that is truck 3 lying, not an impostor with our key.
  m.truck = 2;
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kWrongPartition);
  EXPECT_EQ(table.rejected(Reject::kOwnIndex), 0u);
  // Through its own partition (or unknown, as observers read): as before.
  m = lead_at(1);
  m.heard_in = 1;
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m)), Verdict::kAccepted);
  m = lead_at(2);
  m.heard_in = 0;
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m)), Verdict::kAccepted);
  EXPECT_EQ(table.rejected(Reject::kWrongPartition), 2u);
}

TEST_F(Partition, NoSampleIsAgedOnAnUnknownClock) {
  WireState m = lead_at(1);
  Reject why{};
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m), &why, false), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kClockUnknown);
  EXPECT_FALSE(table.lead().valid);
  // Who sent it is checked first: a foreign convoy or our own index stays that.
  m.truck = 2;
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m), &why, false), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kOwnIndex);
  m = lead_at(2);
  EXPECT_EQ(table.offer(m, arrival(m), arrival(m), &why, true), Verdict::kAccepted);
}

// A wall clock stepped on the receiver or the sender moves nothing: the sample's age is
// on the sender's clock, our receive time there by the estimated offset.
TEST(FromWire, ASampleTimeMovesOntoOurClockWithoutOverflow) {
  using convoy::convoyd::onto_our_clock;
  constexpr auto lo = std::numeric_limits<std::int64_t>::min();
  constexpr auto hi = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(onto_our_clock(5'000, 2'000), 3'000);
  EXPECT_EQ(onto_our_clock(lo, 1), lo);    // a hostile sample time: the far past, refused as stale
  EXPECT_EQ(onto_our_clock(hi, -1), hi);   // the far future, refused as from the future
  NeighbourTable table{2, 3, 7};
  WireState m = lead_at(1);
  m.sample_time_ns = onto_our_clock(hi, -1);
  Reject why{};
  EXPECT_EQ(table.offer(m, arrival(lead_at(1)), arrival(lead_at(1)), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kFuture);
  m.sample_time_ns = lo;
  EXPECT_EQ(table.offer(m, arrival(lead_at(1)), arrival(lead_at(1)), &why), Verdict::kRejected);
  EXPECT_EQ(why, Reject::kStale);
}

TEST(FromWire, TheAgeComesFromTheSendersClockNotOurs) {
  WireState m = lead_at(1);
  const std::int64_t offset = 10'000'000 * kMs;  // its wire clock runs 10 000 s ahead of our monotonic clock
  const std::int64_t recv_mono = m.sample_time_ns - offset + 30 * kMs;
  const auto r = convoy::convoyd::from_wire(m, 12.0, recv_mono + offset);
  EXPECT_NEAR(r.t_sample, 12.0 - 0.030, 1e-9);
}

}  // namespace
