// The wall-clock shift (tests/support/clock_shift.c, LD_PRELOAD) on another process:
// clock_probe reads every wall clock and the monotonic ones with the library preloaded,
// and this process, unshifted, compares. One host, one CLOCK_MONOTONIC: a monotonic read
// there lies between this process's reads before and after it, and CLOCK_REALTIME minus
// CLOCK_MONOTONIC is the same in both processes but for the shift.
#include <gtest/gtest.h>

#include <time.h>

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "run_program.hpp"

namespace {

std::int64_t read(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return std::int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
}

// One line of clock_probe.
struct Reading {
  std::int64_t realtime, coarse, system_clock, gettimeofday, timespec_get, time_s, monotonic, boottime;
};

struct Probe {
  convoy::test::Outcome outcome;
  std::vector<Reading> readings;
  std::int64_t mono_before, mono_after, boot_before, boot_after;
  double wall_minus_mono_s;  // this process's, unshifted
};

// clock_probe `times` with the library preloaded and CONVOY_CLOCK_SHIFT=`shift`.
Probe probe(const std::string& shift, const std::string& times) {
  Probe p{};
  const std::int64_t wall = read(CLOCK_REALTIME);
  p.mono_before = read(CLOCK_MONOTONIC);
  p.boot_before = read(CLOCK_BOOTTIME);
  p.wall_minus_mono_s = 1e-9 * static_cast<double>(wall - p.mono_before);
  p.outcome = convoy::test::run_program(
      "LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) + " CONVOY_CLOCK_SHIFT='" + shift + "' " + CLOCK_PROBE_PATH, times);
  p.mono_after = read(CLOCK_MONOTONIC);
  p.boot_after = read(CLOCK_BOOTTIME);
  std::istringstream in(p.outcome.out);
  Reading r{};
  while (in >> r.realtime >> r.coarse >> r.system_clock >> r.gettimeofday >> r.timespec_get >> r.time_s >> r.monotonic >>
         r.boottime) {
    p.readings.push_back(r);
  }
  return p;
}

// A wall clock's reading minus the probe's monotonic one, less this process's: the shift [s].
double shift_of(const Probe& p, std::int64_t wall_ns, const Reading& r) {
  return 1e-9 * static_cast<double>(wall_ns - r.monotonic) - p.wall_minus_mono_s;
}

void expect_shifted(const Probe& p, const Reading& r, double shift_s, double tol_s) {
  EXPECT_NEAR(shift_of(p, r.realtime, r), shift_s, tol_s) << "clock_gettime(CLOCK_REALTIME)";
  EXPECT_NEAR(shift_of(p, r.coarse, r), shift_s, tol_s + 0.01) << "clock_gettime(CLOCK_REALTIME_COARSE)";
  EXPECT_NEAR(shift_of(p, r.system_clock, r), shift_s, tol_s) << "std::chrono::system_clock::now()";
  EXPECT_NEAR(shift_of(p, r.gettimeofday, r), shift_s, tol_s) << "gettimeofday";
  EXPECT_NEAR(shift_of(p, r.timespec_get, r), shift_s, tol_s) << "timespec_get";
  EXPECT_NEAR(shift_of(p, r.time_s * 1000000000, r), shift_s, tol_s + 1.0) << "time";
}

void expect_monotonic_unchanged(const Probe& p) {
  for (const Reading& r : p.readings) {
    EXPECT_GE(r.monotonic, p.mono_before);
    EXPECT_LE(r.monotonic, p.mono_after);
    EXPECT_GE(r.boottime, p.boot_before);
    EXPECT_LE(r.boottime, p.boot_after);
  }
}

TEST(ClockShift, WithoutTheLibraryTheProbeReadsTheClocksOfThisProcess) {
  const std::int64_t wall = read(CLOCK_REALTIME), mono = read(CLOCK_MONOTONIC);
  const auto out = convoy::test::run_program(CLOCK_PROBE_PATH, "0");
  ASSERT_EQ(out.exit_code, 0) << out.err;
  std::istringstream in(out.out);
  Reading r{};
  ASSERT_TRUE(in >> r.realtime >> r.coarse >> r.system_clock >> r.gettimeofday >> r.timespec_get >> r.time_s >>
              r.monotonic >> r.boottime)
      << out.out;
  Probe p{};
  p.wall_minus_mono_s = 1e-9 * static_cast<double>(wall - mono);
  expect_shifted(p, r, 0.0, 0.1);
}

TEST(ClockShift, PlusTenShiftsEveryWallClockAndLeavesMonotonicAlone) {
  const Probe p = probe("10", "0");
  ASSERT_EQ(p.outcome.exit_code, 0) << p.outcome.err;
  ASSERT_EQ(p.readings.size(), 1u) << p.outcome.out;
  expect_shifted(p, p.readings[0], 10.0, 0.5);
  expect_monotonic_unchanged(p);
}

TEST(ClockShift, NegativeFractionalShiftAppliesFromTheFirstCall) {
  const Probe p = probe("-0.3", "0");
  ASSERT_EQ(p.outcome.exit_code, 0) << p.outcome.err;
  ASSERT_EQ(p.readings.size(), 1u) << p.outcome.out;
  expect_shifted(p, p.readings[0], -0.3, 0.1);
  expect_monotonic_unchanged(p);
}

TEST(ClockShift, AStepIsUnshiftedAtFirstAndShiftedAfterItsTime) {
  const Probe p = probe("-0.3@1", "0 0.7 1.4");
  ASSERT_EQ(p.outcome.exit_code, 0) << p.outcome.err;
  ASSERT_EQ(p.readings.size(), 3u) << p.outcome.out;
  expect_shifted(p, p.readings[0], 0.0, 0.1);
  expect_shifted(p, p.readings[1], 0.0, 0.1);
  expect_shifted(p, p.readings[2], -0.3, 0.1);
  expect_monotonic_unchanged(p);
  // The probe's own monotonic clock ran on through the step.
  EXPECT_GE(p.readings[2].monotonic - p.readings[0].monotonic, 1'300'000'000);
}

// A deadline on the shifted clock is waited for on it: a pthread_cond_timedwait 0.2 s
// after a shifted read (as Cyclone DDS waits) takes 0.2 s, not 2.2 s, and with a
// negative shift does not return at once (then every Cyclone wait under 0.3 s spun).
TEST(ClockShift, RealtimeDeadlinesOfConditionVariablesAreOnTheShiftedClock) {
  for (const char* shift : {"2", "-0.3", "0"}) {
    const auto out = convoy::test::run_program(
        "LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) + " CONVOY_CLOCK_SHIFT=" + shift + " " + CLOCK_PROBE_PATH, "wait");
    ASSERT_EQ(out.exit_code, 0) << out.err;
    std::istringstream in(out.out);
    std::int64_t cond_ns = 0, cv_ns = 0, mono_ns = 0;
    ASSERT_TRUE(in >> cond_ns >> cv_ns >> mono_ns) << out.out;
    // A CLOCK_MONOTONIC condition variable's deadline stands: the library tells the two
    // kinds apart by what pthread_cond_init was given (clock_shift.c says why).
    EXPECT_GE(mono_ns, 190'000'000) << "CLOCK_MONOTONIC condition variable, shift " << shift;
    EXPECT_LE(mono_ns, 700'000'000) << "CLOCK_MONOTONIC condition variable, shift " << shift;
    EXPECT_GE(cond_ns, 190'000'000) << "pthread_cond_timedwait, shift " << shift;
    EXPECT_LE(cond_ns, 700'000'000) << "pthread_cond_timedwait, shift " << shift;
    EXPECT_GE(cv_ns, 190'000'000) << "std::condition_variable::wait_until, shift " << shift;
    EXPECT_LE(cv_ns, 700'000'000) << "std::condition_variable::wait_until, shift " << shift;
  }
}

TEST(ClockShift, AMalformedValueEndsTheProcessWithExitCodeTwoAndSaysWhy) {
  for (const char* raw : {"bogus", "", "1.5x", "1@-2", "nan", "inf", "1e3", "0.3@", "5.", "1.0000000001"}) {
    const std::string bad = raw;
    const Probe p = probe(bad, "0");
    EXPECT_EQ(p.outcome.exit_code, 2) << "'" << bad << "'";
    EXPECT_TRUE(p.readings.empty()) << "'" << bad << "' ran unshifted: " << p.outcome.out;
    EXPECT_NE(p.outcome.err.find("clock_shift: CONVOY_CLOCK_SHIFT='" + bad + "': "), std::string::npos) << p.outcome.err;
    EXPECT_NE(p.outcome.err.find("expected OFFSET_S or OFFSET_S@T_S"), std::string::npos) << p.outcome.err;
  }
}

TEST(ClockShift, PreloadedWithoutTheVariableEndsTheProcessWithExitCodeTwo) {
  const auto out = convoy::test::run_program(
      "env -u CONVOY_CLOCK_SHIFT LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) + " " + CLOCK_PROBE_PATH, "0");
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_TRUE(out.out.empty()) << out.out;
  EXPECT_NE(out.err.find("clock_shift: CONVOY_CLOCK_SHIFT: not set"), std::string::npos) << out.err;
}

}  // namespace
