// convoy-log info, metrics and export as processes: on logs written here with the field
// log's own writer (trucks on a straight line at known gaps, so the metrics have known
// answers) and on one real convoyd log (mock HAL, no comms, 3 s).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/config/controller_config.hpp"
#include "convoy/fieldlog/field_log.hpp"
#include "convoy/fieldlog/log_file.hpp"
#include "run_program.hpp"

namespace {

using namespace convoy::fieldlog;
namespace fs = std::filesystem;
using convoy::test::run_program;

const std::string kLog = CONVOY_LOG_PATH;
const std::string kConfigDir = CONVOY_CONFIG_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A directory of this test's own, removed at its end unless the test failed (then kept to look at).
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / ("convoy-log-test-" + std::to_string(::getpid()) + "-" + name)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    if (!::testing::Test::HasFailure()) fs::remove_all(dir);
  }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// --- synthetic trucks ---------------------------------------------------------------------

constexpr std::int64_t kEpoch = 1'700'000'000'000'000'000;  // CLOCK_REALTIME of world time 0 [ns]
constexpr std::int64_t kPeriodNs = 20'000'000;
constexpr double kSpeed = 4.0;  // every truck drives along +x at this speed

struct Truck {
  int index = 1;
  std::string convoy_id = "7";
  double behind_m = 0.0;        // rear axle behind truck 1's
  double from_s = 0.0, to_s = 10.0;  // world time of its first and last period
  double release_offset_s = 0.0;     // its periods' phase against truck 1's
  double exec_s = 0.0;               // release to record (exec_ns)
  double odom_age_s = 0.0;           // the odometry sample is this much older than the release
  double target_speed = kSpeed;      // the v_t it logs
};

Truck truck(int index, const std::string& convoy_id, double behind_m, double from_s, double to_s) {
  Truck t;
  t.index = index;
  t.convoy_id = convoy_id;
  t.behind_m = behind_m;
  t.from_s = from_s;
  t.to_s = to_s;
  return t;
}

// Writes truck `k`'s log: a period every 20 ms from from_s, its pose the world's at its
// odometry sample's time, t_real_ns read at the release.
fs::path write_truck(const fs::path& dir, const Truck& k, int convoy_size) {
  const fs::path file = dir / ("truck" + std::to_string(k.index) + "-" + k.convoy_id + ".mcap");
  FieldLogOptions o;
  o.path = file.string();
  o.run = {{"version", "test"},
           {"truck_index", std::to_string(k.index)},
           {"convoy_size", std::to_string(convoy_size)},
           {"convoy_id", k.convoy_id},
           {"control_period_ns", std::to_string(kPeriodNs)}};
  o.config = {{"truck.yaml", slurp(kConfigDir + "/truck.yaml")},
              {"controller.yaml", slurp(kConfigDir + "/controller.yaml")}};
  FieldLogWriter w;
  EXPECT_TRUE(w.open(o, 0)) << w.error();
  const double start = k.from_s + k.release_offset_s;  // world time of the first release = mission time 0
  std::uint64_t n = 0;
  for (double release = start; release <= k.to_s + 1e-9; release = start + 0.02 * static_cast<double>(++n)) {
    Period p;
    p.t = release - start;
    p.period = n;
    p.t_real_ns = kEpoch + std::llround(release * 1e9);
    p.exec_ns = std::llround(k.exec_s * 1e9);
    p.ego_have = true;
    p.odom_t = p.t - k.odom_age_s;
    const double sample = release - k.odom_age_s;
    p.odom_px = kSpeed * sample - k.behind_m;
    p.odom_py = 0.0;
    p.odom_v = kSpeed;
    p.target_speed = k.target_speed;
    w.write(p, static_cast<std::uint64_t>(p.t_real_ns));
  }
  EXPECT_TRUE(w.close()) << w.error();
  return file;
}

convoy::control::ControllerParams shipped_controller() {
  return convoy::config::parse_controller_config(slurp(kConfigDir + "/controller.yaml"), "controller.yaml");
}

