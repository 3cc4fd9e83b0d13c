#include "metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "convoy/config/controller_config.hpp"
#include "convoy/config/truck_config.hpp"
#include "convoy/world/geometry.hpp"
#include "convoy/world/world.hpp"
#include "stats.hpp"

namespace convoy::logtool {

namespace {

struct Pose {
  std::int64_t t = 0;  // CLOCK_REALTIME of the odometry sample [ns]
  double px = 0, py = 0, yaw = 0;
};

// One truck's poses on the common time line, read in increasing time.
class Track {
 public:
  explicit Track(std::vector<Pose> p) : p_(std::move(p)) {}
  [[nodiscard]] const std::vector<Pose>& poses() const { return p_; }
  // The pose at `t` between the two poses around it; false when they are more than
  // `max_gap` apart or `t` is outside the poses. Calls come in increasing `t`.
  bool at(std::int64_t t, std::int64_t max_gap, Pose& out) {
    while (j_ + 2 < p_.size() && p_[j_ + 1].t <= t) ++j_;
    const Pose& a = p_[j_];
    const Pose& b = p_[j_ + 1];
    if (t < a.t || t > b.t || b.t - a.t > max_gap) return false;
    const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
    out = {t, a.px + f * (b.px - a.px), a.py + f * (b.py - a.py), a.yaw + f * (b.yaw - a.yaw)};
    return true;
  }

 private:
  std::vector<Pose> p_;
  std::size_t j_ = 0;
};

std::optional<long long> run_int(const fieldlog::LogFile& f, const std::string& key) {
  return parse_int(fieldlog::run_value(f, key));
}

std::string real_s(std::int64_t ns) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f", static_cast<double>(ns) * 1e-9);
  return buf;
}

// A pose at its odometry sample's time: t_real_ns is read as the activation (mission time
// t) starts; the sample is t - odom_t older.
std::vector<Pose> poses_of(const fieldlog::LogFile& f) {
  std::vector<Pose> out;
  out.reserve(f.periods.size());
  for (const auto& p : f.periods) {
    if (!p.ego_have) continue;
    const std::int64_t t = p.t_real_ns - std::llround((p.t - p.odom_t) * 1e9);
    // The same sample again (odometry slower than control) or one out of order: the first stands.
    if (!out.empty() && t <= out.back().t) continue;
    out.push_back({t, p.odom_px, p.odom_py, p.odom_yaw});
  }
  return out;
}

const std::string* config_text(const fieldlog::LogFile& f, const std::string& name) {
  const auto it = f.config.find(name);
  return it == f.config.end() || it->second.empty() ? nullptr : &it->second;
}

world::Box footprint(const Pose& p, const Footprint& fp) {
  const world::Vec2 forward(std::cos(p.yaw), std::sin(p.yaw));
  return {world::Vec2(p.px, p.py) + 0.5 * fp.wheelbase_m * forward, p.yaw, 0.5 * fp.length_m, 0.5 * fp.width_m};
}

}  // namespace

std::vector<fieldlog::LogFile> join_segments(std::vector<fieldlog::LogFile> logs) {
  auto segment = [](const fieldlog::LogFile& f) { return parse_int(fieldlog::run_value(f, "segment", "0")).value_or(0); };
  std::stable_sort(logs.begin(), logs.end(), [&](const auto& a, const auto& b) { return segment(a) < segment(b); });
  std::vector<fieldlog::LogFile> out;
  std::map<std::pair<std::string, std::string>, std::size_t> at;  // (truck, start) -> index in out
  for (auto& f : logs) {
    const auto key = std::make_pair(fieldlog::run_value(f, "truck_index"), fieldlog::run_value(f, "started_utc_ns"));
    const auto it = key.second.empty() ? at.end() : at.find(key);
    if (it == at.end()) {
      at[key] = out.size();
      out.push_back(std::move(f));
      continue;
    }
    fieldlog::LogFile& j = out[it->second];
    j.path += " + " + f.path;
    j.read = f.read;  // the last file's ending is the run's
    auto append = [](auto& to, auto& from) { to.insert(to.end(), from.begin(), from.end()); };
    append(j.periods, f.periods);
    append(j.modes, f.modes);
    append(j.counters, f.counters);
    append(j.profiles, f.profiles);
  }
  return out;
}

