// A real multi-process convoy: convoy-launch starts L convoyd over Cyclone DDS and
// checks the convoy from sim truth. Loopback by default; the cut test uses network
// namespaces the launcher creates (root).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/log_file.hpp"
#include "test_keys.hpp"

namespace {

// The truck file every truck runs: the shipped one, or under a sanitizer one with a
// lighter control period (tests/CMakeLists.txt).
#ifdef CONVOY_LAUNCH_TRUCK_CONFIG
const std::string kTruckConfig = CONVOY_LAUNCH_TRUCK_CONFIG;
#else
const std::string kTruckConfig = std::string(CONVOY_CONFIG_DIR) + "/truck.yaml";
#endif

// A latched SAFE_STOP (other than the stop at the end of the run) of a truck other than
// `stalled_on_purpose` (0: none), as "truck N at T s (reason)", or empty.
std::string unasked_stop(const nlohmann::json& r, int stalled_on_purpose) {
  if (!r.is_object()) return "";
  for (const auto& m : r["mode_changes"]) {
    if (m["to"] == "SAFE_STOP" && m["reason"] != "stop_request" && m["truck"] != stalled_on_purpose) {
      return "truck " + std::to_string(m["truck"].get<int>()) + " at " + std::to_string(m["t"].get<double>()) +
             " s (" + m["reason"].get<std::string>() + ")";
    }
  }
  return "";
}

// `inspect`, when given, sees the output directory (truckN.mcap logs ...) before it goes.
//
// This 2-CPU VM sometimes stops every process for about 100 ms: a thread at SCHED_FIFO
// 99 sleeping 1 ms at a time, with nothing else of ours running, saw 5 stops of 0.10 s
// in 120 s while other builds were running. The trucks' failsafes then rightly latch
// SAFE_STOP, often all at the same instant: the stall guard (100 ms), a stale ego (0.1 s:
// hal_io runs before the world thread has caught up) or a lost VESC link. That is not
// the run a test asked for. Such a run is repeated, at most twice, and said so on stderr;
// a test whose three runs all had an unasked SAFE_STOP sees the last one and fails on it.
nlohmann::json launch(const std::string& args, const std::function<void(const std::string&)>& inspect = {},
                      int stalled_on_purpose = 0) {
  static int run = 0;
  nlohmann::json result;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    // The trucks' outputs go to a directory of this test's own, removed afterwards.
    // Kept when the launcher failed (its trucks' stderr says why), else removed.
    const std::string out_dir = "/tmp/convoy_launch_test_" + std::to_string(getpid()) + "_" + std::to_string(++run);
    struct Cleanup {
      std::string dir;
      bool keep = false;
      ~Cleanup() {
        if (!keep) std::filesystem::remove_all(dir);
      }
    } cleanup{out_dir};
    const std::string cmd =
        std::string(CONVOY_LAUNCH_PATH) + " --json --config " + kTruckConfig + " --out " + out_dir + " " + args + " 2>&1";
    std::FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    const int status = pclose(p);
    const auto brace = out.rfind("\n{");
    const std::string line = out.substr(brace == std::string::npos ? 0 : brace + 1);
    try {
      result = nlohmann::json::parse(line);
    } catch (const std::exception&) {
      result = nlohmann::json();
    }
    const std::string stop = unasked_stop(result, stalled_on_purpose);
    if (!stop.empty() && attempt < 3) {
      std::fprintf(stderr, "convoy-launch %s: SAFE_STOP of %s (the host stopped?); run %d again\n", args.c_str(),
                   stop.c_str(), attempt);
      continue;
    }
    cleanup.keep = WEXITSTATUS(status) != 0;
    EXPECT_EQ(WEXITSTATUS(status), 0) << out << "\n(the trucks' output is kept in " << out_dir << ")";
    if (!result.is_object()) ADD_FAILURE() << "no JSON in: " << out;
    if (inspect) inspect(out_dir);
    break;
  }
  return result;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// The highest speed (the odometry's v of a convoyd field log's periods) between t0 and t1
// [s of the log], and how many periods that window held (0: nothing was checked).
std::pair<double, int> top_speed(const std::vector<convoy::fieldlog::Period>& periods, double t0, double t1) {
  double hi = -1e9;
  int rows = 0;
  for (const auto& p : periods) {
    if (p.t < t0 || p.t > t1) continue;
    hi = std::max(hi, p.odom_v);
    ++rows;
  }
  return {hi, rows};
}

// The lowest speed likewise.
double low_speed(const std::vector<convoy::fieldlog::Period>& periods, double t0, double t1) {
  double lo = 1e9;
  for (const auto& p : periods) {
    if (p.t >= t0 && p.t <= t1) lo = std::min(lo, p.odom_v);
  }
  return lo;
}

const nlohmann::json* first_change(const nlohmann::json& r, int truck, const std::string& to, double after) {
  for (const auto& m : r["mode_changes"]) {
    if (m["truck"] == truck && m["to"] == to && m["t"].get<double>() >= after) return &m;
  }
  return nullptr;
}

void expect_clean(const nlohmann::json& r) {
  for (const auto& t : r["per_truck"]) {
    if (t["killed"].get<bool>()) continue;
    EXPECT_TRUE(t["clean_exit"].get<bool>()) << t.dump();
    // The real-time tasks allocate nothing, DDS or not (Cyclone allocates on its own threads).
    if (t.contains("rt_allocations_after_init") && !t["rt_allocations_after_init"].is_null()) {
      EXPECT_EQ(t["rt_allocations_after_init"].get<int>(), 0) << t.dump();
    }
  }
}

TEST(Launch, ThreeTrucksOnTheInfinityLoopFor30sWithoutCollision) {
  const auto r = launch("--trucks 3 --duration 30");
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["collisions"].get<int>(), 0) << r["collision_log"].dump();
  ASSERT_TRUE(r["min_gap_m"].is_number());
  EXPECT_GT(r["min_gap_m"].get<double>(), 0.5);
  ASSERT_TRUE(r["em2_mean"].is_number());
  EXPECT_LT(r["em2_mean"].get<double>(), 1.0);  // holding the gap, start-up included
  for (int t = 1; t <= 3; ++t) EXPECT_NE(first_change(r, t, "CONVOY", 0.0), nullptr) << "truck " << t;
  // Nothing refused but the first samples, before a neighbour's clock was known.
  int rejected = 0;
  for (const auto& [reason, n] : r["rejected"].items()) rejected += reason == "clock_unknown" ? 0 : n.get<int>();
  EXPECT_EQ(rejected, 0) << r["rejected"].dump();
  EXPECT_LE(r["rejected"]["clock_unknown"].get<int>(), 60) << "start-up took long";
  for (const auto& t : r["per_truck"]) {
    // Where SCHED_FIFO is granted (control got it), Cyclone's receive thread runs at the
    // configured priority too; where not, both fell back.
    ASSERT_TRUE(t.contains("dds_receive_thread") && t.contains("not_neighbour_samples")) << t.dump();  // its report
    EXPECT_EQ(t["dds_receive_thread"], t["control_policy"] == "SCHED_FIFO" ? "SCHED_FIFO 55" : "SCHED_OTHER") << t.dump();
    // Per-truck partitions: trucks 1 and 3 no longer receive each other's states.
    EXPECT_EQ(t["not_neighbour_samples"], 0) << t.dump();
    // Each truck's simulated LiDAR (its packets through the real driver) sees its neighbours
    // where their messages say they are, every scan it can judge, and masks them.
    ASSERT_TRUE(t.contains("perception")) << t.dump();
    const auto& p = t["perception"];
    EXPECT_GE(p["scans"].get<int>(), 100) << p.dump();  // 10 Hz over 30 s: ~299 on an idle host
    EXPECT_EQ(p["malformed"].get<int>(), 0) << p.dump();
    EXPECT_GT(p["clouds_published"].get<int>(), 0) << p.dump();
    const int truck = t["truck"].get<int>();
    for (const char* side : {"lead", "follower"}) {
      const auto& s = p["neighbours"][side];
      // None on an idle host; a loaded one may age a report past the check's margin now
      // and then (CI saw 3 of 298 scans, never 3 in a row: the side stayed trusted).
      EXPECT_LE(s["disagrees"].get<int>(), std::max(3, p["scans"].get<int>() / 50))
          << "truck " << truck << " " << side << ": " << p.dump();
      EXPECT_FALSE(s["untrusted"].get<bool>()) << "truck " << truck << " " << side;
      const bool exists = std::string(side) == "lead" ? truck > 1 : truck < 3;
      if (exists) {
        EXPECT_GT(s["agrees"].get<int>(), p["scans"].get<int>() / 2) << "truck " << truck << " " << side << ": " << p.dump();
        EXPECT_GT(s["points_masked"].get<int>(), 0) << "truck " << truck << " " << side;
      } else {
        EXPECT_EQ(s["agrees"].get<int>(), 0) << "truck " << truck << " " << side;
      }
    }
  }
  expect_clean(r);
}