nlohmann::json run_json(const std::string& args) {
  const auto r = run_program(kLog, args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what() << "\n" << r.out << r.err;
    return {};
  }
}

TEST(ConvoyLogMetrics, ThreeTrucksAtKnownGapsGiveTheSimulatorsMetrics) {
  const Scratch scratch("metrics3");
  const fs::path& d = scratch.dir;
  // Truck 2 3.0 m behind truck 1, truck 3 3.5 m behind truck 2. Their periods are out of
  // phase with truck 1's, read late (exec) and drive on older odometry: the poses line
  // up only when each is placed at its sample's CLOCK_REALTIME. The followers log a v_t
  // of their own: d_desired must take the leader's.
  Truck t1 = truck(1, "7", 0.0, 0.0, 10.0);
  t1.exec_s = 0.004;
  t1.odom_age_s = 0.010;
  Truck t2 = truck(2, "7", 3.0, 1.0, 9.0);
  t2.release_offset_s = 0.007;
  t2.exec_s = 0.002;
  t2.odom_age_s = 0.003;
  t2.target_speed = 1.0;
  Truck t3 = truck(3, "7", 6.5, 0.5, 10.0);
  t3.release_offset_s = 0.013;
  t3.exec_s = 0.009;
  t3.odom_age_s = 0.017;
  t3.target_speed = 1.0;
  const auto f1 = write_truck(d, t1, 3), f2 = write_truck(d, t2, 3), f3 = write_truck(d, t3, 3);
  const auto j = run_json("metrics --json " + f3.string() + " " + f1.string() + " " + f2.string());  // any order
  ASSERT_TRUE(j.is_object());

  const auto c = shipped_controller();
  const double d_desired = c.gains.k_min_gap + c.gains.lambda1 * kSpeed;
  EXPECT_NEAR(j["em2_mean"].get<double>(), (std::abs(3.0 - d_desired) + std::abs(3.5 - d_desired)) / 2.0, 1e-6);
  // measure(): truck 2 |dist(1, 3) / 2 - gap 1-2| = |3.25 - 3.0|, truck 3 |dist(1, 3) / 2 - gap 2-3| = |3.25 - 3.5|.
  EXPECT_NEAR(j["em1_mean"].get<double>(), 0.25, 1e-6);
  // Rectangles 0.57 m long (truck.yaml) on one line: the gap less one length.
  EXPECT_NEAR(j["min_gap_m"].get<double>(), 3.0 - 0.57, 1e-6);
  EXPECT_EQ(j["footprint"]["length_m"].get<double>(), 0.57);
  EXPECT_EQ(j["trucks"], nlohmann::json::array({1, 2, 3}));
  ASSERT_EQ(j["pairs"].size(), 2u);
  EXPECT_NEAR(j["pairs"][0]["gap_mean_m"].get<double>(), 3.0, 1e-6);
  EXPECT_NEAR(j["pairs"][1]["gap_mean_m"].get<double>(), 3.5, 1e-6);
  EXPECT_NEAR(j["pairs"][1]["min_gap_m"].get<double>(), 3.5 - 0.57, 1e-6);
  EXPECT_NEAR(j["desired_gap_mean_m"].get<double>(), d_desired, 1e-9);
  // The span all three have poses for: truck 2's first to its last (world 1.0 + ... to 9.0 s).
  EXPECT_NEAR(j["duration_s"].get<double>(), 8.0, 0.05);
  EXPECT_NEAR(j["samples"].get<double>(), j["duration_s"].get<double>() / 0.02 + 1, 1.0);
  EXPECT_EQ(j["samples_skipped"].get<int>(), 0);
  EXPECT_NE(j["source"].get<std::string>().find("estimates"), std::string::npos);

  // The text says the same, and where the numbers come from.
  const auto r = run_program(kLog, "metrics " + f1.string() + " " + f2.string() + " " + f3.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("from estimates"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("em1_mean  0.2500 m"), std::string::npos) << r.out;
}

TEST(ConvoyLogMetrics, TwoTrucksHaveNoEm1) {
  const Scratch scratch("metrics2");
  const fs::path& d = scratch.dir;
  const auto f1 = write_truck(d, truck(1, "7", 0.0, 0.0, 5.0), 2);
  Truck t2 = truck(2, "7", 4.2, 0.0, 5.0);
  t2.release_offset_s = 0.011;
  const auto f2 = write_truck(d, t2, 2);
  const auto j = run_json("metrics --json " + f1.string() + " " + f2.string());
  ASSERT_TRUE(j.is_object());
  const auto c = shipped_controller();
  EXPECT_TRUE(j["em1_mean"].is_null());
  EXPECT_NEAR(j["em2_mean"].get<double>(), std::abs(4.2 - (c.gains.k_min_gap + c.gains.lambda1 * kSpeed)), 1e-6);
  EXPECT_NEAR(j["min_gap_m"].get<double>(), 4.2 - 0.57, 1e-6);
}

// plot: the five pictures of a run, drawn with the simulator's plotting module: ticks and
// units on the axes, a legend per truck, rounded numbers in titles, the gaps at their
// known values, and no NaN anywhere.
TEST(ConvoyLogPlot, DrawsPathsGapsSpeedsModesAndSolveTimes) {
  const Scratch scratch("plot");
  const fs::path& d = scratch.dir;
  const auto f1 = write_truck(d, truck(1, "7", 0.0, 0.0, 6.0), 2);
  const auto f2 = write_truck(d, truck(2, "7", 3.0, 0.0, 6.0), 2);
  const auto r = run_program(kLog, "plot " + f1.string() + " " + f2.string() + " --out " + (d / "pics").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"map.svg", "gaps.svg", "speeds.svg", "modes.svg", "solve.svg"}) {
    const std::string svg = slurp((d / "pics" / name).string());
    ASSERT_FALSE(svg.empty()) << name;
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << name;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << name;
    EXPECT_EQ(svg.find("nan"), std::string::npos) << name;
    if (std::string(name) != "map.svg") {
      EXPECT_NE(svg.find("t [s]"), std::string::npos) << name;
    }
    EXPECT_NE(svg.find("truck 1"), std::string::npos) << name;
  }
  const std::string gaps = slurp((d / "pics" / "gaps.svg").string());
  EXPECT_NE(gaps.find("gap [m]"), std::string::npos);
  EXPECT_NE(gaps.find("smallest footprint gap 2.43 m"), std::string::npos) << "3.0 m less the 0.57 m truck";
  EXPECT_NE(gaps.find("d_desired"), std::string::npos);
  EXPECT_NE(slurp((d / "pics" / "map.svg").string()).find("x [m]"), std::string::npos);
  EXPECT_NE(slurp((d / "pics" / "modes.svg").string()).find("CONVOY"), std::string::npos);
  EXPECT_NE(slurp((d / "pics" / "solve.svg").string()).find("truck step [us]"), std::string::npos);

  // One truck: everything but the gaps.
  const auto one = run_program(kLog, "plot " + f1.string() + " --out " + (d / "one").string());
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_TRUE(fs::exists(d / "one" / "speeds.svg"));
  EXPECT_FALSE(fs::exists(d / "one" / "gaps.svg"));
}

