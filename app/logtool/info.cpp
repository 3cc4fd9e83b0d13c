#include "info.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <type_traits>

#include "convoy/comms/neighbour_table.hpp"
#include "convoy/control/ilqr.hpp"
#include "convoy/fieldlog/cdr.hpp"
#include "convoy/hal/types.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "stats.hpp"

namespace convoy::logtool {

static_assert(fieldlog::kLogRejectReasons == static_cast<int>(comms::kRejectReasons),
              "Counters.neighbour_rejected holds comms::Reject's reasons in their order");

namespace {

// The Counters record's counts by name, in its field order: its times left out,
// neighbour_rejected as one count per reason.
class CounterValues {
 public:
  template <class T>
  void operator()(const char* name, const T& value, const char* /*unit*/, const char* /*doc*/) {
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>) {
      return;  // t, t_real_ns
    } else if constexpr (fieldlog::detail::is_std_array<T>::value) {
      for (std::size_t k = 0; k < value.size(); ++k) {
        values.emplace_back(std::string(name) + "." + comms::to_string(static_cast<comms::Reject>(k)), value[k]);
      }
    } else {
      values.emplace_back(name, static_cast<std::uint64_t>(value));
    }
  }
  template <class Sub>
  void group(const char* /*name*/, Sub& /*sub*/) {}
  std::vector<std::pair<std::string, std::uint64_t>> values;
};

std::vector<std::pair<std::string, std::uint64_t>> counter_values(fieldlog::Counters c) {
  CounterValues v;
  c.visit(v);
  return std::move(v.values);
}

std::string fault_names(std::uint32_t bits) {
  std::string s;
  auto add = [&](std::uint32_t bit, const char* name) {
    if ((bits & bit) == 0) return;
    if (!s.empty()) s += ',';
    s += name;
    bits &= ~bit;
  };
  add(hal::fault::kDevice, "device");
  add(hal::fault::kLink, "link");
  add(hal::fault::kPoseJump, "pose_jump");
  if (bits != 0) {
    if (!s.empty()) s += ',';
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%x", bits);
    s += buf;
  }
  return s;
}

std::string solve_status_name(std::uint8_t s) {
  if (s <= static_cast<std::uint8_t>(control::SolveStatus::kNumericalFailure)) {
    return control::to_string(static_cast<control::SolveStatus>(s));
  }
  return "status_" + std::to_string(s);
}

template <class R>
void widen(const std::vector<R>& v, std::optional<double>& lo, std::optional<double>& hi) {
  for (const R& r : v) {
    if (!lo || r.t < *lo) lo = r.t;
    if (!hi || r.t > *hi) hi = r.t;
  }
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == sep) out.emplace_back();
    else out.back() += c;
  }
  return out;
}

nlohmann::ordered_json opt(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json str_or_null(const std::string& s) {
  return s.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(s);
}

template <class R>
std::uint64_t decoded_count(const fieldlog::LogFile& f) {
  if constexpr (std::is_same_v<R, fieldlog::Period>) return f.periods.size();
  else if constexpr (std::is_same_v<R, fieldlog::ModeChange>) return f.modes.size();
  else if constexpr (std::is_same_v<R, fieldlog::NeighbourRx>) return f.rx.size();
  else if constexpr (std::is_same_v<R, fieldlog::StationCommand>) return f.station.size();
  else if constexpr (std::is_same_v<R, fieldlog::Mission>) return f.missions.size();
  else if constexpr (std::is_same_v<R, fieldlog::Grid>) return f.grids.size();
  else if constexpr (std::is_same_v<R, fieldlog::Profile>) return f.profiles.size();
  else if constexpr (std::is_same_v<R, fieldlog::Counters>) return f.counters.size();
  else return f.can.size();
}

template <class R>
void add_decoded(const fieldlog::LogFile& f, std::map<std::string, std::uint64_t>& m) {
  m[R::kTopic] = decoded_count<R>(f);
}

}  // namespace

