#include "convoy/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <yaml-cpp/yaml.h>

#include "convoy/config/yaml_reader.hpp"
#include "convoy/stack/path_problem.hpp"

namespace convoy::sim {
namespace {

using control::PathSpec;

// Scenario files go through the same strict reader as the parameter files (unknown,
// missing and duplicated keys, types and ranges, all with file:line and the key).
using config::yaml::MapView;
using config::yaml::Range;

constexpr double kBig = 1e5;  // coordinates [m]
constexpr Range kCoordinate{-kBig, kBig, "m"};

PathSpec parse_path(const MapView& r) {
  PathSpec p;
  const std::string type = r.text("type");
  if (type == "line") {
    r.allow_only({"type", "length", "heading", "origin"});
    p.kind = PathSpec::Kind::kLine;
    p.length = r.number("length", {1, 1e4, "m"});
  } else if (type == "sine") {
    r.allow_only({"type", "length", "heading", "origin", "amplitude", "wavelength"});
    p.kind = PathSpec::Kind::kSine;
    p.length = r.number("length", {1, 1e4, "m"});
    p.amplitude = r.number("amplitude", {0, 100, "m"});
    p.wavelength = r.number("wavelength", {1, 1e4, "m"});
  } else if (type == "figure_eight") {
    r.allow_only({"type", "radius", "loops", "origin"});
    p.kind = PathSpec::Kind::kFigureEight;
    p.radius = r.number("radius", {2, 500, "m"});
    p.loops = r.integer_or("loops", 4, 1, 50);
  } else if (type == "waypoints") {
    r.allow_only({"type", "points", "closed", "loops"});
    p.kind = PathSpec::Kind::kWaypoints;
    p.closed = r.boolean_or("closed", false);
    p.loops = r.integer_or("loops", 1, 1, 50);
    for (const auto& t : r.tuples("points", 2, kCoordinate, "a list of [x, y] points in metres")) {
      if (!p.waypoints.push({t[0], t[1]})) {
        r.fail(r.get("points"), "key '" + r.key("points") + "' has more than " +
                                    std::to_string(control::kMaxWaypoints) + " points");
      }
    }
    if (p.waypoints.size() < 2) r.fail(r.get("points"), "key '" + r.key("points") + "' needs at least 2 points");
  } else {
    r.fail(r.get("type"), "key '" + r.key("type") + "' = " + type + " is not a path type; allowed line, sine, figure_eight, waypoints");
  }
  if (p.kind != PathSpec::Kind::kWaypoints) {
    p.heading = r.number_or("heading", 0.0, {-10, 10, "rad"});
    if (r.has("origin")) {
      const YAML::Node n = r.get("origin");
      if (!n.IsSequence() || n.size() != 2) r.fail(n, "key '" + r.key("origin") + "' must be [x, y] in metres");
      p.origin = {r.doc().number(n[0], r.key("origin") + "[0]", kCoordinate),
                  r.doc().number(n[1], r.key("origin") + "[1]", kCoordinate)};
    }
  }
  // Whole or not at all: a path that does not fit would lose its beginning in silence.
  if (const std::string problem = stack::path_problem(control::check_path(p)); !problem.empty()) {
    r.fail(r.get(p.kind == PathSpec::Kind::kWaypoints ? "points" : "type"), "key 'path': the path " + problem);
  }
  return p;
}

world::Ground ground_kind(const MapView& r, const std::string& s, const YAML::Node& at) {
  using world::Ground;
  if (s == "puddle") return Ground::kPuddle;
  if (s == "carpet") return Ground::kCarpet;
  if (s == "stones") return Ground::kStones;
  if (s == "broken_floor") return Ground::kBrokenFloor;
  r.fail(at, "ground kind '" + s + "' is unknown; allowed puddle, carpet, stones, broken_floor");
}

// A speed profile: [[t, v], ...], times increasing, speeds within [0, 10] m/s; or a
// sinusoid {mean, amplitude, frequency_hz, from_s, to_s}: `mean` until from_s, then
// mean + amplitude sin(2 pi f (t - from_s)) until to_s (default: for ever), `mean` after.
// The sinusoid is kept as points kSineStepS apart (linear in between: within 5e-4 m/s of
// the sine at 0.5 Hz and 1 m/s).
constexpr double kSineStepS = 0.02;
std::vector<std::pair<double, double>> read_profile(const MapView& r, const char* name, double duration_s) {
  std::vector<std::pair<double, double>> out;
  if (r.has(name) && r.get(name).IsMap()) {
    const MapView m = r.map(name);
    m.allow_only({"mean", "amplitude", "frequency_hz", "from_s", "to_s"});
    const double mean = m.number("mean", {0, 10, "m/s"});
    const double amp = m.number("amplitude", {0, 10, "m/s"});
    const double f = m.number("frequency_hz", {0.001, 2, "Hz"});  // kMaxExcitationHz: what the string gains look for
    const double from = m.number_or("from_s", 0.0, {0, 3600, "s"});
    const double to = std::min(duration_s, m.number_or("to_s", duration_s, {0, 3600, "s"}));
    if (mean - amp < 0.0 || mean + amp > 10.0) {
      m.fail(m.get("amplitude"), "key '" + m.key("amplitude") + "': mean +- amplitude must stay within [0, 10] m/s");
    }
    if (to <= from) {
      r.fail(r.get(name), "key '" + r.key(name) + "': from_s must come before to_s and the run's end (duration_s)");
    }
    const auto steps = static_cast<long>(std::ceil((to - from) / kSineStepS));
    out.reserve(static_cast<std::size_t>(steps) + 2);
    for (long k = 0; k <= steps; ++k) {
      const double t = std::min(to, from + static_cast<double>(k) * kSineStepS);
      out.emplace_back(t, mean + amp * std::sin(2.0 * std::numbers::pi * f * (t - from)));
      if (t >= to) break;
    }
    out.emplace_back(to + kSineStepS, mean);
    return out;
  }
  for (const auto& pt : r.tuples(name, 2, {0, 3600}, "a list of [t_s, v_mps] points")) {
    if (pt[1] > 10.0) r.fail(r.get(name), "key '" + r.key(name) + "': speeds are allowed [0, 10] m/s");
    if (!out.empty() && pt[0] <= out.back().first) r.fail(r.get(name), "key '" + r.key(name) + "': times must increase");
    out.emplace_back(pt[0], pt[1]);
  }
  return out;
}

// link.outages: each element [t0, t1] (every truck) or {truck, from_s, to_s} (one truck's radio).
void read_outages(const MapView& l, double duration_s, int trucks, std::vector<world::Outage>& out) {
  const config::yaml::Document& doc = l.doc();
  const YAML::Node list = l.get("outages");
  const std::string key = l.key("outages");
  if (!list.IsSequence()) l.fail(list, "key '" + key + "' must be a list of [from_s, to_s] or {truck, from_s, to_s}");
  const Range time{0, 3600, "s"};
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node e = list[i];
    const std::string ek = config::yaml::element_key(key, i);
    world::Outage o;
    if (e.IsSequence()) {
      if (e.size() != 2) l.fail(e, "key '" + ek + "' must be [from_s, to_s] in seconds");
      o.from_s = doc.number(e[0], ek + "[0]", time);
      o.to_s = doc.number(e[1], ek + "[1]", time);
    } else {
      const MapView m(doc, e, ek);
      m.allow_only({"truck", "from_s", "to_s"});
      o.truck = m.integer("truck", 1, trucks);
      o.from_s = m.number("from_s", time);
      o.to_s = m.number("to_s", time);
    }
    if (o.to_s <= o.from_s) l.fail(e, "key '" + ek + "' needs to_s > from_s");
    if (o.from_s >= duration_s) l.fail(e, "key '" + ek + "' starts at or after duration_s");
    out.push_back(o);
  }
}

// faults: [{kind: stall|odometry_jump|solver_divergence|brake, truck, at_s, ...}].
void read_faults(const MapView& r, const Scenario& s, std::vector<Fault>& out) {
  const config::yaml::Document& doc = r.doc();
  const YAML::Node list = r.get("faults");
  if (!list.IsSequence()) r.fail(list, "key 'faults' must be a list of {kind, truck, at_s, ...}");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const MapView f(doc, list[i], config::yaml::element_key("faults", i));
    const std::string kind = f.text("kind");
    Fault x;
    if (kind == "stall") {
      f.allow_only({"kind", "truck", "at_s", "for_s"});
      x.kind = Fault::Kind::kStall;
    } else if (kind == "odometry_jump") {
      f.allow_only({"kind", "truck", "at_s", "dx", "dy"});
      x.kind = Fault::Kind::kOdometryJump;
      x.dx = f.number_or("dx", 0.0, {-100, 100, "m"});
      x.dy = f.number_or("dy", 0.0, {-100, 100, "m"});
    } else if (kind == "solver_divergence") {
      f.allow_only({"kind", "truck", "at_s", "for_s"});
      x.kind = Fault::Kind::kSolverDivergence;
    } else if (kind == "brake") {
      f.allow_only({"kind", "truck", "at_s", "for_s"});
      x.kind = Fault::Kind::kBrake;
    } else {
      f.fail(f.get("kind"), "key '" + f.key("kind") + "' = " + kind +
                                " is not a fault kind; allowed stall, odometry_jump, solver_divergence, brake");
    }
    x.truck = f.integer("truck", 1, s.trucks);
    x.at_s = f.number("at_s", {0, s.duration_s, "s"});
    if (x.kind != Fault::Kind::kOdometryJump) x.for_s = f.number("for_s", {0.02, 3600, "s"});
    out.push_back(x);
  }
}