TEST(ConvoyLogMetrics, LogsThatDoNotBelongTogetherAreRefusedNamingTheFile) {
  const Scratch scratch("refuse");
  const fs::path& d = scratch.dir;
  const auto f1 = write_truck(d, truck(1, "7", 0.0, 0.0, 3.0), 2);
  const auto f2 = write_truck(d, truck(2, "7", 3.0, 0.0, 3.0), 2);
  const auto other = write_truck(d, truck(2, "8", 3.0, 0.0, 3.0), 2);
  auto r = run_program(kLog, "metrics " + f1.string() + " " + other.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(other.string() + " is from convoy 8"), std::string::npos) << r.err;

  const fs::path twin = d / "twin.mcap";
  fs::copy_file(f2, twin);
  r = run_program(kLog, "metrics " + f1.string() + " " + f2.string() + " " + twin.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(twin.string() + " and " + f2.string() + " both claim truck 2"), std::string::npos) << r.err;

  const auto later = write_truck(d, truck(2, "9", 3.0, 4.0, 6.0), 2);
  const auto early = write_truck(d, truck(1, "9", 0.0, 0.0, 3.0), 2);
  r = run_program(kLog, "metrics " + early.string() + " " + later.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("do not overlap: " + later.string()), std::string::npos) << r.err;

  const auto third = write_truck(d, truck(3, "7", 6.0, 0.0, 3.0), 3);
  r = run_program(kLog, "metrics " + f1.string() + " " + third.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no log of truck 2"), std::string::npos) << r.err;

  r = run_program(kLog, "metrics " + f1.string());
  EXPECT_EQ(r.exit_code, 2);
}

// --- info on a log with known contents --------------------------------------------------

TEST(ConvoyLogInfo, ReportsModesCountersDeadlinesSolverAndACut) {
  const Scratch scratch("info");
  const fs::path& d = scratch.dir;
  FieldLogOptions o;
  o.path = (d / "t.mcap").string();
  o.run = {{"version", "9.9 (test)"}, {"truck_index", "2"}, {"convoy_id", "5"}, {"convoy_size", "3"}};
  FieldLogWriter w;
  ASSERT_TRUE(w.open(o, 0)) << w.error();
  for (int k = 0; k < 100; ++k) {
    Period p;
    p.t = 0.02 * k;
    p.period = static_cast<std::uint64_t>(k < 50 ? k : k + 2);  // two periods dropped
    p.iterations = k % 4;                                    // mean 1.5, max 3
    p.solve_status = k < 90 ? 0 : 1;
    p.step_ns = (k + 1) * 1000;                              // 1 .. 100 us
    p.hal_faults = k >= 70 ? 2u : 0u;                        // the link, from t = 1.4 s
    p.mode = 2;
    w.write(p, 1);
  }
  w.write(ModeChange{0.5, 0, 0, 1, 1, "INIT", "WAIT_NEIGHBOURS", "ego_up"}, 2);
  w.write(ModeChange{1.0, 0, 1, 2, 2, "WAIT_NEIGHBOURS", "CONVOY", "neighbours_up"}, 3);
  Counters c;
  c.t = 0.1;
  w.write(c, 4);
  c.t = 1.2;
  c.neighbour_rejected[10] = 3;  // comms::Reject::kStale
  c.log_dropped = 2;
  c.scans = 40;  // counts up every revolution: not an event
  w.write(c, 5);
  Profile pr;
  pr.tasks = "hal_io,control,comms,perception,telemetry,guard,logger,status";
  pr.t = 1.0;
  pr.activations[1] = 50;
  w.write(pr, 6);
  pr.t = 2.0;
  pr.activations[1] = 100;
  pr.missed_deadlines[1] = 1;
  pr.exec_p99_us[1] = 812.5;
  w.write(pr, 7);
  ASSERT_TRUE(w.close());

  auto j = run_json("info --json " + o.path);
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_FALSE(j["truncated"].get<bool>());
  EXPECT_EQ(j["version"], "9.9 (test)");
  EXPECT_EQ(j["truck_index"], 2);
  EXPECT_EQ(j["convoy_id"], 5);
  EXPECT_NEAR(j["duration_s"].get<double>(), 2.0, 1e-12);  // t = 0 (the first period) to 2 (the last profile)
  EXPECT_EQ(j["channels"][0], (nlohmann::json{{"topic", "/convoy/period"}, {"messages", 100}, {"decoded", 100}}));
  ASSERT_EQ(j["mode_changes"].size(), 2u);
  EXPECT_EQ(j["mode_changes"][1], (nlohmann::json{{"t", 1.0}, {"from", "WAIT_NEIGHBOURS"}, {"to", "CONVOY"},
                                                  {"reason", "neighbours_up"}}));
  EXPECT_EQ(j["counter_changes"],
            (nlohmann::json{{{"t", 1.2}, {"counter", "neighbour_rejected.stale"}, {"from", 0}, {"to", 3}},
                            {{"t", 1.2}, {"counter", "log_dropped"}, {"from", 0}, {"to", 2}}}));
  EXPECT_EQ(j["fault_changes"], (nlohmann::json{{{"t", 0.02 * 70}, {"field", "hal_faults"}, {"from", 0}, {"to", 2},
                                                 {"bits", "link"}}}));
  EXPECT_EQ(j["rejections"]["total"], 3);
  EXPECT_EQ(j["rejections"]["by_reason"]["stale"], 3);
  EXPECT_EQ(j["rejections"]["by_reason"].size(), static_cast<std::size_t>(convoy::fieldlog::kLogRejectReasons)) << "every reason, 0 or not";
  EXPECT_EQ(j["log"]["dropped"], 2);
  EXPECT_EQ(j["log"]["missing_periods"], 2);
  const auto& control = j["deadlines"]["tasks"][1];
  EXPECT_EQ(control["name"], "control");
  EXPECT_EQ(control["missed_deadlines"], 1);
  EXPECT_EQ(control["first_miss_t"], 2.0);
  EXPECT_EQ(control["exec_p99_us"], 812.5);
  EXPECT_EQ(j["deadlines"]["missed_total"], 1);
  const auto& s = j["solver"];
  EXPECT_EQ(s["periods"], 100);
  EXPECT_DOUBLE_EQ(s["iterations_mean"].get<double>(), 1.5);
  EXPECT_EQ(s["iterations_max"], 3);
  EXPECT_EQ(s["solve_status"]["converged"], 90);
  EXPECT_EQ(s["solve_status"]["iteration_limit"], 10);
  EXPECT_EQ(s["solve_status"]["numerical_failure"], 0);
  EXPECT_DOUBLE_EQ(s["step_us_p50"].get<double>(), 51.0);  // nearest rank of 100: index 50
  EXPECT_DOUBLE_EQ(s["step_us_p99"].get<double>(), 99.0);
  EXPECT_DOUBLE_EQ(s["step_us_max"].get<double>(), 100.0);

  // Cut: read up to the cut, and said.
  const std::string all = slurp(o.path);
  const fs::path cut = d / "cut.mcap";
  std::ofstream(cut, std::ios::binary).write(all.data(), static_cast<std::streamsize>(all.size() / 2));
  j = run_json("info --json " + cut.string());
  ASSERT_TRUE(j.is_object());
  EXPECT_FALSE(j["closed"].get<bool>());
  EXPECT_TRUE(j["truncated"].get<bool>());
  EXPECT_FALSE(j["problem"].get<std::string>().empty());
  const auto r = run_program(kLog, "info " + cut.string());
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("file: NOT closed (cut)"), std::string::npos) << r.out;
}

