#pragma once
// convoy-log info: what one field log holds, in brief. Its channels and message counts,
// the mode changes and the counter and fault-bit changes over time, the control task's
// deadline misses and timing (Profile), the solver's statistics (Period), the neighbour
// rejections by reason (Counters), the log's own drops and whether the file was closed.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/log_file.hpp"

namespace convoy::logtool {

struct InfoChannel {
  std::string topic;
  std::uint64_t messages = 0;  // in the file
  std::uint64_t decoded = 0;   // ...read with this build's record (0 for a foreign schema)
};

struct InfoModeChange {
  double t = 0.0;
  std::string from, to, reason;
};

// A counter of the Counters record that rose (or, for guard_trip, changed) from one
// record to the next; the first record is compared with zero.
struct InfoCounterChange {
  double t = 0.0;
  std::string counter;  // the column name; neighbour_rejected by reason: neighbour_rejected.<reason>
  std::uint64_t from = 0, to = 0;
};

// A Period whose fault bits (hal_faults, odom_faults) differ from the period before.
struct InfoFaultChange {
  double t = 0.0;
  std::string field;  // hal_faults or odom_faults
  std::uint32_t from = 0, to = 0;
  std::string names;  // the bits set now, by name ("link,device"); empty: none
};

struct InfoTask {
  std::string name;
  std::uint64_t activations = 0, missed_deadlines = 0, allocations = 0;
  double wake_p99_us = 0, wake_max_us = 0, exec_p50_us = 0, exec_p99_us = 0, exec_max_us = 0;
  std::optional<double> first_miss_t;  // t of the first Profile record with a miss (records come once a second)
};

struct InfoSolver {
  std::uint64_t periods = 0;
  double iterations_mean = 0.0;
  std::int32_t iterations_max = 0;
  std::map<std::string, std::uint64_t> status;  // solve_status by name, every name present
  double step_us_p50 = 0, step_us_p99 = 0, step_us_max = 0;
};

struct Info {
  std::string path;
  std::string version, truck_index, convoy_id, convoy_size, hal, segment;  // run metadata, "" when absent
  bool closed = false;     // footer and closing magic: the writer closed the file
  bool truncated = false;  // cut inside or after a record, before the footer
  std::string problem;     // the reader's word on where it stopped, if it did
  std::optional<double> t_first, t_last;  // mission clock span of every record with a time [s]
  std::uint64_t messages = 0;
  std::vector<InfoChannel> channels;
  std::vector<std::string> foreign_schemas;
  std::uint64_t decode_errors = 0;
  std::string first_decode_error;
  std::string final_mode;  // the last Period's mode; "" without periods
  std::vector<InfoModeChange> mode_changes;
  std::vector<InfoCounterChange> counter_changes;
  std::vector<InfoFaultChange> fault_changes;
  std::vector<InfoTask> tasks;  // from the last Profile record; empty without one
  InfoSolver solver;
  std::map<std::string, std::uint64_t> rejected;  // neighbour_rejected by comms::Reject name, from the last Counters
  std::uint64_t rejected_total = 0, not_ours = 0;
  std::uint64_t log_dropped = 0;     // the last Counters' log_dropped
  std::uint64_t missing_periods = 0; // gaps in Period.period (dropped records)
  bool have_counters = false, have_profile = false;
};

[[nodiscard]] Info info(const fieldlog::LogFile& f);
[[nodiscard]] nlohmann::ordered_json to_json(const Info& i);
[[nodiscard]] std::string to_text(const Info& i);

}  // namespace convoy::logtool