// A check's `trucks`: a non-empty list of truck numbers of this scenario.
std::vector<int> read_trucks(const MapView& st, const Scenario& s) {
  const YAML::Node t = st.get("trucks");
  if (!t.IsSequence() || t.size() == 0) st.fail(t, "key '" + st.key("trucks") + "' must be a list of truck numbers");
  std::vector<int> trucks;
  for (std::size_t j = 0; j < t.size(); ++j) {
    trucks.push_back(static_cast<int>(st.doc().number(t[j], config::yaml::element_key(st.key("trucks"), j),
                                                      {1, static_cast<double>(s.trucks), "", true})));
  }
  return trucks;
}

// check: what `convoy-sim faults` requires of the run.
Check read_check(const MapView& c, const Scenario& s) {
  c.allow_only({"min_gap_m", "max_offset_m", "stops", "drives", "rejoined"});
  Check k;
  k.min_gap_m = c.number("min_gap_m", {0, 100, "m"});
  k.max_offset_m = c.number_or("max_offset_m", -1.0, {0, 100, "m"});
  if (c.has("stops")) {
    const YAML::Node list = c.get("stops");
    if (!list.IsSequence()) c.fail(list, "key 'check.stops' must be a list of {trucks, from_s, by_s, decel?, allowance_m}");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const MapView st(c.doc(), list[i], config::yaml::element_key("check.stops", i));
      st.allow_only({"trucks", "from_s", "by_s", "decel", "allowance_m"});
      StopCheck sc;
      sc.trucks = read_trucks(st, s);
      sc.from_s = st.number("from_s", {0, s.duration_s, "s"});
      sc.by_s = st.number("by_s", {0, s.duration_s, "s"});
      if (sc.by_s <= sc.from_s) st.fail(st.get("by_s"), "key '" + st.key("by_s") + "' must be later than from_s");
      sc.decel = st.number_or("decel", 0.0, {0.1, 20, "m/s^2"});
      sc.allowance_m = st.number("allowance_m", {0, 1000, "m"});
      k.stops.push_back(sc);
    }
  }
  if (c.has("drives")) {
    const YAML::Node list = c.get("drives");
    if (!list.IsSequence()) c.fail(list, "key 'check.drives' must be a list of {trucks, from_s, to_s, min_distance_m}");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const MapView st(c.doc(), list[i], config::yaml::element_key("check.drives", i));
      st.allow_only({"trucks", "from_s", "to_s", "min_distance_m"});
      DriveCheck dc;
      dc.trucks = read_trucks(st, s);
      dc.from_s = st.number("from_s", {0, s.duration_s, "s"});
      dc.to_s = st.number("to_s", {0, s.duration_s, "s"});
      if (dc.to_s <= dc.from_s) st.fail(st.get("to_s"), "key '" + st.key("to_s") + "' must be later than from_s");
      dc.min_distance_m = st.number("min_distance_m", {0, 10000, "m"});
      k.drives.push_back(dc);
    }
  }
  k.rejoined = c.boolean_or("rejoined", false);
  return k;
}