// --- export of the sequences -------------------------------------------------------------

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream f(p);
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (std::size_t k = 0; k < line.size(); ++k) {
      const char ch = line[k];
      if (quoted) {
        if (ch == '"' && k + 1 < line.size() && line[k + 1] == '"') {
          cells.back() += '"';
          ++k;
        } else if (ch == '"') {
          quoted = false;
        } else {
          cells.back() += ch;
        }
      } else if (ch == '"') {
        quoted = true;
      } else if (ch == ',') {
        cells.emplace_back();
      } else {
        cells.back() += ch;
      }
    }
    rows.push_back(std::move(cells));
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (header[k] == name) return k;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(ConvoyLogExport, GridsAndMissionsGetARowPerElement) {
  const Scratch scratch("export_seq");
  const fs::path& d = scratch.dir;
  FieldLogOptions o;
  o.path = (d / "t.mcap").string();
  FieldLogWriter w;
  ASSERT_TRUE(w.open(o, 0));
  Grid g;
  g.seq = 12;
  g.t = 0.5;
  g.px = 1.25;
  g.cells_x = 200;
  g.cells_y = 200;
  g.resolution = 0.1;
  g.cell = {5, 201, 39999};
  g.count = {1, 4, 2};
  w.write(g, 1);
  Grid empty = g;
  empty.seq = 13;
  empty.cell.clear();
  empty.count.clear();
  w.write(empty, 1);
  Mission m;
  m.seq = 3;
  m.accepted = true;
  m.x = {0.0, 10.0, 1.0 / 3.0};
  m.y = {0.0, 0.0, -2.5};
  w.write(m, 2);
  Profile p;
  p.tasks = "a,b";  // a comma: quoted
  w.write(p, 3);
  ASSERT_TRUE(w.close());
  const auto r = run_program(kLog, "export " + o.path + " --csv " + (d / "csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(d / "csv"), fs::directory_iterator{}), 3);  // grid, mission, profile

  const auto grid = read_csv(d / "csv" / "grid.csv");
  ASSERT_EQ(grid.size(), 5u);  // the header, three cells, the empty grid
  const auto& h = grid[0];
  EXPECT_EQ(h.back(), "count[-]");
  for (std::size_t k = 1; k < 4; ++k) EXPECT_EQ(grid[k][column(h, "seq[-]")], "12");
  EXPECT_EQ(grid[1][column(h, "px[m]")], "1.25");
  EXPECT_EQ(grid[2][column(h, "ix[-]")], "1");  // 201 = 1 * 200 + 1
  EXPECT_EQ(grid[2][column(h, "iy[-]")], "1");
  EXPECT_EQ(grid[3][column(h, "ix[-]")], "199");
  EXPECT_EQ(grid[3][column(h, "iy[-]")], "199");
  EXPECT_EQ(grid[3][column(h, "count[-]")], "2");
  EXPECT_EQ(grid[4][column(h, "seq[-]")], "13");
  EXPECT_EQ(grid[4][column(h, "px[m]")], "1.25");
  EXPECT_EQ(grid[4][column(h, "count[-]")], "");

  const auto mission = read_csv(d / "csv" / "mission.csv");
  ASSERT_EQ(mission.size(), 4u);
  const auto& mh = mission[0];
  EXPECT_EQ(mission[3][column(mh, "index[-]")], "2");
  EXPECT_TRUE(same_bits(std::strtod(mission[3][column(mh, "x[m]")].c_str(), nullptr), 1.0 / 3.0));
  EXPECT_EQ(mission[3][column(mh, "y[m]")], "-2.5");
  EXPECT_EQ(mission[1][column(mh, "accepted[-]")], "1");

  const auto profile = read_csv(d / "csv" / "profile.csv");
  ASSERT_EQ(profile.size(), 2u);
  EXPECT_EQ(profile[1][column(profile[0], "tasks[-]")], "a,b");
  EXPECT_EQ(profile[0].size(), profile[1].size());
}

// --- a real convoyd log ------------------------------------------------------------------

struct ConvoydLog {
  explicit ConvoydLog(const std::string& name) : scratch(name), dir(scratch.dir), file(dir / "t1.mcap") {}
  Scratch scratch;
  fs::path dir, file;
  LogFile log;
};

// convoyd --hal mock --comms off for 3 s, its field log read back.
void convoyd_log(ConvoydLog& c) {
  const auto r = run_program(CONVOYD_PATH, "--hal mock --comms off --profile 3 --log " + c.file.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  c.log = read_log(c.file.string());
}

TEST(ConvoyLogReal, InfoOfAConvoydRun) {
  ConvoydLog c("real_info");
  convoyd_log(c);
  ASSERT_FALSE(c.log.periods.empty());
  const auto j = run_json("info --json " + c.file.string());
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_EQ(j["truck_index"], 1);
  EXPECT_EQ(j["hal"], "mock");
  EXPECT_FALSE(j["version"].get<std::string>().empty());
  std::map<std::string, std::uint64_t> counts;
  for (const auto& ch : j["channels"]) {
    counts[ch["topic"]] = ch["messages"];
    EXPECT_EQ(ch["messages"], ch["decoded"]) << ch.dump();
  }
  EXPECT_EQ(counts, c.log.messages_by_topic);
  EXPECT_EQ(j["solver"]["periods"].get<std::size_t>(), c.log.periods.size());
  // 3 s at the shipped 20 ms control period, give or take the start and the stop.
  EXPECT_NEAR(j["duration_s"].get<double>(), 3.0, 0.5);
  EXPECT_EQ(j["deadlines"]["tasks"].size(), 8u);
  const nlohmann::json* control = nullptr;
  for (const auto& t : j["deadlines"]["tasks"]) {
    if (t["name"] == "control") control = &t;
  }
  ASSERT_NE(control, nullptr) << j["deadlines"].dump();
  EXPECT_GT((*control)["activations"].get<int>(), 100);  // 3 s at 50 Hz
  // One truck alone: it waits for no neighbour, so it reached CONVOY.
  ASSERT_FALSE(j["mode_changes"].empty());
  EXPECT_EQ(j["mode_changes"][0]["from"], "INIT");
  EXPECT_EQ(j["log"]["dropped"], 0);
  EXPECT_EQ(j["log"]["missing_periods"], 0);
  const auto r = run_program(kLog, "info " + c.file.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("file: closed properly"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/convoy/period"), std::string::npos) << r.out;
}

TEST(ConvoyLogReal, ExportHasARowPerMessageAndReadsBackBitForBit) {
  ConvoydLog c("real_export");
  convoyd_log(c);
  ASSERT_FALSE(c.log.periods.empty());
  const fs::path csv = c.dir / "csv";
  const auto r = run_program(kLog, "export " + c.file.string() + " --csv " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // A file for every channel with messages, and none for the others.
  const std::map<std::string, std::size_t> flat = {
      {"period.csv", c.log.periods.size()},   {"mode.csv", c.log.modes.size()},
      {"neighbour_rx.csv", c.log.rx.size()},  {"station.csv", c.log.station.size()},
      {"profile.csv", c.log.profiles.size()}, {"counters.csv", c.log.counters.size()},
      {"can.csv", c.log.can.size()}};
  for (const auto& [name, n] : flat) {
    ASSERT_EQ(fs::exists(csv / name), n > 0) << name;
    if (n == 0) continue;
    const auto rows = read_csv(csv / name);
    EXPECT_EQ(rows.size(), n + 1) << name;  // and the header
    for (const auto& row : rows) EXPECT_EQ(row.size(), rows[0].size()) << name;
  }
  std::size_t cells = 0;
  for (const auto& g : c.log.grids) cells += std::max<std::size_t>(1, g.cell.size());  // an empty grid: one row
  EXPECT_EQ(fs::exists(csv / "grid.csv"), !c.log.grids.empty());
  if (!c.log.grids.empty()) {
    EXPECT_EQ(read_csv(csv / "grid.csv").size(), cells + 1);
  }

  const auto period = read_csv(csv / "period.csv");
  const auto& h = period[0];
  EXPECT_EQ(h[0], "t[s]");
  const std::size_t px = column(h, "odom_px[m]"), yaw = column(h, "odom_yaw[rad]"), real = column(h, "t_real_ns[ns]"),
                    lead = column(h, "lead_px[m]");
  EXPECT_GT(lead, 0u);
  const std::size_t k = c.log.periods.size() / 2;
  const Period& p = c.log.periods[k];
  EXPECT_NE(p.odom_px, 0.0) << "the truck should have moved by mid-run";
  EXPECT_TRUE(same_bits(std::strtod(period[k + 1][px].c_str(), nullptr), p.odom_px)) << period[k + 1][px];
  EXPECT_TRUE(same_bits(std::strtod(period[k + 1][yaw].c_str(), nullptr), p.odom_yaw)) << period[k + 1][yaw];
  EXPECT_EQ(std::stoll(period[k + 1][real]), p.t_real_ns);
}

}  // namespace