// Truck 2 of 3 killed at full speed: its neighbours detect the silence within three
// deadlines. Degrade, don't stop: its follower stands behind what its LiDAR sees of it,
// the leader drives on at a reduced speed.
TEST(Launch, MiddleTruckDiesItsFollowerStopsBehindItAndTheLeaderDrivesOn) {
  std::vector<convoy::fieldlog::Period> leader;
  const auto r = launch("--trucks 3 --duration 16 --kill 2@10", [&](const std::string& dir) {
    leader = convoy::fieldlog::read_log(dir + "/truck1.mcap").periods;
  });
  ASSERT_TRUE(r.is_object());
  const double three_deadlines = 3.0 * r["deadline_ms"].get<double>();
  int detected = 0;
  for (const auto& s : r["stale_detect_ms"]) {
    ASSERT_TRUE(s["ms"].is_number()) << s.dump() << r["mode_changes"].dump();
    EXPECT_LE(s["ms"].get<double>(), three_deadlines) << s.dump();
    ++detected;
  }
  EXPECT_EQ(detected, 2);  // trucks 1 and 3
  const auto* lead_lost = first_change(r, 3, "DEGRADED", 10.0);
  ASSERT_NE(lead_lost, nullptr);
  EXPECT_EQ((*lead_lost)["reason"], "lead_lost");
  const auto* follower_lost = first_change(r, 1, "DEGRADED", 10.0);
  ASSERT_NE(follower_lost, nullptr);
  EXPECT_EQ((*follower_lost)["reason"], "follower_lost");
  EXPECT_EQ(r["collisions"].get<int>(), 0) << r["collision_log"].dump();
  // Truck 3's LiDAR sees the dead truck (its lead, no longer masked) and it stands behind
  // it; truck 1 degrades and drives on at half its v_t of 6, for runtime.degrade_s (10 s).
  for (const auto& t : r["per_truck"]) {
    if (t["truck"] == 3) {
      EXPECT_LT(t["final_speed"].get<double>(), 0.3) << t.dump();
    }
  }
  const auto& p1 = r["per_truck"][0];
  ASSERT_EQ(p1["truck"], 1);
  ASSERT_TRUE(p1["log_t0_s"].is_number()) << p1.dump();
  const double t0 = p1["log_t0_s"].get<double>();
  const auto [top, rows] = top_speed(leader, 12.5 - t0, 15.5 - t0);
  EXPECT_GT(rows, 100);
  EXPECT_LT(top, 3.5);
  EXPECT_GT(low_speed(leader, 12.5 - t0, 15.5 - t0), 2.5);
  expect_clean(r);
}