Scenario read_scenario(const config::yaml::Document& doc) {
  if (!doc.root().IsMap()) doc.fail("a scenario must be a map (see app/sim/README.md, 'Scenario files')");
  const MapView r(doc, doc.root(), "");
  r.allow_only({"name", "description", "duration_s", "trucks", "target_speed", "path", "path_known_to_followers",
                "start", "leader_hold_s", "speed_caps", "obstacles", "ground", "link", "speed_profile",
                "leader_speed_profile", "faults", "check", "lidar"});
  Scenario s;
  s.file = doc.source();
  s.name = r.text("name");
  s.description = r.text_or("description", "");
  s.duration_s = r.number("duration_s", {1, 3600, "s"});
  s.trucks = r.integer("trucks", 1, 100);
  s.target_speed = r.number("target_speed", {0, 10, "m/s"});
  s.path = parse_path(r.map("path"));
  s.speed_profile = read_profile(r, "speed_profile", s.duration_s);
  s.leader_speed_profile = read_profile(r, "leader_speed_profile", s.duration_s);
  if (!s.speed_profile.empty() && !s.leader_speed_profile.empty()) {
    r.fail(r.get("leader_speed_profile"),
           "keys 'speed_profile' and 'leader_speed_profile' both given; both set the first truck's target speed, give one");
  }
  s.path_known_to_followers = r.boolean_or("path_known_to_followers", true);
  s.lidar = r.boolean_or("lidar", false);
  s.leader_hold_s = r.number_or("leader_hold_s", 0.0, {0, 3600, "s"});
  if (r.has("start")) {
    const MapView st = r.map("start");
    st.allow_only({"gap", "scatter", "s"});
    s.start_gap = st.number_or("gap", s.start_gap, {0.8, 100, "m"});
    s.start_scatter = st.number_or("scatter", 0.0, {0, 10, "m"});
    s.start_s = st.number_or("s", 0.0, {0, 1e4, "m"});
  }
  if (r.has("speed_caps")) {
    const YAML::Node caps = r.get("speed_caps");
    if (!caps.IsSequence()) r.fail(caps, "key 'speed_caps' must be a list of {truck, max_speed}");
    for (std::size_t i = 0; i < caps.size(); ++i) {
      const MapView c(doc, caps[i], config::yaml::element_key("speed_caps", i));
      c.allow_only({"truck", "max_speed"});
      s.speed_caps.push_back({c.integer("truck", 1, s.trucks), c.number("max_speed", {0, 10, "m/s"})});
    }
  }
  if (r.has("obstacles")) {
    const MapView o = r.map("obstacles");
    o.allow_only({"walls", "columns", "boxes"});
    for (const auto& w : o.tuples("walls", 4, kCoordinate, "a list of [x1, y1, x2, y2] segments in metres")) s.walls.push_back({{w[0], w[1]}, {w[2], w[3]}});
    for (const auto& c : o.tuples("columns", 3, kCoordinate, "a list of [x, y, radius] in metres")) {
      if (c[2] <= 0) o.fail(o.get("columns"), "key 'obstacles.columns': radius must be positive");
      s.columns.push_back({{c[0], c[1]}, c[2]});
    }
    // Boxes (debris, crates): their four sides become walls, for the ray caster and the
    // collision check alike.
    for (const auto& b : o.tuples("boxes", 5, kCoordinate, "a list of [x, y, length, width, yaw_deg] in metres and degrees")) {
      if (!(b[2] > 0) || !(b[3] > 0)) o.fail(o.get("boxes"), "key 'obstacles.boxes': length and width must be positive");
      const double yaw = b[4] * std::numbers::pi / 180.0;
      const double c = std::cos(yaw), sn = std::sin(yaw);
      const double hl = 0.5 * b[2], hw = 0.5 * b[3];
      world::Vec2 corner[4];
      const double sx[4] = {hl, -hl, -hl, hl}, sy[4] = {hw, hw, -hw, -hw};
      for (int k = 0; k < 4; ++k) corner[k] = {b[0] + c * sx[k] - sn * sy[k], b[1] + sn * sx[k] + c * sy[k]};
      for (int k = 0; k < 4; ++k) s.walls.push_back({corner[k], corner[(k + 1) % 4]});
    }
  }
  if (r.has("ground")) {
    const YAML::Node g = r.get("ground");
    if (!g.IsSequence()) r.fail(g, "key 'ground' must be a list of {kind, rect}");
    for (std::size_t i = 0; i < g.size(); ++i) {
      const MapView z(doc, g[i], config::yaml::element_key("ground", i));
      z.allow_only({"kind", "rect"});
      const YAML::Node rect = z.get("rect");
      if (!rect.IsSequence() || rect.size() != 4) z.fail(rect, "key '" + z.key("rect") + "' must be [x_min, y_min, x_max, y_max] in metres");
      double v[4];
      for (std::size_t j = 0; j < 4; ++j) v[j] = doc.number(rect[j], config::yaml::element_key(z.key("rect"), j), kCoordinate);
      if (v[2] <= v[0] || v[3] <= v[1]) z.fail(rect, "key '" + z.key("rect") + "' needs x_max > x_min and y_max > y_min");
      s.ground.push_back({ground_kind(z, z.text("kind"), z.get("kind")), {v[0], v[1]}, {v[2], v[3]}});
    }
  }
  if (r.has("link")) {
    const MapView l = r.map("link");
    l.allow_only({"rate_hz", "latency_s", "drop", "burst", "outages", "timeout_s"});
    s.link.rate_hz = l.number_or("rate_hz", s.link.rate_hz, {1, 1000, "Hz"});
    s.link.latency_s = l.number_or("latency_s", s.link.latency_s, {0, 2, "s"});
    s.link.drop = l.number_or("drop", s.link.drop, {0, 1, ""});
    if (l.has("burst")) {
      const MapView b = l.map("burst");
      b.allow_only({"p_good_bad", "p_bad_good", "drop_bad"});
      s.link.burst.enabled = true;
      s.link.burst.p_good_bad = b.number("p_good_bad", {0, 1, ""});
      s.link.burst.p_bad_good = b.number("p_bad_good", {1e-6, 1, ""});
      s.link.burst.drop_bad = b.number("drop_bad", {0, 1, ""});
    }
    if (l.has("outages")) read_outages(l, s.duration_s, s.trucks, s.link.outages);
    // The truck file's own range for runtime.neighbour_timeout_s.
    if (l.has("timeout_s")) s.neighbour_timeout_s = l.number("timeout_s", {0.05, 5, "s"});
  }
  if (r.has("faults")) read_faults(r, s, s.faults);
  if (r.has("check")) s.check = read_check(r.map("check"), s);
  return s;
}

}  // namespace