Info info(const fieldlog::LogFile& f) {
  Info i;
  i.path = f.path;
  i.version = fieldlog::run_value(f, "version");
  i.truck_index = fieldlog::run_value(f, "truck_index");
  i.convoy_id = fieldlog::run_value(f, "convoy_id");
  i.convoy_size = fieldlog::run_value(f, "convoy_size");
  i.hal = fieldlog::run_value(f, "hal");
  i.segment = fieldlog::run_value(f, "segment");
  i.closed = f.read.complete;
  i.truncated = f.read.truncated;
  i.problem = f.read.problem;

  widen(f.periods, i.t_first, i.t_last);
  widen(f.modes, i.t_first, i.t_last);
  widen(f.rx, i.t_first, i.t_last);
  widen(f.station, i.t_first, i.t_last);
  widen(f.missions, i.t_first, i.t_last);
  widen(f.grids, i.t_first, i.t_last);
  widen(f.profiles, i.t_first, i.t_last);
  widen(f.counters, i.t_first, i.t_last);
  widen(f.can, i.t_first, i.t_last);

  // Channels: ours in channel order, then any other the file holds.
  std::map<std::string, std::uint64_t> decoded;
  add_decoded<fieldlog::Period>(f, decoded);
  add_decoded<fieldlog::ModeChange>(f, decoded);
  add_decoded<fieldlog::NeighbourRx>(f, decoded);
  add_decoded<fieldlog::StationCommand>(f, decoded);
  add_decoded<fieldlog::Mission>(f, decoded);
  add_decoded<fieldlog::Grid>(f, decoded);
  add_decoded<fieldlog::Profile>(f, decoded);
  add_decoded<fieldlog::Counters>(f, decoded);
  add_decoded<fieldlog::CanFrame>(f, decoded);
  const char* order[] = {fieldlog::Period::kTopic,  fieldlog::ModeChange::kTopic, fieldlog::NeighbourRx::kTopic,
                         fieldlog::StationCommand::kTopic, fieldlog::Mission::kTopic, fieldlog::Grid::kTopic,
                         fieldlog::Profile::kTopic, fieldlog::Counters::kTopic, fieldlog::CanFrame::kTopic};
  for (const char* topic : order) {
    const auto it = f.messages_by_topic.find(topic);
    if (it == f.messages_by_topic.end()) continue;
    i.channels.push_back({topic, it->second, decoded[topic]});
  }
  for (const auto& [topic, n] : f.messages_by_topic) {
    if (decoded.count(topic) == 0) i.channels.push_back({topic, n, 0});
  }
  for (const auto& c : i.channels) i.messages += c.messages;
  i.foreign_schemas = f.foreign_schemas;
  std::sort(i.foreign_schemas.begin(), i.foreign_schemas.end());
  i.foreign_schemas.erase(std::unique(i.foreign_schemas.begin(), i.foreign_schemas.end()), i.foreign_schemas.end());
  i.decode_errors = f.decode_errors;
  i.first_decode_error = f.first_decode_error;

  // Modes.
  for (const auto& m : f.modes) i.mode_changes.push_back({m.t, m.from_name, m.to_name, m.reason_name});
  if (!f.periods.empty()) i.final_mode = stack::to_string(static_cast<stack::RunMode>(f.periods.back().mode));

  // Counters: every rise, the first record against zero. `scans` counts every LiDAR
  // revolution: a total, not news.
  std::vector<std::pair<std::string, std::uint64_t>> prev = counter_values(fieldlog::Counters{});
  for (const auto& c : f.counters) {
    const auto now = counter_values(c);
    for (std::size_t k = 0; k < now.size(); ++k) {
      if (now[k].first == "scans") continue;
      const bool changed = now[k].first == "guard_trip" ? now[k].second != prev[k].second : now[k].second > prev[k].second;
      if (changed) i.counter_changes.push_back({c.t, now[k].first, prev[k].second, now[k].second});
    }
    prev = now;
  }
  if (!f.counters.empty()) {
    const fieldlog::Counters& last = f.counters.back();
    i.have_counters = true;
    for (std::size_t k = 0; k < comms::kRejectReasons; ++k) {
      i.rejected[comms::to_string(static_cast<comms::Reject>(k))] = last.neighbour_rejected[k];
      i.rejected_total += last.neighbour_rejected[k];
    }
    i.not_ours = last.neighbour_not_ours;
    i.log_dropped = last.log_dropped;
  } else {
    for (std::size_t k = 0; k < comms::kRejectReasons; ++k) i.rejected[comms::to_string(static_cast<comms::Reject>(k))] = 0;
  }

  // Fault bits, period by period.
  std::uint32_t hal = 0, odom = 0;
  for (const auto& p : f.periods) {
    if (p.hal_faults != hal) i.fault_changes.push_back({p.t, "hal_faults", hal, p.hal_faults, fault_names(p.hal_faults)});
    if (p.odom_faults != odom) {
      i.fault_changes.push_back({p.t, "odom_faults", odom, p.odom_faults, fault_names(p.odom_faults)});
    }
    hal = p.hal_faults;
    odom = p.odom_faults;
  }

  // Deadlines: the profiler's figures are since the start, so the last record has them all.
  if (!f.profiles.empty()) {
    i.have_profile = true;
    const fieldlog::Profile& last = f.profiles.back();
    const auto names = split(last.tasks, ',');
    for (std::size_t k = 0; k < static_cast<std::size_t>(fieldlog::kLogTasks); ++k) {
      InfoTask t;
      t.name = k < names.size() && !names[k].empty() ? names[k] : "task_" + std::to_string(k);
      t.activations = last.activations[k];
      t.missed_deadlines = last.missed_deadlines[k];
      t.allocations = last.allocations[k];
      t.wake_p99_us = last.wake_p99_us[k];
      t.wake_max_us = last.wake_max_us[k];
      t.exec_p50_us = last.exec_p50_us[k];
      t.exec_p99_us = last.exec_p99_us[k];
      t.exec_max_us = last.exec_max_us[k];
      for (const auto& p : f.profiles) {
        if (p.missed_deadlines[k] > 0) {
          t.first_miss_t = p.t;
          break;
        }
      }
      i.tasks.push_back(std::move(t));
    }
  }

  // The solver, and the periods the log lost.
  InfoSolver& s = i.solver;
  for (std::uint8_t k = 0; k <= static_cast<std::uint8_t>(control::SolveStatus::kNumericalFailure); ++k) {
    s.status[solve_status_name(k)] = 0;
  }
  std::vector<double> step_us;
  step_us.reserve(f.periods.size());
  double iterations_sum = 0.0;
  std::optional<std::uint64_t> last_period;
  for (const auto& p : f.periods) {
    ++s.periods;
    iterations_sum += p.iterations;
    s.iterations_max = std::max(s.iterations_max, p.iterations);
    ++s.status[solve_status_name(p.solve_status)];
    step_us.push_back(static_cast<double>(p.step_ns) * 1e-3);
    if (last_period && p.period > *last_period + 1) i.missing_periods += p.period - *last_period - 1;
    last_period = p.period;
  }
  if (s.periods > 0) s.iterations_mean = iterations_sum / static_cast<double>(s.periods);
  s.step_us_p50 = percentile(step_us, 0.50);
  s.step_us_p99 = percentile(step_us, 0.99);
  s.step_us_max = step_us.empty() ? 0.0 : *std::max_element(step_us.begin(), step_us.end());
  return i;
}