// The silence of `truck` that began within 0.3 s of `from` (the fault), or null. A host
// stop (see launch()) can add short ones of every truck.
const nlohmann::json* silence_from(const nlohmann::json& r, int truck, double from) {
  for (const auto& s : r["silences"]) {
    if (s["truck"] == truck && std::abs(s["from_s"].get<double>() - from) < 0.3) return &s;
  }
  ADD_FAILURE() << "no silence of truck " << truck << " at " << from << " s: " << r["silences"].dump();
  return nullptr;
}

// Truck 2 of 3 stopped whole (SIGSTOP, a stalled computer) at full speed for 4 s. Its
// vehicle drives on for the VESC's timeout and brakes; the checker cannot hear it and
// keeps it in every check, moved by that model; when it is heard again, the samples its
// world publishes while catching up are compared with the model. Its neighbours detect
// the silence and stop; no collision, none hidden.
TEST(Launch, PausedMiddleTruckStaysInTheChecksAndItsNeighboursStop) {
  const auto r = launch("--trucks 3 --duration 17 --pause 2@10-14", {}, 2);
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["collisions"].get<int>(), 0) << r["collision_log"].dump() << r["mode_changes"].dump();
  ASSERT_TRUE(r["min_gap_m"].is_number());
  EXPECT_GT(r["min_gap_m"].get<double>(), 0.5) << r["silences"].dump();
  const nlohmann::json* s = silence_from(r, 2, 10.0);
  ASSERT_NE(s, nullptr);
  EXPECT_NEAR((*s)["from_s"].get<double>(), 10.0, 0.15);
  ASSERT_TRUE((*s)["to_s"].is_number()) << s->dump();
  EXPECT_GT((*s)["to_s"].get<double>(), 13.9);  // resumed at 14 s by the launcher's clock, heard from then on
  EXPECT_LT((*s)["to_s"].get<double>(), 14.6);
  ASSERT_TRUE((*s)["min_gap_m"].is_number()) << "truck 2 was left out of the checks: " << s->dump();
  EXPECT_GT((*s)["min_gap_m"].get<double>(), 0.5);
  ASSERT_TRUE((*s)["model_error_m"].is_number()) << s->dump();
  EXPECT_GE((*s)["samples_compared"].get<int>(), 1);
  // 3.6 m driven while silent. The model holds the steering angle it last saw; the world's
  // servo still turns toward its last command, so the error depends on the turn the pause
  // falls in: 0.09, 0.12 and 0.33 m in three runs here, 0.52 m on a CI run. A wrong model (no braking, or the
  // truck left standing) is metres off.
  EXPECT_LT((*s)["model_error_m"].get<double>(), 1.0);
  EXPECT_LT(r["silent_model_error_m"].get<double>(), 1.0);
  // Trucks 1 and 3 heard it go and stopped; truck 2 latched SAFE_STOP on resume.
  const auto* follower_lost = first_change(r, 1, "DEGRADED", 10.0);
  ASSERT_NE(follower_lost, nullptr);
  EXPECT_EQ((*follower_lost)["reason"], "follower_lost");
  EXPECT_LT((*follower_lost)["t"].get<double>(), 10.5);
  const auto* lead_lost = first_change(r, 3, "DEGRADED", 10.0);
  ASSERT_NE(lead_lost, nullptr);
  EXPECT_EQ((*lead_lost)["reason"], "lead_lost");
  EXPECT_LT((*lead_lost)["t"].get<double>(), 10.5);
  const auto* stalled = first_change(r, 2, "SAFE_STOP", 13.9);
  ASSERT_NE(stalled, nullptr);
  // On SIGCONT every thread wakes at once: the stall guard sees the missed deadlines, or
  // the control task's first period sees odometry 4 s old, whichever runs first (a full
  // suite saw ego_stale once in four). Either latches SAFE_STOP for the stop it was.
  EXPECT_TRUE((*stalled)["reason"] == "stall_guard" || (*stalled)["reason"] == "ego_stale") << stalled->dump();
  int detected = 0;
  for (const auto& d : r["stale_detect_ms"]) {
    ASSERT_TRUE(d["ms"].is_number()) << d.dump();
    EXPECT_LE(d["ms"].get<double>(), 3.0 * r["deadline_ms"].get<double>()) << d.dump();
    ++detected;
  }
  EXPECT_EQ(detected, 2);
  expect_clean(r);
}

// The leader stopped whole at full speed: it coasts 100 ms and brakes at 6 m/s^2; truck 2
// detects it and brakes behind it at the deceleration limit. The checker measures the
// gap between the silent leader (modelled) and its follower the whole time.
TEST(Launch, PausedLeaderItsFollowerStopsBehindItWithoutCollision) {
  const auto r = launch("--trucks 3 --duration 16 --pause 1@10-14", {}, 1);
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(r["collisions"].get<int>(), 0) << r["collision_log"].dump();
  const nlohmann::json* s = silence_from(r, 1, 10.0);
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE((*s)["min_gap_m"].is_number()) << s->dump();
  EXPECT_GT((*s)["min_gap_m"].get<double>(), 0.5);
  ASSERT_TRUE((*s)["model_error_m"].is_number()) << s->dump();
  EXPECT_LT((*s)["model_error_m"].get<double>(), 0.5);
  const auto* lead_lost = first_change(r, 2, "DEGRADED", 10.0);
  ASSERT_NE(lead_lost, nullptr);
  EXPECT_EQ((*lead_lost)["reason"], "lead_lost");
  EXPECT_LT((*lead_lost)["t"].get<double>(), 10.5);
  expect_clean(r);
}

