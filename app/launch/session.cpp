#include "convoy/config/config_dir.hpp"
#include "session.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "checker.hpp"
#include "convoy/comms/dds_link.hpp"
#include "convoy/config/truck_config.hpp"
#include "convoy/runtime/realtime.hpp"
#include "netns.hpp"
#include "report.hpp"
#include "trucks.hpp"

namespace convoy::launch {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted = true; }

// A domain and a convoy id (hence partition) of its own per run: two runs on one host
// never hear each other even when their domain ids happen to match.
struct RunIds {
  std::string netns_tag;
  std::uint32_t domain = 0, convoy_id = 0;
};

RunIds ids_of_this_run() {
  const auto pid = static_cast<std::uint32_t>(getpid());
  // The namespaces' tag carries the whole pid, so a later launch can tell whether the
  // launcher that made them is gone (Netns::remove_stale); veth names stay within 15
  // characters (cvl + 7 digits + t + 2). "cvl", not the "cv" of builds before: their
  // names hold the pid modulo 10000, which says nothing about a launcher, and must
  // not be taken for this scheme's.
  return {"cvl" + std::to_string(pid), 100 + pid % 130u, 1000 + pid % 1'000'000u};
}

// Makes the output directory (a temporary one unless --out named it) and opens
// launch.log there; null if either fails.
std::FILE* open_launch_log(std::string& out_dir) {
  if (out_dir.empty()) {
    out_dir = (std::filesystem::temp_directory_path() / ("convoy-launch-" + std::to_string(getpid()))).string();
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  return ec ? nullptr : std::fopen((out_dir + "/launch.log").c_str(), "w");
}

class LaunchSession {
 public:
  LaunchSession(const Options& options, const SimWorld& world, const config::TruckConfig& truck_config, RunIds ids,
                std::FILE* log)
      : options_(options),
        world_(world),
        truck_config_(truck_config),
        ids_(std::move(ids)),
        dds_config_(config::default_config_dir() + (options.netns ? "/dds/mesh.xml" : "/dds/loopback.xml")),
        log_(log),
        trucks_(options.trucks) {}

  int run();

 private:
  nlohmann::json drive_and_report();
  void drive(comms::DdsLink& link, ConvoyChecker& checker, Clock::time_point t_start);
  void apply_faults(double t, const ConvoyChecker& checker);
  void publish_leader_command(comms::DdsLink& link, double t);
  nlohmann::json report(const CheckSummary& check, std::int64_t start_real);
  [[nodiscard]] TruckCommand truck_command() const;
  [[nodiscard]] comms::LinkConfig launcher_link() const;
  void make_keys();
  [[nodiscard]] CheckerParams checker_params() const;
  void release();

  Options options_;  // its faults record when they happened
  const SimWorld& world_;
  const config::TruckConfig& truck_config_;
  RunIds ids_;
  std::string dds_config_;
  std::FILE* log_;
  std::optional<Netns> nets_;
  Trucks trucks_;
  std::uint32_t cmd_seq_ = 0;
  double next_cmd_ = 0.0;
  int rc_ = kExitOk;
  std::string keys_dir_;  // this run's DDS Security material; empty: --no-security
};

int LaunchSession::run() {
  nlohmann::json result;
  try {
    result = drive_and_report();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoy-launch: %s\n", e.what());
    trucks_.stop_all();
    release();
    return kExitFailure;
  }
  release();
  print_result(result, options_.json);
  return rc_;
}

nlohmann::json LaunchSession::drive_and_report() {
  if (options_.netns) {
    (void)Netns::remove_stale(log_);
    nets_.emplace(ids_.netns_tag, options_.trucks, log_);
  }
  if (!options_.no_security) make_keys();
  trucks_.start_all(truck_command(), nets_ ? &*nets_ : nullptr, log_);
  // The launcher's own participant (checker, leader command) must be created inside
  // namespace 0: Cyclone's threads and sockets stay where they were made.
  if (options_.netns) nets_->enter(0);
  comms::DdsLink link(launcher_link());
  ConvoyChecker checker(world_, checker_params());
  const auto t_start = Clock::now();
  const std::int64_t start_real = runtime::realtime_ns();
  drive(link, checker, t_start);
  if (g_interrupted) rc_ = kExitFailure;
  trucks_.stop_all();
  return report(checker.summary(), start_real);
}

void LaunchSession::drive(comms::DdsLink& link, ConvoyChecker& checker, Clock::time_point t_start) {
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const double t = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (t >= options_.duration_s || g_interrupted) break;
    trucks_.reap(false);
    trucks_.throw_if_one_exited_early();
    apply_faults(t, checker);
    publish_leader_command(link, t);
    checker.look(link, t);
  }
}

