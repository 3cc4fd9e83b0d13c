// convoyd as a process: start-up errors, the stall guard, signals, and (label realtime)
// the 60 s proof of no allocation and no major page fault after init.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "convoy/comms/cloud_link.hpp"
#include "test_keys.hpp"
#include "convoy/fieldlog/log_file.hpp"

namespace {

struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string tmp(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/convoyd_test_" + std::to_string(getpid()) + "_" + name;
}

// How to start convoyd beyond its arguments.
struct RunOptions {
  double signal_after_s = 0.0;       // > 0: send `sig` this long after start
  int sig = SIGTERM;
  std::vector<std::string> wrapper;  // run convoyd under this program (absolute path first)
  bool no_rtprio = false;            // RLIMIT_RTPRIO 0 (a second way to SCHED_FIFO without root)
  bool sigint_ignored = false;       // SIGINT ignored, as a shell starts a background job
  long file_size_limit = 0;          // > 0: RLIMIT_FSIZE [bytes], SIGXFSZ ignored (a full disk: writes fail with EFBIG)
  std::function<void(pid_t)> after_start;  // called with convoyd's pid, before waiting for it
};

// The value after `flag` in args, or `otherwise`.
std::string arg_of(const std::vector<std::string>& args, const std::string& flag, const std::string& otherwise) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == flag) return args[i + 1];
  }
  return otherwise;
}

// Every run with the DDS link runs with DDS Security, as a truck does: throw-away keys
// for its convoy id, unless the test chose (--security, --no-security, --comms off).
void add_security(std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--security" || a == "--no-security" || a == "off") return;
  }
  const std::string id = arg_of(args, "--convoy-id", "1");
  const int truck = std::stoi(arg_of(args, "--truck", "1"));
  const int size = std::max({2, truck, std::stoi(arg_of(args, "--convoy-size", "1"))});
  const std::string dir = convoy::test::keys_for(tmp("keys-" + id), std::stoull(id), size);
  if (dir.empty()) ADD_FAILURE() << "convoy-keys failed for convoy " << id;
  args.insert(args.end(), {"--security", dir + "/truck-" + std::to_string(truck)});
}