Metrics metrics(const std::vector<fieldlog::LogFile>& logs, bool keep_series) {
  if (logs.size() < 2) {
    throw MetricsRefused("metrics: needs the logs of two trucks at least, one file per truck; got " +
                         std::to_string(logs.size()));
  }
  Metrics m;
  // Who is who: one convoy, each truck once, no truck missing between two.
  std::map<long long, const fieldlog::LogFile*> by_index;
  const fieldlog::LogFile& first = logs.front();
  m.convoy_id = fieldlog::run_value(first, "convoy_id");
  for (const auto& f : logs) {
    const auto index = run_int(f, "truck_index");
    if (!index || *index < 1) {
      throw MetricsRefused("metrics: " + f.path + " has no truck index in its run metadata (truck_index '" +
                           fieldlog::run_value(f, "truck_index") + "')");
    }
    const std::string convoy = fieldlog::run_value(f, "convoy_id");
    if (convoy.empty()) throw MetricsRefused("metrics: " + f.path + " has no convoy_id in its run metadata");
    if (convoy != m.convoy_id) {
      throw MetricsRefused("metrics: " + f.path + " is from convoy " + convoy + ", " + first.path + " from convoy " +
                           m.convoy_id + ": give the logs of one run");
    }
    const auto [it, fresh] = by_index.emplace(*index, &f);
    if (!fresh) {
      throw MetricsRefused("metrics: " + f.path + " and " + it->second->path + " both claim truck " +
                           std::to_string(*index));
    }
  }
  std::vector<const fieldlog::LogFile*> order;
  for (const auto& [index, f] : by_index) {
    if (!order.empty() && index != by_index.begin()->first + static_cast<long long>(order.size())) {
      throw MetricsRefused("metrics: no log of truck " + std::to_string(by_index.begin()->first + static_cast<long long>(order.size())) +
                           " between " + order.back()->path + " and " + f->path +
                           ": the metrics compare consecutive trucks");
    }
    order.push_back(f);
  }
  const fieldlog::LogFile& lead = *order.front();
  const int front_index = static_cast<int>(by_index.begin()->first);
  const int L = static_cast<int>(order.size());

  // Gains (the foremost truck's controller.yaml) and the footprint (its truck.yaml).
  const std::string* ctrl_text = config_text(lead, "controller.yaml");
  if (!ctrl_text) {
    throw std::runtime_error(lead.path + ": the log holds no controller.yaml (convoy.config metadata): d_desired "
                             "needs its k_min_gap and lambda1");
  }
  control::ControllerParams ctrl;
  try {
    ctrl = config::parse_controller_config(*ctrl_text, lead.path + ": controller.yaml");
  } catch (const std::exception& e) {
    throw std::runtime_error(lead.path + ": the logged controller.yaml does not load: " + e.what());
  }
  m.k_min_gap = ctrl.gains.k_min_gap;
  m.lambda1 = ctrl.gains.lambda1;
  m.gains_source = "controller.yaml of truck " + std::to_string(front_index) + " (" + lead.path + ")";
  for (const auto* f : order) {
    if (f == &lead) continue;
    const std::string* t = config_text(*f, "controller.yaml");
    if (!t) continue;
    try {
      const auto c = config::parse_controller_config(*t, f->path + ": controller.yaml");
      if (c.gains.k_min_gap != m.k_min_gap || c.gains.lambda1 != m.lambda1) {
        m.notes.push_back(f->path + " ran k_min_gap " + std::to_string(c.gains.k_min_gap) + ", lambda1 " +
                          std::to_string(c.gains.lambda1) + ": d_desired is the foremost truck's");
      }
    } catch (const std::exception&) {
      m.notes.push_back(f->path + ": its controller.yaml does not load: its gains are not compared");
    }
  }
  const world::TruckParams world_truck;  // the simulated world's footprint
  m.footprint = {world_truck.length, world_truck.width, ctrl.vehicle.wheelbase_m, ""};
  const std::string* truck_text = config_text(lead, "truck.yaml");
  std::string why;
  if (truck_text) {
    try {
      const auto cfg = config::parse_truck_config(*truck_text, lead.path + ": truck.yaml", ctrl_text);
      m.footprint.length_m = cfg.perception.truck_length_m;
      m.footprint.width_m = cfg.perception.truck_width_m;
      m.footprint.source = "perception.truck_length_m/width_m of truck " + std::to_string(front_index) +
                           "'s truck.yaml, vehicle.wheelbase_m of its controller.yaml";
    } catch (const std::exception& e) {
      why = std::string(": its truck.yaml does not load (") + e.what() + ")";
    }
  } else {
    why = ": the log holds no truck.yaml";
  }
  if (m.footprint.source.empty()) {
    m.footprint.source = "the simulated world's truck (hal/sim world.hpp TruckParams)" + why +
                         "; vehicle.wheelbase_m of the controller.yaml";
  }

  // Every truck's poses on the common time line.
  std::vector<Track> tracks;
  for (int k = 0; k < L; ++k) {
    const fieldlog::LogFile& f = *order[static_cast<std::size_t>(k)];
    std::vector<Pose> p = poses_of(f);
    if (p.size() < 2) throw std::runtime_error(f.path + ": fewer than two odometry poses in its periods: nothing to measure");
    MetricsTruck t;
    t.index = front_index + k;
    t.path = f.path;
    t.periods = f.periods.size();
    t.poses = p.size();
    t.first_ns = p.front().t;
    t.last_ns = p.back().t;
    m.trucks.push_back(t);
    tracks.emplace_back(std::move(p));
  }
  const auto latest_start = std::max_element(m.trucks.begin(), m.trucks.end(),
                                             [](const auto& a, const auto& b) { return a.first_ns < b.first_ns; });
  const auto earliest_end = std::min_element(m.trucks.begin(), m.trucks.end(),
                                             [](const auto& a, const auto& b) { return a.last_ns < b.last_ns; });
  m.start_ns = latest_start->first_ns;
  m.end_ns = earliest_end->last_ns;
  if (m.end_ns <= m.start_ns) {
    throw MetricsRefused("metrics: the time spans do not overlap: " + latest_start->path + " has poses from " +
                         real_s(latest_start->first_ns) + " s, " + earliest_end->path + " only up to " +
                         real_s(earliest_end->last_ns) + " s (CLOCK_REALTIME)");
  }
  for (const auto* f : order) {
    if (!f->read.complete) m.notes.push_back(f->path + ": " + f->read.problem + "; read up to there");
  }
  if (const auto size = run_int(lead, "convoy_size"); size && *size != L) {
    m.notes.push_back("the run had " + std::to_string(*size) + " trucks; these logs are of trucks " +
                      std::to_string(front_index) + " to " + std::to_string(front_index + L - 1));
  }
  if (front_index != 1) {
    m.notes.push_back("no log of truck 1: v_t is truck " + std::to_string(front_index) + "'s target speed");
  }

  // The grid: the control period of the foremost truck's run.
  std::int64_t dt_ns = run_int(lead, "control_period_ns").value_or(0);
  if (dt_ns <= 0) {
    std::vector<double> d;
    const auto& p = tracks.front().poses();
    for (std::size_t k = 1; k < p.size(); ++k) d.push_back(static_cast<double>(p[k].t - p[k - 1].t));
    dt_ns = std::max<std::int64_t>(1, std::llround(percentile(d, 0.5)));
    m.notes.push_back("no control_period_ns in the run metadata: the grid steps by the median pose spacing");
  }
  m.dt_s = static_cast<double>(dt_ns) * 1e-9;
  const auto max_gap = static_cast<std::int64_t>(kMaxBracketPeriods * static_cast<double>(dt_ns));

  // v_t: the foremost truck's target speed, held from each period's release.
  std::vector<std::pair<std::int64_t, double>> vt;
  for (const auto& p : lead.periods) vt.emplace_back(p.t_real_ns, p.target_speed);
  std::size_t vj = 0;

  m.pairs.resize(static_cast<std::size_t>(L - 1));
  for (int i = 1; i < L; ++i) {
    auto& pr = m.pairs[static_cast<std::size_t>(i - 1)];
    pr.lead = front_index + i - 1;
    pr.follow = front_index + i;
    pr.gap_min_m = std::numeric_limits<double>::infinity();
    pr.min_gap_m = std::numeric_limits<double>::infinity();
  }
  std::vector<double> gap_sum(static_cast<std::size_t>(L), 0.0), e2_sum(gap_sum), e1_sum(gap_sum);
  double em1_sum = 0, em2_sum = 0, vt_sum = 0, dd_sum = 0;
  std::uint64_t em1_n = 0, em2_n = 0;
  std::vector<Pose> at(static_cast<std::size_t>(L));
  for (std::int64_t t = m.start_ns; t <= m.end_ns; t += dt_ns) {
    bool all = true;
    for (int k = 0; k < L; ++k) all = tracks[static_cast<std::size_t>(k)].at(t, max_gap, at[static_cast<std::size_t>(k)]) && all;
    if (!all) {
      ++m.samples_skipped;
      continue;
    }
    ++m.samples;
    if (keep_series) {
      m.series_t.push_back(static_cast<double>(t - m.start_ns) * 1e-9);
      m.series_gap.resize(static_cast<std::size_t>(L - 1));
    }
    while (vj + 1 < vt.size() && vt[vj + 1].first <= t) ++vj;
    const double v_t = vt.empty() ? 0.0 : vt[vj].second;
    const double d_desired = m.k_min_gap + m.lambda1 * v_t;
    if (keep_series) m.series_desired.push_back(d_desired);
    vt_sum += v_t;
    dd_sum += d_desired;
    auto dist = [&](int a, int b) {
      const Pose& x = at[static_cast<std::size_t>(a)];
      const Pose& y = at[static_cast<std::size_t>(b)];
      return std::hypot(x.px - y.px, x.py - y.py);
    };
    // As measure() does, truck by truck from the second.
    for (int i = 1; i < L; ++i) {
      const auto u = static_cast<std::size_t>(i);
      MetricsPair& pr = m.pairs[u - 1];
      const double gap = dist(i - 1, i);
      if (keep_series) m.series_gap[u - 1].push_back(gap);
      const double e2 = std::abs(gap - d_desired);
      em2_sum += e2;
      ++em2_n;
      gap_sum[u] += gap;
      e2_sum[u] += e2;
      pr.gap_min_m = std::min(pr.gap_min_m, gap);
      pr.min_gap_m = std::min(pr.min_gap_m, world::distance(footprint(at[u - 1], m.footprint), footprint(at[u], m.footprint)));
      if (L >= 3) {
        const double e1 = (i < L - 1) ? std::abs(dist(i - 1, i + 1) / 2.0 - gap)
                                      : std::abs(dist(L - 3, L - 1) / 2.0 - dist(L - 2, L - 1));
        em1_sum += e1;
        ++em1_n;
        e1_sum[u] += e1;
      }
    }
  }
  if (m.samples == 0) {
    throw MetricsRefused("metrics: no instant in the common span where every truck has poses at most " +
                         std::to_string(kMaxBracketPeriods) + " control periods apart");
  }
  const auto n = static_cast<double>(m.samples);
  m.em2_mean = em2_sum / static_cast<double>(em2_n);
  if (em1_n) m.em1_mean = em1_sum / static_cast<double>(em1_n);
  m.target_speed_mean = vt_sum / n;
  m.desired_gap_mean = dd_sum / n;
  m.min_gap_m = std::numeric_limits<double>::infinity();
  for (int i = 1; i < L; ++i) {
    const auto u = static_cast<std::size_t>(i);
    MetricsPair& pr = m.pairs[u - 1];
    pr.gap_mean_m = gap_sum[u] / n;
    pr.em2_mean = e2_sum[u] / n;
    if (L >= 3) pr.em1_mean = e1_sum[u] / n;
    m.min_gap_m = std::min(m.min_gap_m, pr.min_gap_m);
  }
  if (m.samples_skipped) {
    m.notes.push_back(std::to_string(m.samples_skipped) + " grid points not measured: a truck's poses there are more than " +
                      std::to_string(static_cast<int>(kMaxBracketPeriods)) + " control periods apart");
  }
  return m;
}