void LaunchSession::apply_faults(double t, const ConvoyChecker& checker) {
  for (auto& e : options_.faults) {
    if (!e.started && t >= e.t0) {
      e.started = true;
      e.real_at = runtime::realtime_ns();
      if (e.kind == FaultEvent::kKill || e.kind == FaultEvent::kRestart) {
        trucks_.kill_on_schedule(e.truck);
      } else if (e.kind == FaultEvent::kCut) {
        nets_->set_link(e.truck, false);
      } else {
        trucks_.pause(e.truck, true);
      }
      std::fprintf(log_, "t=%.2f: %s %s\n", t, fault_name(e.kind), e.text.c_str());
    }
    if (e.kind != FaultEvent::kKill && e.started && !e.ended && t >= e.t1) {
      e.ended = true;
      if (e.kind == FaultEvent::kCut) {
        nets_->set_link(e.truck, true);
      } else if (e.kind == FaultEvent::kRestart) {
        // Its vehicle stands where the checker's model of its motor controller put it.
        const comms::TruthState& at = checker.estimate(e.truck);
        char pose[96];
        std::snprintf(pose, sizeof pose, "%.4f,%.4f,%.5f", at.px, at.py, at.yaw);
        trucks_.restart(e.truck, truck_command(), nets_ ? &*nets_ : nullptr, log_, {"--mock-start", pose});
      } else {
        trucks_.pause(e.truck, false);
      }
      const char* what = e.kind == FaultEvent::kCut ? "restore" : e.kind == FaultEvent::kRestart ? "start again" : "continue";
      std::fprintf(log_, "t=%.2f: %s %s\n", t, what, e.text.c_str());
    }
  }
}

// The scenario's target speed, twice a second.
void LaunchSession::publish_leader_command(comms::DdsLink& link, double t) {
  if (t < next_cmd_) return;
  next_cmd_ = t + 0.5;
  comms::LeaderCmd c;
  c.convoy_id = ids_.convoy_id;
  c.seq = ++cmd_seq_;
  c.sample_time_ns = runtime::realtime_ns();
  c.kind = 0;
  c.target_speed = world_.target_speed_at(t);
  (void)link.publish(c);
}

nlohmann::json LaunchSession::report(const CheckSummary& check, std::int64_t start_real) {
  TruckReports trucks = gather_truck_reports(trucks_.all(), check.max_speed_mps, start_real);
  if (trucks.failed) rc_ = kExitFailure;
  const nlohmann::json detection = detection_delays(options_.faults, trucks.by_truck, options_.trucks);
  const RunFacts facts{.trucks = options_.trucks,
                       .scenario = world_.scenario_name(),
                       .duration_s = options_.duration_s,
                       .netns = options_.netns,
                       .domain = ids_.domain,
                       .convoy_id = ids_.convoy_id,
                       .deadline_ms = 3.0 * truck_config_.controller.dt * 1000.0,  // three control periods
                       .out_dir = options_.out_dir};
  nlohmann::json result = result_object(facts, check, trucks, detection);
  result["restarts"] = restart_rejoins(options_.faults, result["mode_changes"], options_.trucks);
  return result;
}