// The reader reports in ConfigError; callers of the scenario API tell a bad scenario from
// a bad parameter file by type (convoy-sim, convoyd), so it becomes a ScenarioError here
// with the same message.
Scenario parse_scenario(const std::string& text, const std::string& source) {
  try {
    return read_scenario(config::yaml::Document::parse(text, source));
  } catch (const config::ConfigError& e) {
    throw ScenarioError(e.what());
  }
}

const char* to_string(Fault::Kind k) {
  switch (k) {
    case Fault::Kind::kStall: return "stall";
    case Fault::Kind::kOdometryJump: return "odometry_jump";
    case Fault::Kind::kSolverDivergence: return "solver_divergence";
    case Fault::Kind::kBrake: return "brake";
  }
  return "unknown";
}

double target_speed_at(const Scenario& s, double t) {
  const auto& p = s.leader_speed_profile.empty() ? s.speed_profile : s.leader_speed_profile;
  if (p.empty()) return s.target_speed;
  if (t <= p.front().first) return p.front().second;
  // The first point at or after t (a sinusoid is thousands of points).
  const auto it = std::lower_bound(p.begin(), p.end(), t, [](const auto& pt, double x) { return pt.first < x; });
  if (it == p.end()) return p.back().second;
  const auto& [t1, v1] = *it;
  const auto& [t0, v0] = *(it - 1);
  return v0 + (t - t0) / (t1 - t0) * (v1 - v0);
}

Scenario load_scenario(const std::string& file) {
  std::string text;
  try {
    text = config::yaml::read_file(file, "scenario file");
  } catch (const config::ConfigError& e) {
    throw ScenarioError(e.what());
  }
  return parse_scenario(text, file);
}

}  // namespace convoy::sim