nlohmann::ordered_json to_json(const Info& i) {
  using J = nlohmann::ordered_json;
  J j;
  j["file"] = i.path;
  j["version"] = str_or_null(i.version);
  j["truck_index"] = int_or_null(i.truck_index);
  j["convoy_size"] = int_or_null(i.convoy_size);
  j["convoy_id"] = int_or_null(i.convoy_id);
  j["hal"] = str_or_null(i.hal);
  j["segment"] = int_or_null(i.segment);
  j["closed"] = i.closed;
  j["truncated"] = i.truncated;
  j["problem"] = str_or_null(i.problem);
  j["duration_s"] = i.t_first ? J(*i.t_last - *i.t_first) : J(nullptr);
  j["t_first_s"] = opt(i.t_first);
  j["t_last_s"] = opt(i.t_last);
  j["messages"] = i.messages;
  J ch = J::array();
  for (const auto& c : i.channels) ch.push_back({{"topic", c.topic}, {"messages", c.messages}, {"decoded", c.decoded}});
  j["channels"] = ch;
  j["foreign_schemas"] = i.foreign_schemas;
  j["decode_errors"] = i.decode_errors;
  j["first_decode_error"] = str_or_null(i.first_decode_error);
  j["final_mode"] = str_or_null(i.final_mode);
  J modes = J::array();
  for (const auto& m : i.mode_changes) modes.push_back({{"t", m.t}, {"from", m.from}, {"to", m.to}, {"reason", m.reason}});
  j["mode_changes"] = modes;
  J counters = J::array();
  for (const auto& c : i.counter_changes) {
    counters.push_back({{"t", c.t}, {"counter", c.counter}, {"from", c.from}, {"to", c.to}});
  }
  j["counter_changes"] = counters;
  J faults = J::array();
  for (const auto& c : i.fault_changes) {
    faults.push_back({{"t", c.t}, {"field", c.field}, {"from", c.from}, {"to", c.to}, {"bits", c.names}});
  }
  j["fault_changes"] = faults;
  J tasks = J::array();
  std::uint64_t missed = 0;
  for (const auto& t : i.tasks) {
    missed += t.missed_deadlines;
    tasks.push_back({{"name", t.name},
                     {"activations", t.activations},
                     {"missed_deadlines", t.missed_deadlines},
                     {"first_miss_t", opt(t.first_miss_t)},
                     {"allocations", t.allocations},
                     {"wake_p99_us", t.wake_p99_us},
                     {"wake_max_us", t.wake_max_us},
                     {"exec_p50_us", t.exec_p50_us},
                     {"exec_p99_us", t.exec_p99_us},
                     {"exec_max_us", t.exec_max_us}});
  }
  j["deadlines"] = {{"profiled", i.have_profile}, {"missed_total", missed}, {"tasks", tasks}};
  const InfoSolver& s = i.solver;
  J status = J::object();
  for (const auto& [name, n] : s.status) status[name] = n;
  j["solver"] = {{"periods", s.periods},
                 {"iterations_mean", s.iterations_mean},
                 {"iterations_max", s.iterations_max},
                 {"solve_status", status},
                 {"step_us_p50", s.step_us_p50},
                 {"step_us_p99", s.step_us_p99},
                 {"step_us_max", s.step_us_max}};
  J by_reason = J::object();
  for (std::size_t k = 0; k < comms::kRejectReasons; ++k) {
    const char* name = comms::to_string(static_cast<comms::Reject>(k));
    by_reason[name] = i.rejected.at(name);
  }
  j["rejections"] = {{"counted", i.have_counters}, {"total", i.rejected_total}, {"not_ours", i.not_ours},
                     {"by_reason", by_reason}};
  j["log"] = {{"dropped", i.log_dropped}, {"missing_periods", i.missing_periods}};
  return j;
}