TruckCommand LaunchSession::truck_command() const {
  return {.convoyd = options_.convoyd,
          .config_file = options_.config_file,
          .scenario_file = options_.scenario_file,
          .dds_config = dds_config_,
          .out_dir = options_.out_dir,
          .security_root = keys_dir_,
          .convoy_size = options_.trucks,
          .domain = ids_.domain,
          .convoy_id = ids_.convoy_id,
          .env = options_.truck_env};
}

// Throw-away DDS Security material for this run (toolchain/convoy-keys), in OUT/keys: the
// trucks get theirs, the launcher (leader commands, the checker's truth) the station's.
void LaunchSession::make_keys() {
  std::string tool = CONVOY_KEYS_PATH;
  if (!std::filesystem::exists(tool)) tool = "convoy-keys";  // installed: on the PATH
  if (const char* env = std::getenv("CONVOY_KEYS"); env && *env) {
    tool = env;
    if (access(tool.c_str(), X_OK) != 0) throw std::runtime_error("CONVOY_KEYS=" + tool + ": not an executable");
  }
  keys_dir_ = options_.out_dir + "/keys";
  const auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  };
  const std::string cmd = quote(tool) + " --convoy " + std::to_string(ids_.convoy_id) + " --trucks " +
                          std::to_string(options_.trucks) + " --days 2 --force --out " + quote(keys_dir_) + " >> " +
                          quote(options_.out_dir + "/launch.log") + " 2>&1";
  std::fprintf(log_, "+ %s\n", cmd.c_str());
  std::fflush(log_);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    throw std::runtime_error("cannot make this run's DDS Security keys (" + tool + ", exit " +
                             (rc == -1 ? std::string("not run") : WIFEXITED(rc) ? std::to_string(WEXITSTATUS(rc)) : std::string("killed")) +
                             "; see " + options_.out_dir +
                             "/launch.log), or run with --no-security");
  }
}

comms::LinkConfig LaunchSession::launcher_link() const {
  comms::LinkConfig lc;
  if (!keys_dir_.empty()) lc.security_dir = keys_dir_ + "/station";
  lc.domain = ids_.domain;
  lc.config_uri = "file://" + dds_config_;
  lc.self = 0;
  lc.convoy_id = ids_.convoy_id;
  lc.write_state = false;
  lc.read_state = false;
  lc.read_truth = true;
  lc.write_leader_command = true;
  return lc;
}

CheckerParams LaunchSession::checker_params() const {
  double first_fault = 1e300;
  for (const auto& e : options_.faults) first_fault = std::min(first_fault, e.t0);
  const auto& c = truck_config_.controller;
  return {.trucks = options_.trucks,
          .wheelbase_m = c.vehicle.wheelbase_m,
          .k_min_gap = c.gains.k_min_gap,
          .lambda1 = c.gains.lambda1,
          .metrics_until = first_fault,
          .command_timeout_s = truck_config_.vesc.command_timeout_ms * 1e-3};
}

void LaunchSession::release() {
  nets_.reset();
  if (log_) std::fclose(log_);
  log_ = nullptr;
}

}  // namespace

int run_launch(const Options& options) {
  std::optional<SimWorld> world;
  config::TruckConfig truck_config;
  try {
    world.emplace(options.scenario_file);
    truck_config = config::load_truck_config(options.config_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoy-launch: %s\n", e.what());
    return kExitUsage;
  }
  if (options.netns && geteuid() != 0) {
    std::fprintf(stderr, "convoy-launch: --netns needs root (network namespaces)\n");
    return kExitUsage;
  }
  Options resolved = options;
  std::FILE* log = open_launch_log(resolved.out_dir);
  if (!log) {
    std::fprintf(stderr, "convoy-launch: cannot write to %s\n", resolved.out_dir.c_str());
    return kExitUsage;
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  LaunchSession session(resolved, *world, truck_config, ids_of_this_run(), log);
  return session.run();
}

}  // namespace convoy::launch