nlohmann::ordered_json to_json(const Metrics& m) {
  using J = nlohmann::ordered_json;
  J j;
  j["source"] = "estimates: the odometry poses the trucks logged (a log has no ground truth)";
  j["convoy_id"] = int_or_null(m.convoy_id);
  J trucks = J::array(), files = J::array();
  for (const auto& t : m.trucks) {
    trucks.push_back(t.index);
    files.push_back({{"truck", t.index}, {"file", t.path}, {"periods", t.periods}, {"poses", t.poses},
                     {"first_real_ns", t.first_ns}, {"last_real_ns", t.last_ns}});
  }
  j["trucks"] = trucks;
  j["start_real_ns"] = m.start_ns;
  j["end_real_ns"] = m.end_ns;
  j["duration_s"] = static_cast<double>(m.end_ns - m.start_ns) * 1e-9;
  j["dt_s"] = m.dt_s;
  j["samples"] = m.samples;
  j["samples_skipped"] = m.samples_skipped;
  j["em1_mean"] = m.em1_mean ? J(*m.em1_mean) : J(nullptr);
  j["em2_mean"] = m.em2_mean;
  j["min_gap_m"] = m.min_gap_m;
  j["k_min_gap_m"] = m.k_min_gap;
  j["lambda1_s"] = m.lambda1;
  j["gains_source"] = m.gains_source;
  j["target_speed_mean"] = m.target_speed_mean;
  j["desired_gap_mean_m"] = m.desired_gap_mean;
  j["footprint"] = {{"length_m", m.footprint.length_m}, {"width_m", m.footprint.width_m},
                    {"wheelbase_m", m.footprint.wheelbase_m}, {"source", m.footprint.source}};
  J pairs = J::array();
  for (const auto& p : m.pairs) {
    pairs.push_back({{"lead", p.lead},
                     {"follow", p.follow},
                     {"gap_mean_m", p.gap_mean_m},
                     {"gap_min_m", p.gap_min_m},
                     {"min_gap_m", p.min_gap_m},
                     {"em2_mean", p.em2_mean},
                     {"em1_mean", p.em1_mean ? J(*p.em1_mean) : J(nullptr)}});
  }
  j["pairs"] = pairs;
  j["files"] = files;
  j["notes"] = m.notes;
  return j;
}