// convoy-launch started in the background with --out `dir`; its pid.
pid_t start_launcher(const std::string& dir, const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        std::string(CONVOY_LAUNCH_PATH) + " --config " + kTruckConfig + " --out " + dir + " " + args + " > /dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// The trucks' pids from launch.log ("  truck I pid P"), once all `trucks` are there.
std::vector<pid_t> truck_pids(const std::string& dir, int trucks) {
  for (int k = 0; k < 200; ++k) {
    std::vector<pid_t> pids;
    std::istringstream log(slurp(dir + "/launch.log"));
    for (std::string line; std::getline(log, line);) {
      int i = 0, p = 0;
      if (std::sscanf(line.c_str(), "  truck %d pid %d", &i, &p) == 2) pids.push_back(p);
    }
    if (static_cast<int>(pids.size()) == trucks) return pids;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return {};
}

// A process that has exited (a zombie no one has reaped yet counts as gone).
bool gone(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!stat || !std::getline(stat, text)) return true;
  const auto close = text.rfind(')');
  return close != std::string::npos && text.size() > close + 2 && text[close + 2] == 'Z';
}

// Every process whose command line names `dir` (the trucks' --profile-json and --log).
std::vector<pid_t> processes_naming(const std::string& dir) {
  std::vector<pid_t> found;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = slurp(e.path().string() + "/cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(dir + "/truck") != std::string::npos) found.push_back(std::stoi(name));
  }
  return found;
}

// kill -KILL of the launcher: its trucks must not drive on without it. Each convoyd gets
// SIGKILL from the kernel when the launcher dies (PR_SET_PDEATHSIG).
void expect_trucks_die_with_the_launcher(const std::string& args, int trucks, const std::string& dir) {
  const pid_t launcher = start_launcher(dir, args);
  ASSERT_GT(launcher, 0);
  const std::vector<pid_t> pids = truck_pids(dir, trucks);
  ASSERT_EQ(static_cast<int>(pids.size()), trucks) << slurp(dir + "/launch.log");
  std::this_thread::sleep_for(std::chrono::seconds(2));  // driving
  for (pid_t p : pids) ASSERT_FALSE(gone(p)) << "truck pid " << p << " did not start";
  ASSERT_EQ(kill(launcher, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(launcher, &status, 0), launcher);
  bool all_gone = false;
  for (int k = 0; k < 50 && !all_gone; ++k) {  // 5 s
    all_gone = std::all_of(pids.begin(), pids.end(), gone) && processes_naming(dir).empty();
    if (!all_gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(all_gone) << processes_naming(dir).size() << " processes still name " << dir;
  for (pid_t p : processes_naming(dir)) kill(p, SIGKILL);  // no leftovers for the next test
}

TEST(Launch, KilledLauncherTakesItsTrucksWithIt) {
  const std::string dir = "/tmp/convoy_launch_test_" + std::to_string(getpid()) + "_sigkill";
  expect_trucks_die_with_the_launcher("--trucks 3 --duration 60", 3, dir);
  std::filesystem::remove_all(dir);
}

// With --netns also the namespaces stay behind a SIGKILLed launcher (nothing is left to
// delete them); the next --netns launch finds them by the dead launcher's pid in their
// names and removes them.
TEST(Launch, NetnsLauncherKilledItsTrucksDieAndTheNextRunRemovesItsNamespaces) {
  if (geteuid() != 0) GTEST_SKIP() << "network namespaces need root";
  const std::string dir = "/tmp/convoy_launch_test_" + std::to_string(getpid()) + "_sigkill_netns";
  expect_trucks_die_with_the_launcher("--trucks 2 --duration 60 --netns", 2, dir);
  std::string tag;
  {
    std::istringstream log(slurp(dir + "/launch.log"));
    for (std::string line; std::getline(log, line) && tag.empty();) {
      const auto at = line.find("ip netns add ");
      if (at != std::string::npos) tag = line.substr(at + 13, line.find("-hub") - (at + 13));
    }
  }
  std::filesystem::remove_all(dir);
  ASSERT_FALSE(tag.empty());
  auto left = [&] {
    int n = 0;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/var/run/netns", ec)) {
      n += e.path().filename().string().rfind(tag + "-", 0) == 0;
    }
    return n;
  };
  EXPECT_EQ(left(), 4) << tag;  // the hub, the launcher's own, two trucks
  const auto r = launch("--trucks 1 --duration 1 --netns");
  ASSERT_TRUE(r.is_object());
  EXPECT_EQ(left(), 0) << tag;
}

TEST(Launch, NetnsCutDegradesThenRejoins) {
  if (geteuid() != 0) GTEST_SKIP() << "network namespaces need root";
  std::vector<convoy::fieldlog::Period> logs[3];
  const auto r = launch("--trucks 3 --duration 22 --netns --cut 3@10-15", [&](const std::string& dir) {
    for (int i = 1; i <= 3; ++i) logs[i - 1] = convoy::fieldlog::read_log(dir + "/truck" + std::to_string(i) + ".mcap").periods;
  });
  ASSERT_TRUE(r.is_object());
  EXPECT_TRUE(r["netns"].get<bool>());
  for (int t : {2, 3}) {
    const auto* down = first_change(r, t, "DEGRADED", 10.0);
    ASSERT_NE(down, nullptr) << "truck " << t << ": " << r["mode_changes"].dump();
    EXPECT_LT((*down)["t"].get<double>(), 11.0);
    const auto* back = first_change(r, t, "CONVOY", (*down)["t"].get<double>());
    ASSERT_NE(back, nullptr) << "truck " << t << " never rejoined";
    EXPECT_GT((*back)["t"].get<double>(), 15.0);
    EXPECT_EQ((*back)["reason"], "recovered");
  }
  EXPECT_EQ(r["collisions"].get<int>(), 0) << r["collision_log"].dump();
  // Windows on the launch clock (the cut is 10-15 s), moved onto each truck's log clock;
  // a log has one row per control period (deadline_ms is three of them).
  const double rows_per_20ms = 0.02 / (r["deadline_ms"].get<double>() / 3000.0);  // 1 at the shipped period
  for (const auto& pt : r["per_truck"]) {
    const int i = pt["truck"].get<int>();
    ASSERT_TRUE(pt["log_t0_s"].is_number()) << pt.dump();
    const double t0 = pt["log_t0_s"].get<double>();
    // Cut off, truck 3 has lost its lead: its LiDAR still sees truck 2 where the mock's
    // scene last had it (the cut holds back the simulated truth too), and it stands behind
    // that. Truck 2 has lost its follower and degrades: it drives on at half its v_t of 6,
    // and truck 1, hearing it DEGRADED, no faster than it.
    const auto [cut_top, cut_rows] = top_speed(logs[i - 1], 13.5 - t0, 14.8 - t0);
    EXPECT_GT(cut_rows, 50 * rows_per_20ms) << "truck " << i;  // of 65
    if (i == 3) {
      EXPECT_LT(cut_top, 0.5) << "truck 3 did not stand";
    } else {
      EXPECT_LT(cut_top, 3.5) << "truck " << i << " did not slow for its degraded follower";
      EXPECT_GT(low_speed(logs[i - 1], 13.5 - t0, 14.8 - t0), 2.5) << "truck " << i << " did not drive on";
    }
    // Truck 3 is heard again far behind: trucks 1 and 2 drive on at v_t 6 and it catches
    // up. Before convoy.pull_max, truck 2 turned back toward it and all
    // three ran at speed_max (10 m/s). Truck 3 itself catches up faster than v_t.
    if (i <= 2) {
      const auto [after_top, after_rows] = top_speed(logs[i - 1], 15.0 - t0, 21.5 - t0);
      EXPECT_GT(after_rows, 300 * rows_per_20ms) << "truck " << i;  // of 325
      EXPECT_LT(after_top, 7.0) << "truck " << i;
      EXPECT_LT(pt["max_speed_mps"].get<double>(), 7.0) << pt.dump();
    }
  }
  expect_clean(r);
}

}  // namespace

namespace {

// The base station against one truck on loopback: a target speed, a bad line, a new
// mission as waypoints; silence from the station afterwards stops the truck.
// Two processes configured as the same truck: each hears the other in its own partition
// and rejects it by reason, rather than taking it for a neighbour.
TEST(Launch, TwoTrucksWithOneIndexRejectEachOtherAsOwnIndex) {
  // Both hold truck 2's credentials (a copied key, or one truck configured twice): DDS
  // Security cannot tell them apart, the table can.
  const std::string keys =
      convoy::test::make_keys("/tmp/convoy_dup_keys_" + std::to_string(getpid()), static_cast<std::uint64_t>(getpid()), 3);
  ASSERT_FALSE(keys.empty());
  const std::string common = " --hal mock --truck 2 --convoy-size 3 --domain 64 --convoy-id " +
                             std::to_string(getpid()) + " --security " + keys + "/truck-2 --dds-config " +
                             std::string(CONVOY_CONFIG_DIR) + "/dds/loopback.xml --profile 3 --profile-json ";
  const std::string a = "/tmp/convoy_dup_a_" + std::to_string(getpid()) + ".json";
  const std::string b = "/tmp/convoy_dup_b_" + std::to_string(getpid()) + ".json";
  const std::string cmd = "(" + std::string(CONVOYD_PATH) + common + a + " & " + std::string(CONVOYD_PATH) + common +
                          b + " & wait) > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const auto& path : {a, b}) {
    std::ifstream f(path);
    ASSERT_TRUE(f) << path;
    const auto j = nlohmann::json::parse(f);
    EXPECT_GT(j["rejected"]["own_index"].get<int>(), 10) << path;
    EXPECT_EQ(j["impostor_samples"], j["rejected"]["own_index"]) << path;
    for (const auto& nb : j["neighbours"]) EXPECT_EQ(nb["accepted"], 0) << nb.dump();  // none taken as 1 or 3
    // ...and someone speaking for this truck stops it: SAFE_STOP, reason impostor.
    bool stopped = false;
    for (const auto& c : j["mode_changes"]) stopped = stopped || (c["to"] == "SAFE_STOP" && c["reason"] == "impostor");
    EXPECT_TRUE(stopped) << j["mode_changes"].dump();
  }
}

// --truck-env reaches one truck only: truck 2 with the clock shift library preloaded
// and a malformed CONVOY_CLOCK_SHIFT refuses to start (exit code 2, saying why), and the
// launcher names it and fails. Truck 1 starts as usual. A few seconds.
TEST(Launch, TruckEnvReachesOneTruckAMalformedClockShiftStopsItsStart) {
  const std::string dir = "/tmp/convoy_launch_test_" + std::to_string(getpid()) + "_truck_env";
  std::filesystem::remove_all(dir);
  std::string args = " --trucks 2 --duration 3 --config " + kTruckConfig + " --out " + dir +
                     " --truck-env 2:LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) +
                     " --truck-env 2:CONVOY_CLOCK_SHIFT=bogus";
#ifdef CONVOY_SANITIZER_BUILD
  // ASan wants its runtime first in the process; the preloaded library comes before it.
  args += " --truck-env 2:ASAN_OPTIONS=verify_asan_link_order=0";
#endif
  const auto t0 = std::chrono::steady_clock::now();
  std::FILE* p = popen((std::string(CONVOY_LAUNCH_PATH) + args + " 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(15));
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;
  EXPECT_NE(out.find("convoy-launch: truck 2 exited early; see " + dir + "/truck2.err"), std::string::npos) << out;
  EXPECT_NE(slurp(dir + "/truck2.err").find("clock_shift: CONVOY_CLOCK_SHIFT='bogus': "), std::string::npos)
      << slurp(dir + "/truck2.err");
  EXPECT_EQ(slurp(dir + "/truck1.err").find("clock_shift"), std::string::npos) << slurp(dir + "/truck1.err");
  const std::string log = slurp(dir + "/launch.log");
  EXPECT_NE(log.find("+ truck 2: LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) + " CONVOY_CLOCK_SHIFT=bogus "),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("+ truck 1: LD_PRELOAD"), std::string::npos) << log;
  std::filesystem::remove_all(dir);
}

// One truck and the station for 11 s: what the station printed and the truck's report.
std::pair<std::string, nlohmann::json> station_run() {
  const std::string dir = std::string(CONVOY_CONFIG_DIR);
  const std::string dds = dir + "/dds/loopback.xml";
  const std::string json = "/tmp/convoy_station_test_" + std::to_string(getpid()) + ".json";
  const std::string out = "/tmp/convoy_station_test_" + std::to_string(getpid()) + ".out";
  std::filesystem::remove(json);
  // A convoy id of this test's own: another checkout's suite running the same test at
  // the same time on this host (same domain) must not be heard.
  const std::string common = " --domain 63 --convoy-id " + std::to_string(100000 + getpid()) + " --dds-config " + dds;
  const std::string keys = convoy::test::make_keys("/tmp/convoy_station_keys_" + std::to_string(getpid()),
                                                   static_cast<std::uint64_t>(100000 + getpid()), 2);
  EXPECT_FALSE(keys.empty());
  const std::string truck = std::string(CONVOYD_PATH) + " --hal mock --config " + kTruckConfig + " --profile 11 --profile-json " + json + common +
                            " --security " + keys + "/truck-1 > /dev/null 2>&1 &";
  EXPECT_EQ(std::system(truck.c_str()), 0);
  std::FILE* st = popen((std::string(CONVOY_STATION_PATH) + " --speed 2 --duration 8 --json" + common + " --security " +
                         keys + "/station > " + out +
                         " 2>&1")
                            .c_str(),
                        "w");
  EXPECT_NE(st, nullptr);
  if (!st) return {};
  sleep(3);
  std::fputs("speed 11.5\n", st);  // beyond truck 1's vehicle.speed_max (10): refused, the truck keeps 2 m/s
  std::fflush(st);
  sleep(1);
  // Sequence numbers: 1 the initial speed, 2 speed 11.5, 3 speed 3, 4 the mission.
  std::fputs("speed 3\nfly away\nwaypoints 0,0 10,0 20,5 30,5\n", st);
  std::fflush(st);
  const int rc = pclose(st);
  EXPECT_EQ(WEXITSTATUS(rc), 0);
  sleep(4);  // the truck runs 11 s; the station stopped at 8 s
  std::ifstream so(out);
  std::string text((std::istreambuf_iterator<char>(so)), std::istreambuf_iterator<char>());
  std::ifstream tj(json);
  nlohmann::json report;
  if (tj) report = nlohmann::json::parse(tj, nullptr, false);
  return {text, report};
}

// A truck on a 40 ms control period offers a 120 ms DDS deadline on its state stream;
// the station must still hear it (asking for less than a writer offers is an
// incompatible QoS, and DDS then drops the match without a word: with the link's
// default of 60 ms the station showed no truck at all).
TEST(Station, HearsATruckOnALongerControlPeriod) {
  const std::string dir = "/tmp/convoy_station_period_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  std::string controller = slurp(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  const auto at = controller.find("period_s: 0.02 ");
  ASSERT_NE(at, std::string::npos);
  controller.replace(at, 15, "period_s: 0.04 ");
  std::ofstream(dir + "/controller.yaml") << controller;
  std::ofstream(dir + "/truck.yaml") << slurp(std::string(CONVOY_CONFIG_DIR) + "/truck.yaml");
  const std::string common = " --domain 65 --convoy-id " + std::to_string(getpid() % 100000 + 7) + " --dds-config " +
                             std::string(CONVOY_CONFIG_DIR) + "/dds/loopback.xml";
  const std::string keys = convoy::test::make_keys(dir + "/keys", static_cast<std::uint64_t>(getpid() % 100000 + 7), 2);
  ASSERT_FALSE(keys.empty());
  ASSERT_EQ(std::system((std::string(CONVOYD_PATH) + " --hal mock --config " + dir + "/truck.yaml --profile 6" + common +
                         " --security " + keys + "/truck-1 > /dev/null 2>&1 &")
                            .c_str()),
            0);
  std::FILE* st = popen((std::string(CONVOY_STATION_PATH) + " --speed 2 --duration 4 --json" + common + " --security " +
                         keys + "/station < /dev/null 2>&1")
                            .c_str(),
                        "r");
  ASSERT_NE(st, nullptr);
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, st)) text += buf;
  EXPECT_EQ(WEXITSTATUS(pclose(st)), 0) << text;
  sleep(3);  // the truck runs 6 s
  std::filesystem::remove_all(dir);
  const auto brace = text.rfind("{\"bad_lines\"");
  ASSERT_NE(brace, std::string::npos) << text;
  const auto last = nlohmann::json::parse(text.substr(brace));
  ASSERT_EQ(last["trucks"].size(), 1u) << text;
  EXPECT_EQ(last["trucks"][0]["truck"], 1);
}

TEST(Station, CommandsReachTruckOneAndSilenceStopsIt) {
  std::string text;
  nlohmann::json report;
  for (int attempt = 1; attempt <= 3; ++attempt) {  // again after a host stop (see launch())
    std::tie(text, report) = station_run();
    bool stopped = false;
    if (report.is_object()) {
      for (const auto& m : report["mode_changes"]) {
        stopped = stopped || (m["to"] == "SAFE_STOP" && m["reason"] != "stop_request");
      }
    }
    if (!stopped || attempt == 3) break;
    std::fprintf(stderr, "station test: the truck latched SAFE_STOP (the host stopped?); run %d again\n", attempt);
  }
  EXPECT_NE(text.find("unknown command 'fly'"), std::string::npos) << text;
  const auto at = text.rfind("{\"bad_lines\"");
  ASSERT_NE(at, std::string::npos) << text;
  const auto last = nlohmann::json::parse(text.substr(at));
  EXPECT_EQ(last["bad_lines"], 1);
  ASSERT_EQ(last["trucks"].size(), 1u);
  EXPECT_EQ(last["trucks"][0]["mode"], "CONVOY") << last.dump();
  EXPECT_DOUBLE_EQ(last["trucks"][0]["target_speed"].get<double>(), 3.0);  // v_t as truck 1 knows it
  EXPECT_EQ(last["trucks"][0]["mission"], 4);  // truck 1 says which mission it drives
  ASSERT_TRUE(report.is_object());
  EXPECT_EQ(report["missions_received"], 1);
  EXPECT_EQ(report["leader_commands_clamped"], 0);  // none: beyond the limits is refused
  // 2 and 3 m/s (and the scenario's 6 if truck 1 drove before the station's first command
  // reached it): never 11.5, nor speed_max.
  EXPECT_GE(report["target_speed_max"].get<double>(), 3.0);
  EXPECT_LE(report["target_speed_max"].get<double>(), 6.0);
  // The 11.5 m/s command every time the station sent it (twice a second for about 1 s),
  // and nothing else.
  EXPECT_GE(report["leader_commands_rejected"].get<int>(), 1);
  EXPECT_EQ(report["leader_command_rejections"]["speed"], report["leader_commands_rejected"]);
  EXPECT_LT(report["vehicle"]["speed"].get<double>(), 0.5);  // station silent for 3 s: stopped
}

}  // namespace

// One truck's wall clock off (tests/support/clock_shift.c preloaded into truck 2), from
// the start or stepped during the run. Ages come from each neighbour's clock as the clock
// exchange estimates it, never from two wall clocks: the shift is reported and moves
// nothing. A wall clock 0.3 s ahead used to cut the gap from 3.55 m to 1.85 m.
void expect_wall_clock_moves_nothing(const std::string& shift, double wall_offset_s, double start_offset_s) {
  std::string args = "--trucks 2 --duration 12 --truck-env 2:LD_PRELOAD=" + std::string(CLOCK_SHIFT_LIBRARY) +
                     " --truck-env 2:CONVOY_CLOCK_SHIFT=" + shift;
#ifdef CONVOY_SANITIZER_BUILD
  args += " --truck-env 2:ASAN_OPTIONS=verify_asan_link_order=0";
#endif
  std::array<nlohmann::json, 3> truck;
  const auto r = launch(args, [&](const std::string& dir) {
    for (int t = 1; t <= 2; ++t) truck[static_cast<std::size_t>(t)] = nlohmann::json::parse(slurp(dir + "/truck" + std::to_string(t) + ".json"), nullptr, false);
  });
  ASSERT_TRUE(r.is_object());
  expect_clean(r);
  EXPECT_EQ(r["collisions"], 0);
  ASSERT_TRUE(r["min_gap_m"].is_number());
  EXPECT_GT(r["min_gap_m"].get<double>(), 0.5);
  // No sample refused for its time: only the first few, before the clock was known.
  for (const auto& [reason, n] : r["rejected"].items()) {
    if (reason == "clock_unknown") {
      EXPECT_LE(n.get<int>(), 60) << "start-up took long";
    } else {
      EXPECT_EQ(n, 0) << reason;
    }
  }
  // No neighbour lost on a time-out, no stop but the one at the end.
  for (const auto& m : r["mode_changes"]) EXPECT_NE(m["to"], "DEGRADED") << m.dump();
  EXPECT_EQ(unasked_stop(r, 0), "");
  for (int t = 1; t <= 2; ++t) {
    const auto& j = truck[static_cast<std::size_t>(t)];
    ASSERT_TRUE(j.is_object()) << "truck " << t;
    ASSERT_EQ(j["neighbours"].size(), 1u);
    const auto& c = j["neighbours"][0]["clock"];
    const double sign = t == 1 ? 1.0 : -1.0;  // truck 1 sees truck 2's clock ahead; truck 2 sees truck 1's behind
    EXPECT_EQ(c["state"], "synced") << c.dump();
    // The offset bound: at 8 m/s, 12.5 ms of age is the 0.1 m a gap may move.
    EXPECT_LT(c["error_s"].get<double>(), 0.0125) << c.dump();
    EXPECT_NEAR(c["wall_offset_s"].get<double>(), sign * wall_offset_s, 0.05) << c.dump();
    EXPECT_NEAR(c["offset_s"].get<double>(), sign * start_offset_s, 0.05) << c.dump();
    // Latency on the sender's clock: a wall-clock error would add the whole shift.
    EXPECT_LT(j["link_latency_us"]["p50"].get<double>(), 12'500.0) << j["link_latency_us"].dump();
    EXPECT_GT(j["neighbours"][0]["accepted"].get<int>(), 300);
  }
}

TEST(Launch, WallClock300msAheadFromTheStartMovesNoGap) { expect_wall_clock_moves_nothing("0.3", 0.3, 0.3); }
TEST(Launch, WallClock10sBehindFromTheStartMovesNoGap) { expect_wall_clock_moves_nothing("-10", -10.0, -10.0); }
// Stepped during the run (as NTP or an operator would): the sample times, on the wire
// clock (the wall clock at start plus the monotonic time since), do not follow.
TEST(Launch, WallClockStepped300msBackDuringTheRunMovesNoGap) { expect_wall_clock_moves_nothing("-0.3@6", -0.3, 0.0); }
TEST(Launch, WallClockStepped10sAheadDuringTheRunMovesNoGap) { expect_wall_clock_moves_nothing("10@6", 10.0, 0.0); }

// DDS Security against a separate participant on the same host and domain, as the
// security issue's attacks were made (tests/support/phantom_truck.cpp): trucks 1 and 2 of
// a three-truck convoy run; truck 3's credentials are the attacker's.
//   A  an outsider without credentials publishes states for truck 2;
//   B  truck 3's identity tries to publish in truck 2's partition;
//   C  truck 3's identity publishes, in its own partition, states that claim truck 2;
//   D  truck 3's identity tries to command the leader;
//   E  an outsider commands the leader (10 m/s, full steer).
TEST(Security, NeitherOutsidersNorAnotherTruckSpeakForATruckOrCommandTheLeader) {
  const std::string tag = std::to_string(getpid());
  const std::string dir = "/tmp/convoy_security_test_" + tag;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::uint64_t id = 300000 + static_cast<std::uint64_t>(getpid());
  const std::string keys = convoy::test::make_keys(dir + "/keys", id, 3);
  ASSERT_FALSE(keys.empty());
  const std::string dds = " --domain 67 --convoy-id " + std::to_string(id) + " --dds-config " +
                          std::string(CONVOY_CONFIG_DIR) + "/dds/loopback.xml";
  const auto truck = [&](int k) {
    return std::string(CONVOYD_PATH) + " --hal mock --config " + kTruckConfig + " --truck " + std::to_string(k) +
           " --convoy-size 3 --profile 9 --profile-json " + dir + "/truck" + std::to_string(k) + ".json --security " +
           keys + "/truck-" + std::to_string(k) + dds + " > " + dir + "/truck" + std::to_string(k) + ".out 2>&1";
  };
  const auto phantom = [&](const std::string& name, const std::string& how) {
    return std::string(PHANTOM_TRUCK_PATH) + dds + " --convoy-size 3 --duration 6 " + how + " > " + dir + "/" + name +
           ".out 2>&1; echo $? > " + dir + "/" + name + ".rc";
  };
  const std::string three = " --security " + keys + "/truck-3";
  const std::string cmd = "(" + truck(1) + " & " + truck(2) + " & sleep 1; (" + phantom("a", "--truck 2") + ") & (" +
                          phantom("c", "--truck 3 --claim 2" + three) + ") & (" + phantom("e", "--truck 1 --command") +
                          ") & " + phantom("b", "--truck 2" + three) + "; " + phantom("d", "--truck 1 --command" + three) +
                          "; wait)";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto rc = [&](const std::string& n) { return std::stoi(slurp(dir + "/" + n + ".rc")); };
  const auto out = [&](const std::string& n) { return slurp(dir + "/" + n + ".out"); };
  // B and D: access control refuses the writers where they are made.
  EXPECT_EQ(rc("b"), 2) << out("b");
  EXPECT_NE(out("b").find("Not Allowed By Security"), std::string::npos) << out("b");
  EXPECT_EQ(rc("d"), 2) << out("d");
  EXPECT_NE(out("d").find("Not Allowed By Security"), std::string::npos) << out("d");
  // A, C, E published. The outsider A heard no truck (no handshake, no match; E, the
  // other outsider, publishes no states).
  for (const char* n : {"a", "c", "e"}) {
    EXPECT_EQ(rc(n), 0) << n << ": " << out(n);
    const auto j = nlohmann::json::parse(out(n).substr(out(n).rfind('{')), nullptr, false);
    ASSERT_TRUE(j.is_object()) << n << ": " << out(n);
    EXPECT_GT(j["published"].get<int>(), 100) << n;
    if (std::string(n) == "a") {
      EXPECT_EQ(j["heard"], 0) << n;
    }
  }
  const auto t1 = nlohmann::json::parse(slurp(dir + "/truck1.json"), nullptr, false);
  const auto t2 = nlohmann::json::parse(slurp(dir + "/truck2.json"), nullptr, false);
  ASSERT_TRUE(t1.is_object() && t2.is_object()) << out("truck1") << out("truck2");
  // Truck 1 took truck 2's states and nothing else: not one sample out of order, jumped
  // or restarted, as the outsider's would have been beside the real truck 2's.
  for (const auto& [reason, n] : t1["rejected"].items()) {
    if (reason != "clock_unknown") {
      EXPECT_EQ(n, 0) << "truck 1: " << reason;
    }
  }
  EXPECT_GT(t1["neighbours"][0]["accepted"].get<int>(), 300);
  EXPECT_EQ(t1["neighbours"][0]["restarts"], 0);
  // No command reached truck 1: none refused, none taken (the scenario's speed stands).
  EXPECT_EQ(t1["leader_commands_rejected"], 0);
  EXPECT_LT(t1["target_speed_max"].get<double>(), 10.0);
  // C reached truck 2 through truck 3's partition and was refused for it; nobody spoke
  // for truck 1 or 2 in their own partitions.
  EXPECT_GT(t2["rejected"]["wrong_partition"].get<int>(), 100) << t2["rejected"].dump();
  EXPECT_EQ(t1["impostor_samples"], 0);
  EXPECT_EQ(t2["impostor_samples"], 0);
  for (const auto& j : {t1, t2}) {
    for (const auto& m : j["mode_changes"]) EXPECT_NE(m["reason"], "impostor") << m.dump();
  }
  std::filesystem::remove_all(dir);
}

// A killed convoyd is back and rejoins (the unit's Restart=on-failure, RestartSec 2 s):
// truck 2 of three is killed at 10 s and started again at 12 s where its vehicle stopped;
// its neighbours lose it and stop, and the whole convoy is back in CONVOY, no collision.
TEST(Launch, AKilledTruckStartedAgainRejoinsTheConvoy) {
  const auto r = launch("--trucks 3 --duration 30 --restart 2@10:2");
  ASSERT_TRUE(r.is_object());
  expect_clean(r);
  EXPECT_EQ(r["collisions"], 0) << r["collision_log"].dump();
  ASSERT_TRUE(r["min_gap_m"].is_number());
  EXPECT_GT(r["min_gap_m"].get<double>(), 0.5);
  ASSERT_EQ(r["restarts"].size(), 1u) << r.dump();
  const auto& rs = r["restarts"][0];
  EXPECT_EQ(rs["truck"], 2);
  ASSERT_TRUE(rs["convoy_at_s"].is_number()) << rs.dump();
  EXPECT_GE(rs["convoy_at_s"].get<double>(), 12.0);
  ASSERT_TRUE(rs["rejoin_s"].is_number()) << "the convoy was not back in CONVOY: " << r["mode_changes"].dump();
  EXPECT_LT(rs["rejoin_s"].get<double>(), 10.0) << rs.dump();
  // Its neighbours saw it gone.
  for (int w : {1, 3}) EXPECT_NE(first_change(r, w, "DEGRADED", 10.0), nullptr) << "truck " << w << ": " << r["mode_changes"].dump();
}