namespace {

// At most this many events of a kind in the text; --json has them all.
constexpr std::size_t kTextEvents = 40;

unsigned long long ull(std::uint64_t v) { return static_cast<unsigned long long>(v); }

}  // namespace

std::string to_text(const Info& i) {
  std::string s;
  appendf(s, "%s\n", i.path.c_str());
  appendf(s, "  version %s, truck %s of %s, convoy %s, hal %s, segment %s\n", i.version.empty() ? "?" : i.version.c_str(),
          i.truck_index.empty() ? "?" : i.truck_index.c_str(), i.convoy_size.empty() ? "?" : i.convoy_size.c_str(),
          i.convoy_id.empty() ? "?" : i.convoy_id.c_str(), i.hal.empty() ? "?" : i.hal.c_str(),
          i.segment.empty() ? "?" : i.segment.c_str());
  if (i.closed) {
    s += "  file: closed properly\n";
  } else {
    appendf(s, "  file: NOT closed (%s): %s\n", i.truncated ? "cut" : "damaged", i.problem.c_str());
  }
  if (i.t_first) {
    appendf(s, "  duration %.3f s (mission clock %.3f to %.3f s), %llu messages\n", *i.t_last - *i.t_first, *i.t_first,
            *i.t_last, ull(i.messages));
  } else {
    appendf(s, "  no timed records, %llu messages\n", ull(i.messages));
  }
  s += "channels:\n";
  for (const auto& c : i.channels) {
    appendf(s, "  %-22s %8llu", c.topic.c_str(), ull(c.messages));
    if (c.decoded != c.messages) appendf(s, "  (%llu decoded)", ull(c.decoded));
    s += "\n";
  }
  for (const auto& t : i.foreign_schemas) appendf(s, "  %s: written by a build whose record differs, not read\n", t.c_str());
  if (i.decode_errors) appendf(s, "  %llu messages not decoded, the first: %s\n", ull(i.decode_errors), i.first_decode_error.c_str());

  appendf(s, "modes: %zu changes, final %s\n", i.mode_changes.size(), i.final_mode.empty() ? "?" : i.final_mode.c_str());
  for (std::size_t k = 0; k < i.mode_changes.size() && k < kTextEvents; ++k) {
    const auto& m = i.mode_changes[k];
    appendf(s, "  t=%9.3f s  %s -> %s (%s)\n", m.t, m.from.c_str(), m.to.c_str(), m.reason.c_str());
  }
  if (i.mode_changes.size() > kTextEvents) appendf(s, "  ... %zu more (--json)\n", i.mode_changes.size() - kTextEvents);
  if (!i.have_counters) {
    s += "counters: none logged\n";
  } else {
    appendf(s, "counters: %zu rises\n", i.counter_changes.size());
    for (std::size_t k = 0; k < i.counter_changes.size() && k < kTextEvents; ++k) {
      const auto& c = i.counter_changes[k];
      appendf(s, "  t=%9.3f s  %s %llu -> %llu\n", c.t, c.counter.c_str(), ull(c.from), ull(c.to));
    }
    if (i.counter_changes.size() > kTextEvents) {
      appendf(s, "  ... %zu more (--json)\n", i.counter_changes.size() - kTextEvents);
    }
  }
  appendf(s, "fault bits: %zu changes\n", i.fault_changes.size());
  for (std::size_t k = 0; k < i.fault_changes.size() && k < kTextEvents; ++k) {
    const auto& c = i.fault_changes[k];
    appendf(s, "  t=%9.3f s  %s 0x%x -> 0x%x (%s)\n", c.t, c.field.c_str(), c.from, c.to,
            c.names.empty() ? "none" : c.names.c_str());
  }
  if (i.fault_changes.size() > kTextEvents) appendf(s, "  ... %zu more (--json)\n", i.fault_changes.size() - kTextEvents);

  if (!i.have_profile) {
    s += "deadlines: no profile record\n";
  } else {
    s += "deadlines (the profiler's figures since the start, at the last record):\n";
    appendf(s, "  %-12s %11s %7s %10s %12s %12s %12s %12s\n", "task", "activations", "missed", "first_miss",
            "wake_p99_us", "wake_max_us", "exec_p99_us", "exec_max_us");
    for (const auto& t : i.tasks) {
      char first[32] = "-";
      if (t.first_miss_t) std::snprintf(first, sizeof first, "%.1f s", *t.first_miss_t);
      appendf(s, "  %-12s %11llu %7llu %10s %12.1f %12.1f %12.1f %12.1f\n", t.name.c_str(), ull(t.activations),
              ull(t.missed_deadlines), first, t.wake_p99_us, t.wake_max_us, t.exec_p99_us, t.exec_max_us);
    }
  }
  const InfoSolver& sv = i.solver;
  appendf(s, "solver: %llu periods, iterations mean %.2f max %d; step p50 %.1f us p99 %.1f us max %.1f us\n",
          ull(sv.periods), sv.iterations_mean, sv.iterations_max, sv.step_us_p50, sv.step_us_p99, sv.step_us_max);
  s += "  status:";
  for (const auto& [name, n] : sv.status) appendf(s, " %s %llu", name.c_str(), ull(n));
  s += "\n";
  if (!i.have_counters) {
    s += "rejections: not counted (no Counters record)\n";
  } else {
    appendf(s, "rejections: %llu neighbour samples refused", ull(i.rejected_total));
    const char* sep = ": ";
    for (std::size_t k = 0; k < comms::kRejectReasons; ++k) {
      const char* name = comms::to_string(static_cast<comms::Reject>(k));
      const std::uint64_t n = i.rejected.at(name);
      if (n == 0) continue;
      appendf(s, "%s%s %llu", sep, name, ull(n));
      sep = ", ";
    }
    appendf(s, "; %llu from trucks not our neighbours\n", ull(i.not_ours));
  }
  appendf(s, "log: %llu records dropped (full rings), %llu periods missing\n", ull(i.log_dropped), ull(i.missing_periods));
  return s;
}

}  // namespace convoy::logtool