Result run_convoyd(std::vector<std::string> args, const RunOptions& opt = {}) {
  const std::string out = tmp("stdout"), err = tmp("stderr");
  add_security(args);
  args.insert(args.begin(), CONVOYD_PATH);
  args.insert(args.begin(), opt.wrapper.begin(), opt.wrapper.end());
  // The shell sets SIG_IGN, as for a job it starts in the background, and execs convoyd.
  // Not std::signal in the child below: under ThreadSanitizer that call is intercepted
  // and installs TSan's own handler, which exec resets to SIG_DFL.
  if (opt.sigint_ignored) args.insert(args.begin(), {"/bin/sh", "-c", "trap '' INT; exec \"$0\" \"$@\""});
  if (opt.file_size_limit > 0) args.insert(args.begin(), {"/bin/sh", "-c", "trap '' XFSZ; exec \"$0\" \"$@\""});
  const pid_t pid = fork();
  if (pid == 0) {
    const int fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fo, 1);
    dup2(fe, 2);
    if (opt.no_rtprio) {
      const rlimit none{0, 0};
      setrlimit(RLIMIT_RTPRIO, &none);
    }
    if (opt.file_size_limit > 0) {
      const rlimit fsize{static_cast<rlim_t>(opt.file_size_limit), static_cast<rlim_t>(opt.file_size_limit)};
      setrlimit(RLIMIT_FSIZE, &fsize);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (opt.after_start) opt.after_start(pid);
  if (opt.signal_after_s > 0.0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(opt.signal_after_s));
    kill(pid, opt.sig);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string p = tmp(name);
  std::ofstream(p) << text;
  return p;
}

const std::string kConfigDir = CONVOY_CONFIG_DIR;

// config/truck.yaml with `from` replaced by `to`, written as `name`, its controller file
// pointing at the shipped one (it is resolved relative to the truck file).
std::string edited_truck_file(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = slurp(kConfigDir + "/truck.yaml");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const auto cf = text.find("controller_file: controller.yaml");
  EXPECT_NE(cf, std::string::npos);
  if (cf != std::string::npos) text.replace(cf, 32, "controller_file: " + kConfigDir + "/controller.yaml");
  return write_file(name, text);
}

TEST(Convoyd, BadConfigNamesFileLineAndKeyAndNeverArms) {
  const std::string path = edited_truck_file("bad_truck.yaml", "stall_ms: 100.0", "stall_ms: 5000");
  const Result r = run_convoyd({"--config", path, "--hal", "mock", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path + ":14: key 'runtime.stall_ms' = 5000 is out of range; allowed [10, 2000] ms"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("after init"), std::string::npos);  // never reached the run switch
}

// yaml-cpp keeps the first of two equal keys: without the check this truck would arm
// with stall_ms 100 and nobody would know the 99999 below it was never read.
TEST(Convoyd, KeyGivenTwiceInTheTruckFileIsRefusedWithBothLines) {
  // The second key on the next line; the rest of the first line becomes its comment.
  const std::string path =
      edited_truck_file("duplicate_truck.yaml", "stall_ms: 100.0", "stall_ms: 100.0\n  stall_ms: 99999  #");
  const Result r = run_convoyd({"--config", path, "--hal", "mock", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path + ":15: key 'runtime.stall_ms' given twice (first at line 14)"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("after init"), std::string::npos);
}

// A laptop or a unit without CAP_SYS_NICE: every thread, Cyclone's receive thread
// included, falls back to SCHED_OTHER with a warning, and DDS still starts (a priority
// written into the Cyclone XML would make Cyclone refuse to start at all).
TEST(Convoyd, WithoutCapSysNiceEveryThreadRunsSchedOtherAndSaysSo) {
  // As root, drop CAP_SYS_NICE with setpriv; as anyone, drop RLIMIT_RTPRIO.
  std::vector<std::string> wrapper;
  if (geteuid() == 0) {
    const std::string setpriv = "/usr/bin/setpriv";
    if (access(setpriv.c_str(), X_OK) != 0) GTEST_SKIP() << "no " << setpriv;
    wrapper = {setpriv, "--bounding-set", "-sys_nice", "--inh-caps", "-sys_nice"};
  }
  const std::string json = tmp("nocap.json");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "1.5", "--profile-json", json, "--dds-config",
                                kConfigDir + "/dds/mesh.xml", "--domain", "74", "--convoy-id", std::to_string(getpid())},
                               {.signal_after_s = 0.0, .sig = SIGTERM, .wrapper = wrapper, .no_rtprio = true, .sigint_ignored = false, .after_start = {}});
  if (r.exit_code == 127 || r.err.find("setpriv:") != std::string::npos) GTEST_SKIP() << "setpriv refused: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("DDS receive thread: SCHED_FIFO 55 not permitted"), std::string::npos) << r.err;
  const auto j = read_json(json);
  EXPECT_EQ(j["dds_receive_thread"], "SCHED_OTHER");
  for (const auto& t : j["tasks"]) {
    EXPECT_EQ(t["policy"], "SCHED_OTHER") << t["name"];
    if (t["name"] == "control") {
      EXPECT_GT(t["activations"].get<int>(), 10);  // and it ran
    }
  }
}

// The truck file names the backend; --hal overrides it. An unknown name from the file is
// refused with the file and line.
TEST(Convoyd, TheTruckFileChoosesTheHalAndAnUnknownOneIsNamedWithItsLine) {
  Result r = run_convoyd({"--profile", "1", "--comms", "off"});  // no --hal: the file's mock
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("after init"), std::string::npos) << r.out;
  const std::string path = edited_truck_file("unknown_hal_truck.yaml", "hal: mock", "hal: vesc9");
  r = run_convoyd({"--config", path, "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path + ":6: key 'hal' 'vesc9': no such HAL in this build; available: mock, vesc"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("after init"), std::string::npos);  // never armed
  r = run_convoyd({"--config", path, "--hal", "mock", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 0) << r.err;  // --hal overrides the file
}

// The real truck's backend opens its CAN interface first: where there is none (this
// kernel has no SocketCAN at all) convoyd stops at start-up naming it, before arming.
TEST(Convoyd, TheVescBackendWithoutItsCanInterfaceIsAStartupError) {
  const Result r = run_convoyd({"--hal", "vesc", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("start-up failed: CAN interface can0: "), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("after init"), std::string::npos);  // never armed
}

// NaN passes a plain range check and "-1" an unsigned option: numbers are refused as
// text, naming the flag and the range; a config that is not a regular file likewise.
TEST(Convoyd, NonFiniteOrOutOfRangeNumbersAndNonRegularFilesAreRefused) {
  for (const char* v : {"nan", "inf", "1e10", "-3", "5x"}) {
    const Result r = run_convoyd({"--hal", "mock", "--profile", v, "--comms", "off"});
    EXPECT_EQ(r.exit_code, 2) << v;
    EXPECT_NE(r.err.find(std::string("--profile: '") + v + "' is not a finite number in [0, 86400] s"),
              std::string::npos)
        << r.err;
  }
  Result r = run_convoyd({"--hal", "mock", "--seed", "-1", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--seed: '-1' is not a whole number"), std::string::npos) << r.err;
  r = run_convoyd({"--config", "/dev/zero", "--hal", "mock", "--profile", "1", "--comms", "off"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/dev/zero: truck config is not a regular file"), std::string::npos) << r.err;
}

TEST(Convoyd, MissingFilesAndUnknownHalAreStartupErrors) {
  Result r = run_convoyd({"--config", "/nonexistent/truck.yaml", "--hal", "mock"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/truck.yaml: cannot open truck config"), std::string::npos) << r.err;
  r = run_convoyd({"--hal", "mock", "--scenario", "/nonexistent/s.yaml"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/s.yaml"), std::string::npos) << r.err;
  r = run_convoyd({"--hal", "socketcan"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--hal 'socketcan': no such HAL in this build"), std::string::npos) << r.err;
  r = run_convoyd({"--hal", "mock", "--inject-stall", "soon"});
  EXPECT_EQ(r.exit_code, 2);
  r = run_convoyd({"--hal", "mock", "--truck", "3", "--convoy-size", "2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("truck 3 is beyond the convoy size 2"), std::string::npos) << r.err;
  r = run_convoyd({"--hal", "mock", "--dds-config", "/nonexistent/dds.xml"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/dds.xml: cannot open the DDS configuration"), std::string::npos) << r.err;
  // Cyclone would take these silently and fall back to its defaults (not loopback).
  r = run_convoyd({"--hal", "mock", "--dds-config", "/tmp"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/tmp: the DDS configuration is not a regular file"), std::string::npos) << r.err;
  const std::string empty = write_file("empty_dds.xml", "");
  r = run_convoyd({"--hal", "mock", "--dds-config", empty});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(empty + ": the DDS configuration is empty"), std::string::npos) << r.err;
}

TEST(Convoyd, StallGuardStopsTheTruckWhenControlHangs) {
  const std::string json = tmp("stall.json");
  const Result r =
      run_convoyd({"--hal", "mock", "--profile", "4", "--inject-stall", "2:400", "--profile-json", json, "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(json);
  EXPECT_NE(j["guard_trip"], "none");
  ASSERT_TRUE(j["guard_trip_s"].is_number());
  // N = 3 deadlines at 20 ms: the guard acts within ~100 ms of the hang, long before it ends.
  EXPECT_GT(j["guard_trip_s"].get<double>(), 2.0);
  EXPECT_LT(j["guard_trip_s"].get<double>(), 2.2);
  EXPECT_EQ(j["final_mode"], "SAFE_STOP");
  bool stopped_by_guard = false;
  for (const auto& m : j["mode_changes"]) stopped_by_guard |= m["to"] == "SAFE_STOP" && m["reason"] == "stall_guard";
  EXPECT_TRUE(stopped_by_guard);
  // The truck was driving at ~6 m/s at 2 s; 2 s of 3 m/s^2 braking later it stands.
  EXPECT_LT(j["vehicle"]["speed"].get<double>(), 0.3);
  for (const auto& t : j["tasks"]) {
    if (t["name"] == "control") {
      EXPECT_GE(t["missed_deadlines"].get<int>(), 3);
    }
  }
}

// The mock's simulated VESC takes the bus off at 2 s for 0.5 s. The real driver loses the
// link (no frame crosses, the bus reports bus-off), the truck latches SAFE_STOP with reason
// hal_link_lost and stops once commands reach the VESC again; the driver gets the link
// back by itself after the restart, and nothing on the real-time path allocated.
TEST(Convoyd, InjectedBusOffStopsTheTruckAndTheDriverRecovers) {
  const std::string json = tmp("bus_off.json");
  const Result r = run_convoyd(
      {"--hal", "mock", "--profile", "6", "--inject-bus-off", "2:500", "--profile-json", json, "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(json);
  bool link_stop = false;
  for (const auto& m : j["mode_changes"]) {
    if (m["to"] == "SAFE_STOP" && m["reason"] == "hal_link_lost") {
      link_stop = true;
      EXPECT_GT(m["t"].get<double>(), 2.0);
      EXPECT_LT(m["t"].get<double>(), 2.2);
    }
  }
  EXPECT_TRUE(link_stop) << j["mode_changes"].dump();
  EXPECT_EQ(j["final_mode"], "SAFE_STOP");  // latched: an operator resets it
  EXPECT_EQ(j["vehicle"]["link_lost"].get<double>(), 1.0);  // lost once, back by itself
  EXPECT_GT(j["vehicle"]["brake_commands"].get<double>(), 0.0);
  EXPECT_LT(j["vehicle"]["speed"].get<double>(), 0.3);
  EXPECT_EQ(j["nonfinite_commands"].get<int>(), 0);
  if (j["rt_allocations_after_init"].is_number()) {
    EXPECT_EQ(j["rt_allocations_after_init"].get<int>(), 0);
  }
}

// convoyd stopped whole (SIGSTOP: a stalled computer) at 6 m/s for 2 s, then continued.
// Meanwhile its VESC holds the last setpoint for its command timeout (100 ms) and brakes
// to a stand, and the mock's world drives exactly that once it catches up. After the
// SIGCONT the stall guard latches SAFE_STOP, and the controlled stop must not drive the
// standing truck off again: it used to ramp down from the 6 m/s read before the stall
// and took the truck back up to 3-4 m/s.
TEST(Convoyd, AStalledTruckStandsAfterItsVescTimeoutAndStaysStandingOnResume) {
  const std::string csv = tmp("stalled.csv"), json = tmp("stalled.json");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "9", "--comms", "off", "--log", csv, "--profile-json", json},
                               {.signal_after_s = 0.0, .sig = SIGTERM, .wrapper = {}, .no_rtprio = false,
                                .sigint_ignored = false, .after_start = [](pid_t pid) {
                                  std::this_thread::sleep_for(std::chrono::seconds(5));
                                  kill(pid, SIGSTOP);
                                  std::this_thread::sleep_for(std::chrono::seconds(2));
                                  kill(pid, SIGCONT);
                                }});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The log: t,mode,reason,...,px,py,yaw,v (columns 0, 1, 6, 7, 9); no row while stopped.
  struct Row {
    double t, px, py, v;
    std::string mode;
  };
  std::vector<Row> rows;
  std::istringstream in(slurp(csv));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 10) continue;
    rows.push_back({std::atof(f[0].c_str()), std::atof(f[6].c_str()), std::atof(f[7].c_str()), std::atof(f[9].c_str()), f[1]});
  }
  std::size_t resume = 0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (rows[k].t - rows[k - 1].t > 1.0) resume = k;
  }
  ASSERT_GT(resume, 0u) << "no stall in the log";
  const Row& before = rows[resume - 1];
  EXPECT_GT(before.v, 5.0);  // at speed when stopped
  // The first row after the resume still holds the last reading from before; from the
  // next one on the world has caught up: standing where the VESC's timeout braked it.
  ASSERT_GT(rows.size(), resume + 10);
  const Row& caught_up = rows[resume + 5];
  EXPECT_LT(caught_up.v, 0.5);
  const double coasted = before.v * 0.1 + before.v * before.v / (2.0 * 6.0);  // 100 ms, then 6 m/s^2
  EXPECT_NEAR(std::hypot(caught_up.px - before.px, caught_up.py - before.py), coasted, 0.6);
  double top = 0.0;
  for (std::size_t k = resume + 5; k < rows.size(); ++k) {
    top = std::max(top, rows[k].v);
    EXPECT_EQ(rows[k].mode, "SAFE_STOP") << rows[k].t;
  }
  EXPECT_LT(top, 0.5) << "the controlled stop drove the standing truck off";
  const auto j = read_json(json);
  EXPECT_EQ(j["final_mode"], "SAFE_STOP");
  EXPECT_EQ(j["guard_trip"], "missed_deadlines");
}

// The mock's bus, recorded as candump -l, decodes with convoy-can: our SET_RPM and servo
// commands, the VESC's STATUS and STATUS_5, and the bus-off and restart error frames.
// (The brake commands of the lost link never cross: the bus is off while they are sent.)
TEST(Convoyd, TheMockBusRecordedAsCandumpDecodesWithConvoyCan) {
  const std::string capture = tmp("mock_bus.log"), decoded = tmp("mock_bus.jsonl");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "3", "--can-capture", capture, "--inject-bus-off",
                                "1.5:200", "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string cmd = std::string(CONVOY_CAN_PATH) + " decode " + capture + " --json >" + decoded + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "every captured line must be a frame";
  std::map<std::string, int> packets;
  std::istringstream in(slurp(decoded));
  for (std::string line; std::getline(in, line);) {
    const auto f = nlohmann::json::parse(line);
    packets[f.contains("packet") ? f["packet"].get<std::string>() : f["status"].get<std::string>()]++;
    if (f.value("packet", "") == "SET_RPM") {
      EXPECT_GE(f["erpm"].get<double>(), 0.0);
    }
    if (f.value("packet", "") == "PROCESS_SHORT_BUFFER") {
      EXPECT_GE(f["servo"].get<double>(), 0.1);
      EXPECT_LE(f["servo"].get<double>(), 0.9);
    }
  }
  // 3 s at 200 Hz commands and 50 Hz status, less the 0.2 s the bus was off.
  EXPECT_GT(packets["SET_RPM"], 400) << slurp(decoded).substr(0, 400);
  EXPECT_GT(packets["PROCESS_SHORT_BUFFER"], 400);
  EXPECT_GT(packets["STATUS"], 100);
  EXPECT_GT(packets["STATUS_5"], 100);
  EXPECT_EQ(packets["ERROR_FRAME"] + packets["error"], 2);  // bus-off, then restarted
}

void expect_clean_signal_stop(int sig, const char* name, bool sigint_ignored = false) {
  const std::string json = tmp(std::string(name) + ".json");
  // With the DDS link up (loopback only), so shutdown also tears down Cyclone cleanly.
  const std::string domain = sig == SIGINT ? (sigint_ignored ? "60" : "61") : "62";
  const Result r = run_convoyd({"--hal", "mock", "--profile-json", json, "--dds-config", kConfigDir + "/dds/loopback.xml",
                                "--domain", domain},
                               {.signal_after_s = 2.0, .sig = sig, .wrapper = {}, .no_rtprio = false, .sigint_ignored = sigint_ignored, .after_start = {}});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(std::string("stopped by ") + name), std::string::npos) << r.out;
  const auto j = read_json(json);
  EXPECT_EQ(j["stop_signal"], name);
  EXPECT_GT(j["shutdown_stop_commands"].get<int>(), 0);
  EXPECT_EQ(j["vehicle"]["last_command_speed"].get<double>(), 0.0);  // the stop reached the motor
  EXPECT_EQ(j["nonfinite_commands"].get<int>(), 0);
}

TEST(Convoyd, SigtermStopsTheActuatorsAndExitsZero) { expect_clean_signal_stop(SIGTERM, "SIGTERM"); }
TEST(Convoyd, SigintStopsTheActuatorsAndExitsZero) { expect_clean_signal_stop(SIGINT, "SIGINT"); }
// `convoyd ... &` in a script starts it with SIGINT ignored. A handler-based design would
// then never see SIGINT; taking it blocked with sigtimedwait must (Linux queues blocked
// signals even when ignored).
TEST(Convoyd, SigintStopsItEvenWhenStartedWithSigintIgnored) {
  expect_clean_signal_stop(SIGINT, "SIGINT", true);
}

// Whether `pid`'s main thread has `sig` blocked (SigBlk in /proc/PID/status).
// Only once `pid` runs convoyd itself: before, it is the forked child of this test or a
// wrapper, whose mask says nothing (a TSan-built child blocks signals around the fork).
bool signal_blocked(pid_t pid, int sig) {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/" + std::to_string(pid) + "/exe", ec);
  if (ec || !std::filesystem::equivalent(exe, CONVOYD_PATH, ec) || ec) return false;
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("SigBlk:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1U;
  }
  return false;
}

// A stop asked for while convoyd is still starting up ends it at once, before anything is
// commanded: a slow or hung start (a device that does not answer, here held by
// --inject-slow-start after the HAL is configured) must not need SIGKILL. Started with
// SIGINT ignored too, as a shell starts a background job: the signal stays blocked and is
// taken synchronously, so it is not lost. The simulated CAN bus is recorded: no frame of
// the driver may be on it.
void expect_start_up_interrupted(int sig, const char* name, bool sigint_ignored) {
  const std::string json = tmp(std::string("startup_") + name + ".json"), capture = tmp(std::string("startup_") + name + ".log");
  unlink(capture.c_str());
  bool blocked_in_start_up = false;
  RunOptions opt;
  opt.sigint_ignored = sigint_ignored;
  std::chrono::steady_clock::time_point signalled;
  opt.after_start = [&](pid_t pid) {
    for (int k = 0; k < 500 && !blocked_in_start_up; ++k) {
      blocked_in_start_up = signal_blocked(pid, sig);
      if (!blocked_in_start_up) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // well into the slow step
    signalled = std::chrono::steady_clock::now();
    kill(pid, sig);
  };
  const Result r = run_convoyd({"--hal", "mock", "--profile", "30", "--profile-json", json, "--inject-slow-start", "60000",
                                "--can-capture", capture, "--dds-config", kConfigDir + "/dds/loopback.xml", "--domain",
                                sig == SIGINT ? "65" : "66"},
                               opt);
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  EXPECT_TRUE(blocked_in_start_up) << name << " was not blocked while convoyd was starting up";
  EXPECT_EQ(r.exit_code, 128 + sig) << r.err;
  EXPECT_NE(r.err.find(std::string("start-up interrupted by ") + name + "; nothing was commanded"), std::string::npos)
      << r.err;
  EXPECT_LT(took_s, 20.0) << "the slow start ran on after the signal";  // generous: only "not the whole 60 s"
  EXPECT_NE(access(capture.c_str(), F_OK), -1) << "the HAL was not configured before the signal";
  EXPECT_EQ(slurp(capture), "") << "something reached the CAN bus";
  EXPECT_EQ(access(json.c_str(), F_OK), -1) << "an interrupted start wrote a run report";
  unlink(capture.c_str());
}

TEST(Convoyd, SigtermDuringAHungStartUpEndsItHavingCommandedNothing) {
  expect_start_up_interrupted(SIGTERM, "SIGTERM", false);
}
TEST(Convoyd, SigintDuringStartUpIsNotLostWhenStartedWithSigintIgnored) {
  expect_start_up_interrupted(SIGINT, "SIGINT", true);
}

// Outputs are checked when convoyd starts, not found unwritable after the whole run.
TEST(Convoyd, UnwritableOutputsAreRefusedAtStart) {
  Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "30", "--profile-json", "/nonexistent/x.json"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--profile-json: cannot write '/nonexistent/x.json': No such file or directory"), std::string::npos)
      << r.err;
  r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "30", "--log", "/tmp"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--log: '/tmp' is a directory"), std::string::npos) << r.err;
  const std::string fifo = tmp("nobody_reads.fifo");
  unlink(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "30", "--log", fifo});
  unlink(fifo.c_str());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--log: '" + fifo + "' is a FIFO that no process reads"), std::string::npos) << r.err;
  r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "30", "--can-capture", "/proc/nope/bus.log"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--can-capture: cannot write '/proc/nope/bus.log'"), std::string::npos) << r.err;
}

// The counter must catch an allocation made on the real-time path, end to end.
TEST(ConvoydRealtime, CounterCatchesADeliberateAllocationInTheControlTask) {
  const std::string json = tmp("alloc.json");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "2", "--inject-alloc", "1", "--profile-json", json, "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(json);
  if (j["allocations_after_init"].is_null()) GTEST_SKIP() << "allocations are not counted in sanitizer builds";
  EXPECT_TRUE(j["alloc_counter_self_test"].get<bool>());
  EXPECT_GE(j["allocations_after_init"].get<int>(), 1);
  EXPECT_GE(j["allocations_by_task"]["control"].get<int>(), 1);  // and pinned on the right task
}

TEST(ConvoydRealtime, SixtySecondsWithoutAllocationOrMajorPageFault) {
  const std::string json = tmp("soak.json"), log = tmp("soak.mcap");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "60", "--profile-json", json, "--log", log, "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(json);
  if (j["allocations_after_init"].is_null()) GTEST_SKIP() << "allocations are not counted in sanitizer builds";
  EXPECT_TRUE(j["alloc_counter_self_test"].get<bool>());
  // Without DDS (which allocates inside Cyclone on its own threads) the whole process
  // allocates nothing after init; the real-time tasks never do (see the launch tests).
  EXPECT_EQ(j["allocations_after_init"].get<int>(), 0);
  EXPECT_EQ(j["rt_allocations_after_init"].get<int>(), 0);
  EXPECT_EQ(j["major_faults_after_init"].get<int>(), 0);
  EXPECT_EQ(j["log_dropped"].get<int>(), 0);
  EXPECT_EQ(j["guard_trip"], "none");
  // Every control period reached the field log (the logger task encoding and writing
  // MCAP all along, and still nothing allocated): 60 s at 50 Hz, none missing.
  const convoy::fieldlog::LogFile f = convoy::fieldlog::read_log(log);
  EXPECT_TRUE(f.read.complete) << f.read.problem;
  EXPECT_GE(f.periods.size(), 3000u);
  for (std::size_t k = 0; k < f.periods.size(); ++k) ASSERT_EQ(f.periods[k].period, k);
  EXPECT_EQ(j["log"]["dropped"].get<int>(), 0);
  EXPECT_FALSE(j["log"]["failed"].get<bool>());
}

// Perception in the process: the mock HAL's simulated VLP-16 sends real 1206-byte packets
// to the real driver on loopback; the perception task turns them into revolutions, masks,
// the grid and the check, with nothing allocated.
TEST(ConvoydPerception, TheSimulatedLidarsPacketsBecomeScansWithNothingMalformedOrAllocated) {
  const std::string json = tmp("perception.json");
  const Result r = run_convoyd({"--hal", "mock", "--profile", "3", "--profile-json", json, "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("perception: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nperception "), std::string::npos) << "the task's row in the timing table\n" << r.out;
  const auto j = read_json(json);
  const auto& pj = j["perception"];
  const auto& lidar = pj["lidar"];
  // 10 Hz for about 3 s: the first, partial revolution is not published.
  EXPECT_GE(lidar["scans"].get<int>(), 15) << pj.dump(2);  // ~29 on an idle host
  EXPECT_GE(lidar["packets"].get<int>(), 15 * 75);  // a revolution is 75 packets of 24 firing sequences
  EXPECT_EQ(lidar["malformed"].get<int>(), 0);
  // A world thread the host held up more than 100 ms replays those steps without the LiDAR.
  if (j["vehicle"]["lidar_steps_skipped"].get<double>() == 0.0) {
    EXPECT_EQ(lidar["packets_lost"].get<int>(), 0);
  }
  EXPECT_GE(pj["scans_processed"].get<int>(), 15);
  EXPECT_GT(pj["points_in"].get<long>(), 25L * 10000);  // the floor around the truck, out to 100 m
  EXPECT_EQ(pj["points_kept"].get<long>(), pj["points_in"].get<long>());  // a lone truck masks nothing
  EXPECT_EQ(pj["non_finite_points"].get<int>(), 0);
  EXPECT_EQ(pj["overflow_points"].get<int>(), 0);
  EXPECT_GT(pj["grid_seq_taken_by_control"].get<int>(), 0);  // control took the grids
  if (!j["rt_allocations_after_init"].is_null()) {
    EXPECT_EQ(j["allocations_by_task"]["perception"].get<int>(), 0);
    EXPECT_EQ(j["allocations_after_init"].get<int>(), 0);  // comms off: nothing allocates at all
  }
}

// The masked cloud on DDS under ROS 2's names, taken by a ROS-style subscriber in this
// process: sensor_msgs/PointCloud2 on rt/<perception.cloud_topic>, stamped with the
// realtime clock, in the estimator's domain (devices.odometry_domain).
TEST(ConvoydPerception, TheMaskedCloudReachesARos2SubscriberAsPointCloud2) {
  const std::string domain = std::to_string(200 + getpid() % 30);
  const std::string topic = "convoyd_test_" + std::to_string(getpid()) + "/points";
  std::string cfg = edited_truck_file("cloud_truck.yaml", "odometry_domain: 0", "odometry_domain: " + domain);
  std::string text = slurp(cfg);
  text.replace(text.find("cloud_topic: convoy/points_masked"), 33, "cloud_topic: " + topic);
  cfg = write_file("cloud_truck.yaml", text);
  convoy::comms::PointCloudReaderConfig rc;
  rc.domain = static_cast<std::uint32_t>(std::stoi(domain));
  rc.config_uri = "file://" + kConfigDir + "/dds/loopback.xml";
  rc.topic = topic;
  convoy::comms::PointCloudReader reader(rc);
  std::vector<convoy::comms::RosPointCloud> clouds;
  std::atomic<bool> done{false};
  std::thread taker([&] {
    while (!done.load()) {
      auto got = reader.take(0.1);
      for (auto& c : got) clouds.push_back(std::move(c));
    }
  });
  const std::int64_t before_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch()).count();
  // The convoy on a domain of its own: DDS Security secures a domain for the whole process.
  const std::string convoy_domain = std::to_string(std::stoi(domain) + 1);
  const Result r = run_convoyd({"--config", cfg, "--hal", "mock", "--profile", "3", "--dds-config",
                                kConfigDir + "/dds/loopback.xml", "--domain", convoy_domain, "--convoy-id",
                                std::to_string(getpid())});
  done = true;
  taker.join();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_GE(clouds.size(), 10u) << r.out;
  const auto& c = clouds.back();
  EXPECT_EQ(c.frame_id, "lidar");
  EXPECT_EQ(c.height, 1u);
  EXPECT_GT(c.width, 10000u);
  EXPECT_EQ(c.point_step, 24u);
  EXPECT_EQ(c.data.size(), static_cast<std::size_t>(c.width) * 24u);
  ASSERT_EQ(c.fields.size(), 6u);
  EXPECT_EQ(c.fields[4].name, "ring");
  const std::int64_t stamp_ns = static_cast<std::int64_t>(c.stamp_sec) * 1'000'000'000 + c.stamp_nanosec;
  EXPECT_GT(stamp_ns, before_ns);  // the scan's time on the realtime clock, during the run
  EXPECT_LT(stamp_ns, before_ns + 10'000'000'000);
}

// The LiDAR check across processes: truck 1 of a two-truck convoy, and a phantom truck 2
// (tests/support/phantom_truck.cpp) that exists only as well-formed states 3 m behind it.
// Every message passes the neighbour table; truck 1's LiDAR sees nobody there, distrusts
// its follower after perception.untrust_after_scans scans and degrades. With perception
// off the phantom is believed: truck 1 drives on in CONVOY.
nlohmann::json run_with_phantom(const std::string& name, bool perception_on) {
  // Its own convoy id (even with perception, odd without), so two such tests running at
  // once on one domain never hear each other's trucks.
  const std::string domain = std::to_string(200 + getpid() % 30);
  const std::string id = std::to_string(2 * static_cast<long>(getpid()) + (perception_on ? 0 : 1));
  const std::string json = tmp(name + ".json");
  const std::string cfg = perception_on ? kConfigDir + "/truck.yaml"
                                        : edited_truck_file(name + ".yaml", "  enabled: 1 ", "  enabled: 0 ");
  // The phantom holds truck 2's credentials (a truck that lies): DDS Security lets it in,
  // and only the LiDAR can tell.
  const std::string keys = convoy::test::make_keys(tmp("keys-" + id), std::stoull(id), 2);
  EXPECT_FALSE(keys.empty());
  const pid_t phantom = fork();
  if (phantom == 0) {
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    std::vector<std::string> args = {PHANTOM_TRUCK_PATH, "--domain", domain, "--dds-config",
                                     kConfigDir + "/dds/loopback.xml", "--convoy-id", id, "--truck", "2",
                                     "--convoy-size", "2", "--behind", "3", "--duration", "7.5",
                                     "--security", keys + "/truck-2"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const Result r = run_convoyd({"--config", cfg, "--hal", "mock", "--truck", "1", "--convoy-size", "2", "--profile",
                                "6", "--profile-json", json, "--dds-config", kConfigDir + "/dds/loopback.xml",
                                "--domain", domain, "--convoy-id", id});
  int status = 0;
  waitpid(phantom, &status, 0);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "phantom_truck";
  return read_json(json);
}

const nlohmann::json* first_mode_change(const nlohmann::json& j, const std::string& to) {
  for (const auto& m : j["mode_changes"]) {
    if (m["to"] == to) return &m;
  }
  return nullptr;
}

// The first mode change for `reason`. The phantom is a plain sleeping process: on a loaded
// host it can miss the link's 60 ms deadline now and then, and the truck then counts its
// follower lost for a period (`follower_lost`, recovered at once), which says nothing
// about the LiDAR.
const nlohmann::json* first_reason(const nlohmann::json& j, const std::string& reason) {
  for (const auto& m : j["mode_changes"]) {
    if (m["reason"] == reason) return &m;
  }
  return nullptr;
}

TEST(ConvoydPerception, APhantomFollowerThatPassesEveryMessageCheckIsCaughtByTheLidar) {
  const auto j = run_with_phantom("phantom_on", true);
  // The phantom's messages were all taken: nothing in them is wrong (but the first
  // few, before its clock was known).
  int rejected = 0;
  for (const auto& [reason, n] : j["rejected"].items()) rejected += reason == "clock_unknown" ? 0 : n.get<int>();
  EXPECT_EQ(rejected, 0) << j["rejected"].dump();
  EXPECT_LE(j["rejected"]["clock_unknown"].get<int>(), 60) << "start-up took long";
  const auto* convoy = first_mode_change(j, "CONVOY");
  const auto* degraded = first_reason(j, "follower_untrusted");
  ASSERT_NE(convoy, nullptr) << j["mode_changes"].dump();  // the phantom was heard: it looked real
  ASSERT_NE(degraded, nullptr) << j["mode_changes"].dump();
  EXPECT_EQ((*degraded)["to"], "DEGRADED");
  // N = 3 scans at 10 Hz, plus the partial first one: 0.4 s on an idle host; the bound
  // leaves room for a loaded one.
  EXPECT_LT((*degraded)["t"].get<double>() - (*convoy)["t"].get<double>(), 3.0) << j["mode_changes"].dump();
  const auto& f = j["perception"]["neighbours"]["follower"];
  EXPECT_GE(f["disagrees"].get<int>(), 3) << f.dump();
  EXPECT_EQ(f["agrees"].get<int>(), 0) << f.dump();
  EXPECT_TRUE(f["untrusted"].get<bool>());
}

TEST(ConvoydPerception, WithoutTheLidarThePhantomFollowerIsBelieved) {
  const auto j = run_with_phantom("phantom_off", false);
  EXPECT_FALSE(j.contains("perception"));
  ASSERT_NE(first_mode_change(j, "CONVOY"), nullptr) << j["mode_changes"].dump();
  EXPECT_EQ(first_reason(j, "follower_untrusted"), nullptr) << j["mode_changes"].dump();
  // ...and it stayed in CONVOY (or came back to it) until the stop.
  const auto& changes = j["mode_changes"];
  ASSERT_GE(changes.size(), 2u);
  EXPECT_EQ(changes[changes.size() - 2]["to"], "CONVOY") << changes.dump();
}

}  // namespace

// Algorithm 1 in the real process: the mock HAL's simulated VLP-16 sends real packets of
// the blocked column room, perception builds the grid, and the control task's truck
// drives round the crate and the column on its path (one truck, 12 s: the first crate at
// 28 m and the column at 8.5 m up the right-hand side), without a collision, entering and
// leaving PLANNER, and with nothing allocated on the real-time path while it did.
TEST(ConvoydPlanner, TheTruckDrivesRoundTheObstaclesOnItsPathInTheBlockedColumnRoom) {
  const std::string json = tmp("planner.json");
  const Result r = run_convoyd({"--hal", "mock", "--scenario", kConfigDir + "/scenarios/column_room_blocked.yaml",
                                "--truck", "1", "--convoy-size", "1", "--profile", "12", "--profile-json", json,
                                "--comms", "off"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = read_json(json);
  EXPECT_EQ(j["vehicle"]["collisions"].get<double>(), 0.0) << r.out;
  ASSERT_TRUE(j["planner"].is_object()) << r.out;
  EXPECT_TRUE(j["planner"]["enabled"].get<bool>());
  EXPECT_GT(j["planner"]["planner_s"].get<double>(), 0.3) << j["planner"].dump();
  EXPECT_GE(j["planner"]["planner_switches"].get<int>(), 1);
  EXPECT_GT(j["planner"]["periods_checked"].get<int>(), 400);  // a grid nearly every period
  bool entered = false, left = false;
  for (const auto& m : j["mode_changes"]) {
    entered |= m["to"] == "PLANNER" && m["reason"] == "path_blocked";
    left |= m["from"] == "PLANNER" && m["to"] == "CONVOY" && m["reason"] == "path_free";
  }
  EXPECT_TRUE(entered) << j["mode_changes"].dump();
  EXPECT_TRUE(left) << j["mode_changes"].dump();
  if (j["rt_allocations_after_init"].is_number()) {
    EXPECT_EQ(j["rt_allocations_after_init"].get<int>(), 0);
  }
}
// --- the field log --------------------------------------------------------------------

// SIGKILL after 5 s (a watchdog kill, an operator's kill -9): the log holds at least the
// first 4 s, readable up to its last complete record, with the config files it started with.
TEST(ConvoydLog, ASigkilledTruckLeavesItsLogReadableUpToTheLastSecond) {
  const std::string log = tmp("killed.mcap");
  std::filesystem::remove(log);
  RunOptions kill_at_5s;
  std::int64_t killed_real_ns = 0;
  kill_at_5s.after_start = [&](pid_t pid) {
    // 5 s after the log was opened (init's last step), however long start-up took before.
    for (int k = 0; k < 200 && !std::filesystem::exists(log); ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::this_thread::sleep_for(std::chrono::seconds(5));
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    killed_real_ns = now.tv_sec * 1'000'000'000LL + now.tv_nsec;
    kill(pid, SIGKILL);
  };
  const Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "60", "--log", log}, kill_at_5s);
  ASSERT_EQ(r.exit_code, 128 + SIGKILL) << r.err;
  const convoy::fieldlog::LogFile f = convoy::fieldlog::read_log(log);
  EXPECT_TRUE(f.read.truncated) << "killed: no footer";
  EXPECT_FALSE(f.read.complete);
  ASSERT_FALSE(f.periods.empty());
  const double span = f.periods.back().t - f.periods.front().t;
  EXPECT_GE(span, 4.0) << f.periods.size() << " periods; " << f.read.problem;
  // At most the last second is lost, however long the start took.
  EXPECT_GE(f.periods.back().t_real_ns, killed_real_ns - 1'000'000'000) << f.read.problem;
  for (std::size_t k = 0; k < f.periods.size(); ++k) ASSERT_EQ(f.periods[k].period, k) << "every period, in order";
  EXPECT_GE(f.grids.size(), 35u);  // 10 Hz LiDAR
  std::size_t can_rx = 0;
  for (const auto& c : f.can) can_rx += c.rx;
  EXPECT_GT(can_rx, 100u) << "the simulated VESC's status frames";
  EXPECT_GT(f.can.size() - can_rx, 100u) << "our commands";
  EXPECT_FALSE(f.profiles.empty());
  EXPECT_EQ(f.config.count("truck.yaml"), 1u);
  EXPECT_NE(f.config.at("controller.yaml").find("q_traj"), std::string::npos);
  EXPECT_EQ(convoy::fieldlog::run_value(f, "truck_index"), "1");
  EXPECT_EQ(f.decode_errors, 0u) << f.first_decode_error;
}

namespace {

nlohmann::json run_replay(const std::vector<std::string>& args, int& exit_code) {
  std::string cmd = CONVOY_LOG_PATH;
  for (const auto& a : args) cmd += " '" + a + "'";
  const std::string out = tmp("replay.json");
  exit_code = WEXITSTATUS(std::system((cmd + " > " + out).c_str()));
  std::ifstream f(out);
  return nlohmann::json::parse(f);
}

}  // namespace

// Replay: the recorded inputs through the same truck step give the recorded commands bit
// for bit; with one gain changed, the first period whose solve it enters differs.
TEST(ConvoydLog, ReplayOfA20SecondRunIsBitForBitAndAChangedGainShowsWhereItActs) {
  const std::string log = tmp("replay.mcap");
  const Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "20", "--log", log});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int code = -1;
  const nlohmann::json same = run_replay({"replay", log, "--json"}, code);
  EXPECT_EQ(code, 0) << same.dump(2);
  EXPECT_GE(same["records"].get<int>(), 900);  // 20 s at 50 Hz, less what a loaded host skips
  EXPECT_EQ(same["mismatches"].get<int>(), 0);
  EXPECT_TRUE(same["first_mismatch"].is_null());
  EXPECT_EQ(same["gaps"].get<int>(), 0);
  EXPECT_EQ(same["missing_grids"].get<int>(), 0);

  const convoy::fieldlog::LogFile f = convoy::fieldlog::read_log(log);
  std::uint64_t first_solve = 0, first_stop = 0;
  while (first_solve < f.periods.size() && f.periods[first_solve].iterations == 0) ++first_solve;
  while (first_stop < f.periods.size() && !f.periods[first_stop].stop_request) ++first_stop;
  ASSERT_LT(first_solve, f.periods.size());
  ASSERT_LT(first_stop, f.periods.size()) << "the run ends with convoyd's stop";

  // The acceleration weight of R: it changes the solves, and nothing before the first.
  std::string ctl = slurp(kConfigDir + "/controller.yaml");
  const auto at = ctl.find("r: [0.1, 40.0]");
  ASSERT_NE(at, std::string::npos);
  ctl.replace(at, 14, "r: [0.2, 40.0]");
  const std::string changed = write_file("changed_controller.yaml", ctl);
  nlohmann::json diff = run_replay({"replay", log, "--json", "--controller", changed}, code);
  EXPECT_EQ(code, 1);
  EXPECT_GT(diff["mismatches"].get<int>(), 100) << diff.dump(2);
  ASSERT_FALSE(diff["first_mismatch"].is_null());
  EXPECT_GE(diff["first_mismatch"]["period"].get<std::uint64_t>(), first_solve) << diff.dump(2);

  // The controlled stop's deceleration (truck file): it acts from the period the stop was
  // asked for, exactly, and on nothing before.
  const std::string truck = edited_truck_file("changed_truck.yaml", "stop_decel: 3.0", "stop_decel: 4.0");
  diff = run_replay({"replay", log, "--json", "--truck-config", truck}, code);
  EXPECT_EQ(code, 1);
  ASSERT_FALSE(diff["first_mismatch"].is_null()) << diff.dump(2);
  EXPECT_EQ(diff["first_mismatch"]["period"].get<std::uint64_t>(), first_stop) << diff.dump(2);
  EXPECT_GE(diff["mismatches"].get<int>(), 5) << "the stop lasts runtime.shutdown_stop_s (0.2 s)";
}

// A full disk (here a file size limit: writes fail with EFBIG): the log stops, says why,
// and the truck drives its mission to the end as without a log.
TEST(ConvoydLog, AFullDiskStopsTheLogAndTheTruckDrivesOn) {
  const std::string log = tmp("full.mcap"), json = tmp("full.json");
  RunOptions full_disk;
  full_disk.file_size_limit = 300'000;
  const Result r =
      run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "6", "--log", log, "--profile-json", json}, full_disk);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("field log stopped, the truck drives on"), std::string::npos) << r.err;
  const auto j = read_json(json);
  EXPECT_TRUE(j["log"]["failed"].get<bool>());
  EXPECT_NE(j["log"]["error"].get<std::string>().find("File too large"), std::string::npos) << j["log"].dump();
  EXPECT_EQ(j["guard_trip"], "none");
  EXPECT_GT(j["vehicle"]["speed"].get<double>(), 2.0) << "still driving at the end";
  // What was written before the failure is still a readable log.
  const convoy::fieldlog::LogFile f = convoy::fieldlog::read_log(log);
  EXPECT_GT(f.periods.size(), 50u);
  EXPECT_LE(std::filesystem::file_size(log), 300'000u);
}

// The log's name says its format; anything else is refused at start, naming both.
TEST(ConvoydLog, ALogNamedNeitherMcapNorCsvIsRefused) {
  const Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "1", "--log", tmp("run.txt")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("name it FILE.mcap"), std::string::npos) << r.err;
}


// A rotated log replays from all its files, in their order whatever the command line's,
// and a missing file is named, not replayed around.
TEST(ConvoydLog, ARotatedLogReplaysAcrossItsFilesAndAMissingOneIsRefused) {
  const std::string dir = tmp("rotated");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string truck = edited_truck_file("rotating_truck.yaml", "rotate_s: 3600.0", "rotate_s: 2.0");
  const std::string log = dir + "/r.mcap";
  const Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "7", "--config", truck, "--log", log});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> files;
  for (int k = 0; std::filesystem::exists(k == 0 ? log : dir + "/r." + std::to_string(k) + ".mcap"); ++k) {
    files.push_back(k == 0 ? log : dir + "/r." + std::to_string(k) + ".mcap");
  }
  ASSERT_GE(files.size(), 3u) << "7 s in files of 2 s";
  std::size_t periods = 0;
  for (const auto& f : files) periods += convoy::fieldlog::read_log(f).periods.size();
  std::vector<std::string> args{"replay"};
  args.insert(args.end(), files.rbegin(), files.rend());  // backwards on purpose
  args.push_back("--json");
  int code = -1;
  const nlohmann::json j = run_replay(args, code);
  EXPECT_EQ(code, 0) << j.dump(2);
  EXPECT_EQ(j["records"].get<std::size_t>(), periods);
  EXPECT_EQ(j["mismatches"].get<int>(), 0);
  EXPECT_EQ(j["gaps"].get<int>(), 0);

  std::string cmd = std::string(CONVOY_LOG_PATH) + " replay '" + files[0] + "' '" + files[2] + "' 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  EXPECT_EQ(WEXITSTATUS(pclose(pipe)), 2) << out;
  EXPECT_NE(out.find("segment 1 of the run is missing"), std::string::npos) << out;
}

// --log-dir, the unit's default: the oldest logs there go before a new one comes, and a
// directory the truck cannot write to leaves it running without a log, saying so.
TEST(ConvoydLog, TheLogDirectoryKeepsTheNewestLogsAndNeverKeepsATruckFromStarting) {
  const std::string dir = tmp("logdir");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (int k = 0; k < 3; ++k) {
    std::ofstream(dir + "/convoyd-truck1-2020010" + std::to_string(k) + "T000000Z.mcap") << std::string(600'000, 'x');
  }
  std::ofstream(dir + "/notes.txt") << "not a log";
  const std::string truck = edited_truck_file("small_dir_truck.yaml", "dir_max_mb: 8192.0", "dir_max_mb: 1.0");
  Result r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "2", "--config", truck, "--log-dir", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("deleted the 3 oldest log(s)"), std::string::npos) << r.err;
  int logs = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("convoyd-truck1-2020", 0) == 0) ADD_FAILURE() << name << " should have gone";
    logs += name.rfind("convoyd-truck1-", 0) == 0;
  }
  EXPECT_EQ(logs, 1) << "this run's";
  EXPECT_TRUE(std::filesystem::exists(dir + "/notes.txt")) << "only our logs are deleted";

  // A full disk at start: the truck starts anyway, without a log.
  RunOptions full;
  full.file_size_limit = 8000;  // below the log's start (its config texts), above what stderr takes
  r = run_convoyd({"--hal", "mock", "--comms", "off", "--profile", "2", "--log-dir", dir}, full);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("running without a field log"), std::string::npos) << r.err;
}
