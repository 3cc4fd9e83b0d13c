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

Scenario read_scenario(const config::yaml::Document& doc) {
  if (!doc.root().IsMap()) doc.fail("a scenario must be a map (see app/sim/README.md, 'Scenario files')");
  const MapView r(doc, doc.root(), "");
  r.allow_only({"name", "description", "duration_s", "trucks", "target_speed", "path", "path_known_to_followers",
                "start", "leader_hold_s", "speed_caps", "obstacles", "ground", "link", "speed_profile"});
  Scenario s;
  s.file = doc.source();
  s.name = r.text("name");
  s.description = r.text_or("description", "");
  s.duration_s = r.number("duration_s", {1, 3600, "s"});
  s.trucks = r.integer("trucks", 1, 100);
  s.target_speed = r.number("target_speed", {0, 10, "m/s"});
  s.path = parse_path(r.map("path"));
  for (const auto& pt : r.tuples("speed_profile", 2, {0, 3600}, "a list of [t_s, v_mps] points")) {
    if (pt[1] > 10.0) r.fail(r.get("speed_profile"), "key 'speed_profile': speeds are allowed [0, 10] m/s");
    if (!s.speed_profile.empty() && pt[0] <= s.speed_profile.back().first) {
      r.fail(r.get("speed_profile"), "key 'speed_profile': times must increase");
    }
    s.speed_profile.emplace_back(pt[0], pt[1]);
  }
  s.path_known_to_followers = r.boolean_or("path_known_to_followers", true);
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
    o.allow_only({"walls", "columns"});
    for (const auto& w : o.tuples("walls", 4, kCoordinate, "a list of [x1, y1, x2, y2] segments in metres")) s.walls.push_back({{w[0], w[1]}, {w[2], w[3]}});
    for (const auto& c : o.tuples("columns", 3, kCoordinate, "a list of [x, y, radius] in metres")) {
      if (c[2] <= 0) o.fail(o.get("columns"), "key 'obstacles.columns': radius must be positive");
      s.columns.push_back({{c[0], c[1]}, c[2]});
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
    l.allow_only({"rate_hz", "latency_s", "drop"});
    s.link.rate_hz = l.number_or("rate_hz", s.link.rate_hz, {1, 1000, "Hz"});
    s.link.latency_s = l.number_or("latency_s", s.link.latency_s, {0, 2, "s"});
    s.link.drop = l.number_or("drop", s.link.drop, {0, 0.9, ""});
  }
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

double target_speed_at(const Scenario& s, double t) {
  const auto& p = s.speed_profile;
  if (p.empty()) return s.target_speed;
  if (t <= p.front().first) return p.front().second;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (t <= p[i].first) {
      const double a = (t - p[i - 1].first) / (p[i].first - p[i - 1].first);
      return p[i - 1].second + a * (p[i].second - p[i - 1].second);
    }
  }
  return p.back().second;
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
