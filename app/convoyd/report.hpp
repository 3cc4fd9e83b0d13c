#pragma once
// The run report: the timing table, the summary lines and the --profile-json object,
// made after the tasks have joined (allocates freely).
#include <array>
#include <cstdint>
#include <string>

#include "convoy/comms/dds_link.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoyd/process.hpp"

namespace convoy::convoyd {

// What the run switch and the shutdown measured, for the report.
struct RunFacts {
  std::int64_t run_end_ns = 0;
  std::int64_t allocations = 0;  // whole process after init
  bool counter_ok = false;       // the allocation counter's self-test
  long major_faults = 0, minor_faults = 0;
  bool memory_locked = false;
  int stop_signal = 0;
  std::array<runtime::ThreadSetup, kTaskCount> threads{};
  // Read from the DDS link before it was closed.
  std::array<std::uint32_t, comms::kMaxTrucks + 1> deadline_missed{}, liveliness_lost{};
  std::uint64_t dds_write_errors = 0;
  std::array<comms::ClockReport, 2> clocks{};  // the lead's and the follower's, at the end
  std::uint64_t clock_rejected = 0, clock_replies_sent = 0;
};

// Prints the table and summary to stdout; writes the JSON when asked. Returns an exit code.
int report(const Process& p, const RunFacts& f, double profile_s, const std::string& profile_json);

}  // namespace convoy::convoyd