std::string to_text(const Metrics& m) {
  std::string s;
  appendf(s, "convoy %s, trucks %d to %d: %.3f s in common, %llu samples every %.3f s", m.convoy_id.c_str(),
          m.trucks.front().index, m.trucks.back().index, static_cast<double>(m.end_ns - m.start_ns) * 1e-9,
          static_cast<unsigned long long>(m.samples), m.dt_s);
  if (m.samples_skipped) appendf(s, " (%llu skipped)", static_cast<unsigned long long>(m.samples_skipped));
  s += "\n";
  s += "from estimates: the odometry poses the trucks logged, not ground truth\n";
  if (m.em1_mean) {
    appendf(s, "  em1_mean  %.4f m\n", *m.em1_mean);
  } else {
    s += "  em1_mean  - (needs three trucks)\n";
  }
  appendf(s, "  em2_mean  %.4f m   (d_desired = %.3f m + %.3f s * v_t; mean v_t %.3f m/s, mean d_desired %.3f m)\n",
          m.em2_mean, m.k_min_gap, m.lambda1, m.target_speed_mean, m.desired_gap_mean);
  appendf(s, "  min_gap_m %.4f m   (footprints %.3f x %.3f m, %.3f m ahead of the rear axle: %s)\n", m.min_gap_m,
          m.footprint.length_m, m.footprint.width_m, 0.5 * m.footprint.wheelbase_m, m.footprint.source.c_str());
  for (const auto& p : m.pairs) {
    appendf(s, "  trucks %d-%d: gap mean %.3f m, min %.3f m (rear axles); footprint gap min %.3f m; em2 %.4f m", p.lead,
            p.follow, p.gap_mean_m, p.gap_min_m, p.min_gap_m, p.em2_mean);
    if (p.em1_mean) appendf(s, "; em1 %.4f m", *p.em1_mean);
    s += "\n";
  }
  for (const auto& n : m.notes) appendf(s, "note: %s\n", n.c_str());
  return s;
}

}  // namespace convoy::logtool
