#pragma once
// convoy-log metrics: the paper's convoy metrics over the logs of one run, one file per
// truck, as convoy-sim computes them (app/sim/src/simulator.cpp, measure()), but on what
// the trucks estimated: a log holds every truck's odometry pose, not ground truth.
//
// The trucks' poses are put on one CLOCK_REALTIME time line (each pose at its odometry
// sample's time: Period.t_real_ns, the activation's start, less t - odom_t),
// interpolated linearly onto a common grid of the control period over the span every
// truck has poses for, and at every grid point:
//   gap_i   = |rear axle of truck i-1 - rear axle of truck i|        (i = 2..L)
//   e_m2    = |gap_i - d_desired|, d_desired = k_min_gap + lambda1 * v_t
//   e_m1    = |dist(i-1, i+1) / 2 - gap_i| for i < L, |dist(L-2, L) / 2 - gap_L| for i = L  (L >= 3)
//   min gap = the smallest distance between consecutive trucks' footprint rectangles
// with v_t the foremost truck's Period.target_speed at that time and the gains from its
// logged controller.yaml.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/log_file.hpp"

namespace convoy::logtool {

// Logs that cannot be measured together: another convoy, a truck index twice, spans
// that do not overlap, a truck missing between two. The message names the file.
struct MetricsRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct MetricsTruck {
  int index = 0;
  std::string path;
  std::uint64_t periods = 0, poses = 0;  // periods in the log; distinct odometry poses among them
  std::int64_t first_ns = 0, last_ns = 0;  // its poses' span, CLOCK_REALTIME
};

struct MetricsPair {
  int lead = 0, follow = 0;  // truck indices
  double gap_mean_m = 0, gap_min_m = 0;  // rear axle to rear axle
  double min_gap_m = 0;                  // footprint to footprint
  double em2_mean = 0;
  std::optional<double> em1_mean;        // L >= 3
};

struct Footprint {
  double length_m = 0, width_m = 0, wheelbase_m = 0;
  std::string source;
};

struct Metrics {
  std::string convoy_id;
  std::vector<MetricsTruck> trucks;  // by index
  std::int64_t start_ns = 0, end_ns = 0;  // the common span, CLOCK_REALTIME
  double dt_s = 0.0;                      // the grid's step
  std::uint64_t samples = 0;              // grid points measured
  std::uint64_t samples_skipped = 0;      // ...left out: a truck's poses more than kMaxBracketPeriods apart there
  double k_min_gap = 0, lambda1 = 0;
  std::string gains_source;
  double target_speed_mean = 0, desired_gap_mean = 0;
  std::optional<double> em1_mean;
  double em2_mean = 0, min_gap_m = 0;
  Footprint footprint;
  std::vector<MetricsPair> pairs;
  std::vector<std::string> notes;
  // With keep_series: every measured grid point's time [s from start_ns] and each pair's
  // rear-axle gap there (pairs order), for convoy-log plot.
  std::vector<double> series_t, series_desired;  // ...and d_desired there [m]
  std::vector<std::vector<double>> series_gap;
};

// A grid point between two poses of a truck farther apart than this many control periods
// (a pause, a gap in the log) is not measured rather than interpolated across.
inline constexpr double kMaxBracketPeriods = 4.0;

// A rotated log's files joined: files of one truck and one start (truck_index and
// started_utc_ns alike) become one LogFile, their records in segment order (periods,
// modes, counters, profiles); every other file is kept as it is.
[[nodiscard]] std::vector<fieldlog::LogFile> join_segments(std::vector<fieldlog::LogFile> logs);

// Throws MetricsRefused (see above), std::runtime_error for a log without what it needs.
[[nodiscard]] Metrics metrics(const std::vector<fieldlog::LogFile>& logs, bool keep_series = false);
[[nodiscard]] nlohmann::ordered_json to_json(const Metrics& m);
[[nodiscard]] std::string to_text(const Metrics& m);

}  // namespace convoy::logtool
