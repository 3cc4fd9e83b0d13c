#include "convoyd/setup.hpp"

#include <sys/utsname.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include "convoy/config/yaml_reader.hpp"
#include "convoy/hal/factory.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoy/sim/simulator.hpp"
#include "convoy/stack/truck_config.hpp"
#include "convoy_version.hpp"
#include "convoyd/comms_task.hpp"

namespace convoy::convoyd {

namespace {

void load_files(const Options& o, Setup& su) {
  try {
    su.cfg = config::load_truck_config(o.config_file);
  } catch (const config::ConfigError& e) {
    throw StartupError{e.what()};
  }
  try {
    su.scenario = sim::load_scenario(o.scenario_file);
  } catch (const sim::ScenarioError& e) {
    throw StartupError{e.what()};
  }
  if (o.truck < 0 || o.truck > 64 || o.convoy_size < 0 || o.convoy_size > 64) {
    throw StartupError{"--truck and --convoy-size: allowed whole numbers in [1, 64]"};
  }
  auto& rp = su.cfg.runtime;
  if (o.truck > 0) rp.truck_index = o.truck;
  if (o.convoy_size > 0) rp.convoy_size = o.convoy_size;
  if (rp.truck_index > rp.convoy_size) {
    throw StartupError{"truck " + std::to_string(rp.truck_index) + " is beyond the convoy size " +
                       std::to_string(rp.convoy_size) + " (--truck / --convoy-size / " + o.config_file + ")"};
  }
  su.control_period_ns = std::llround(su.cfg.controller.dt * 1e9);
  if (o.profile_s < 0.0) throw StartupError{"--profile " + std::to_string(o.profile_s) + ": must be >= 0 s"};
}

// A fault injection's T:MS: T s after start (T >= 0), for MS ms (0 < MS <= 60000).
struct AtFor {
  double at_s = 0.0, ms = 0.0;
};
AtFor parse_at_for(const std::string& flag, const std::string& text, const char* what) {
  AtFor v;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf%c", &v.at_s, &v.ms, &tail) != 2 || !(v.at_s >= 0) || !(v.ms > 0) ||
      v.ms > 60000) {
    throw StartupError{flag + " '" + text + "': expected T:MS (seconds after start, " + what + ")"};
  }
  return v;
}

Injection parse_injection(const Options& o) {
  Injection inj;
  inj.alloc_at_s = o.inject_alloc_s;
  if (o.inject_stall.empty()) return inj;
  const AtFor v = parse_at_for("--inject-stall", o.inject_stall, "stall in ms");
  inj.stall_at_s = v.at_s;
  inj.stall_ns = static_cast<std::int64_t>(v.ms * 1e6);
  return inj;
}

bool mcap_log_requested(const Options& o) {
  return !o.log_dir.empty() || (o.log_file.size() > 5 && o.log_file.compare(o.log_file.size() - 5, 5, ".mcap") == 0);
}

// The truck's policy and controller; its path is the scenario's where it knows it.
void make_truck(Setup& su) {
  su.mission = std::make_unique<control::Path>();
  control::build_path(su.scenario.path, *su.mission);
  su.truck = stack::make_truck(su.cfg, su.scenario.path_known_to_followers, su.mission.get());
}

std::string available_backends() {
  std::string list;
  for (const auto n : hal::backend_names()) list += (list.empty() ? "" : ", ") + std::string(n);
  return list;
}

// The HAL backend by name, configured. A simulated backend gets this truck's place in
// the scenario's world, the same start the lock-step simulator gives it.
void make_backend(const Options& o, Setup& su) {
  // --hal overrides the truck file's choice.
  const std::string& name = o.hal.empty() ? su.cfg.hal : o.hal;
  if (name != "mock" && (!o.inject_bus_off.empty() || !o.can_capture.empty())) {
    throw StartupError{"--inject-bus-off and --can-capture simulate the CAN bus: --hal mock only (this truck runs '" +
                       name + "')"};
  }
  su.backend = hal::make_backend(name);
  if (!su.backend) {
    const std::string where = o.hal.empty() ? su.cfg.hal_where + ": key 'hal'" : "--hal";
    throw StartupError{where + " '" + name + "': no such HAL in this build; available: " + available_backends()};
  }
  const auto& rp = su.cfg.runtime;
  const auto& veh = su.cfg.controller.vehicle;
  hal::BackendConfig bc;
  bc.truck_index = rp.truck_index;
  bc.speed_max = veh.speed_max;
  bc.steer_max = veh.steer_max;
  bc.vesc = su.cfg.vesc;
  bc.devices = su.cfg.devices;
  // The field log records the motor controller's CAN frames (the tap finds the process
  // once it runs).
  if (mcap_log_requested(o)) {
    su.can_tap = std::make_unique<CanLogTap>();
    bc.can_tap = su.can_tap.get();
  }
  const int i = rp.truck_index - 1;
  hal::SimulatedTruck sim_truck;
  sim_truck.world.seed = o.seed + static_cast<std::uint64_t>(i);
  sim_truck.world.walls = su.scenario.walls;
  sim_truck.world.columns = su.scenario.columns;
  sim_truck.world.ground = su.scenario.ground;
  sim_truck.truck.wheelbase = veh.wheelbase_m;
  sim_truck.truck.steer_max = veh.steer_max;
  for (const auto& c : su.scenario.speed_caps) {
    if (c.truck == rp.truck_index) sim_truck.truck.speed_cap = c.max_speed;
  }
  sim_truck.start = sim::start_poses(su.scenario, *su.mission, rp.convoy_size, o.seed)[static_cast<std::size_t>(i)];
  if (!o.mock_start.empty()) {
    double x = 0, y = 0, yaw = 0;
    char tail = 0;
    if (std::sscanf(o.mock_start.c_str(), "%lf,%lf,%lf%c", &x, &y, &yaw, &tail) != 3 || !std::isfinite(x) ||
        !std::isfinite(y) || !std::isfinite(yaw) || std::abs(x) > 1e5 || std::abs(y) > 1e5) {
      throw StartupError{"--mock-start '" + o.mock_start + "': expected X,Y,YAW, finite, within 1e5 m"};
    }
    sim_truck.start = {x, y, yaw, 0.0, 0.0};  // standing
  }
  sim_truck.can_capture = o.can_capture;
  sim_truck.others = su.scene.get();
  if (su.lidar) {
    sim_truck.lidar_port = su.lidar->bound_port();
    sim_truck.lidar_mount = su.perception->params().mount;
    sim_truck.lidar_dropout = sim::kLidarDropout;
  }
  if (!o.inject_bus_off.empty()) {
    const AtFor v = parse_at_for("--inject-bus-off", o.inject_bus_off, "bus off for MS ms");
    sim_truck.bus_off_at_s = v.at_s;
    sim_truck.bus_off_for_s = v.ms * 1e-3;
  }
  bc.simulated = sim_truck;
  if (su.backend->configure(bc) != hal::ReturnType::kOk) throw StartupError{su.backend->error()};
}

// Cyclone's receive thread delivers neighbour states: on a loaded truck it must not wait
// behind SCHED_OTHER work. Cyclone makes that thread itself and refuses to start when
// its scheduling is refused, so it is asked for only when granted. One receive thread:
// unicast reception would otherwise run on a second thread this setting does not reach.
std::string receive_thread_fragment(int priority) {
  if (priority > 0 && runtime::fifo_permitted(priority)) {
    return "<Threads><Thread name=\"recv\"><Scheduling><Class>realtime</Class><Priority>" + std::to_string(priority) +
           "</Priority></Scheduling></Thread></Threads><Internal><MultipleReceiveThreads>false"
           "</MultipleReceiveThreads></Internal>";
  }
  if (priority > 0) {
    std::fprintf(stderr, "convoyd: warning: DDS receive thread: SCHED_FIFO %d not permitted (no CAP_SYS_NICE, "
                         "RLIMIT_RTPRIO or RT budget), running SCHED_OTHER\n", priority);
  }
  return {};
}

void open_link(const Options& o, Setup& su) {
  if (o.comms == "off") return;
  if (o.comms != "dds") throw StartupError{"--comms '" + o.comms + "': expected dds or off"};
  const auto& rp = su.cfg.runtime;
  comms::LinkConfig lc;
  lc.domain = o.domain;
  if (!o.dds_config.empty()) {
    if (const std::string why = comms::dds_config_problem(o.dds_config); !why.empty()) throw StartupError{why};
    lc.config_uri = "file://" + o.dds_config;
  } else if (const char* env = std::getenv("CYCLONEDDS_URI"); env && *env) {
    lc.config_uri = env;  // what Cyclone would have read; the fragment below adds to it
  }
  su.dds_user_config_uri = lc.config_uri;
  // First: Cyclone takes the first <Thread name="recv"> it finds, and a fragment after an
  // unclosed one from the environment would land inside it.
  const std::string fragment = receive_thread_fragment(rp.dds_receive_priority);
  if (!fragment.empty()) lc.config_uri = lc.config_uri.empty() ? fragment : fragment + "," + lc.config_uri;
  lc.convoy_id = o.convoy_id;
  lc.self = rp.truck_index;
  lc.convoy_size = rp.convoy_size;
  lc.deadline_s = 3.0 * su.cfg.controller.dt;
  lc.write_truth = true;
  lc.read_truth = su.simulated_hal;  // the other trucks, for the simulated LiDAR to see
  lc.read_leader_command = rp.truck_index == 1;
  lc.on_states = &on_states;
  lc.on_states_ctx = su.receive.get();  // filled before the first sample can count
  lc.clock_limits.max_rtt_s = rp.clock_max_rtt_s;
  lc.clock_limits.max_error_s = rp.clock_max_error_s;
  lc.clock_limits.jump_s = rp.clock_jump_s;
  if (!o.no_security) {
    lc.security_dir = o.security_dir.empty() ? "/etc/convoy/dds/truck-" + std::to_string(rp.truck_index) : o.security_dir;
    if (const std::string why = comms::security_dir_problem(lc.security_dir); !why.empty()) throw StartupError{why};
    // Cyclone secures a domain for the whole process: the ROS 2 side (the estimator's
    // odometry, the masked cloud), unsecured for ROS 2 nodes, needs a domain of its own.
    if (static_cast<int>(o.domain) == su.cfg.devices.odometry_domain) {
      throw StartupError{"--domain " + std::to_string(o.domain) + " is also " + su.cfg.source +
                         ": devices.odometry_domain, the ROS 2 side's (estimator, masked cloud): with DDS Security "
                         "the convoy needs a DDS domain of its own (convoyd's default is 42)"};
    }
  }
  su.dds_security_dir = lc.security_dir;
  su.dds_config_uri = lc.config_uri;
  try {
    su.link = std::make_unique<comms::DdsLink>(lc);
  } catch (const comms::CommsError& e) {
    throw StartupError{e.what()};
  }
  // What the receive thread really runs at, not what was asked for. It names itself once
  // running, which can be after the link is up: wait up to a second for it.
  su.dds_receive_sched = runtime::thread_sched("recv", 1'000'000'000);
  if (su.dds_receive_sched.empty()) su.dds_receive_sched = "unknown: no thread named recv";
  // A sample may seem ahead of our clock by the clock estimate's error: twice its bound.
  comms::Plausibility plausible;
  plausible.max_future_s = std::max(plausible.max_future_s, 2.0 * rp.clock_max_error_s);
  su.table = std::make_unique<comms::NeighbourTable>(rp.truck_index, rp.convoy_size, o.convoy_id, plausible);
}

// The LiDAR driver and the perception pipeline. With the mock HAL the driver listens on
// 127.0.0.1 on a port the kernel picks and the simulated LiDAR sends there (several
// convoyds on one host cannot share the VLP-16's port); on the truck, where the file says.
static_assert(config::kGridMaxCellsPerSide == perception::kGridMaxCells,
              "the truck file's check of the grid's size and the grid itself disagree");

void open_perception(Setup& su) {
  const config::PerceptionParams& pc = su.cfg.perception;
  if (!pc.enabled) return;
  const config::LidarParams& lc = su.cfg.lidar;
  perception::PipelineParams pp;
  pp.mount = {lc.mount_x_m, lc.mount_y_m, lc.mount_z_m, lc.mount_yaw_deg * std::numbers::pi / 180.0};
  pp.neighbour_shape.length_m = pc.truck_length_m;
  pp.neighbour_shape.width_m = pc.truck_width_m;
  pp.neighbour_shape.height_m = pc.truck_height_m;
  pp.neighbour_shape.wheelbase_m = su.cfg.controller.vehicle.wheelbase_m;
  pp.mask.margin_m = pc.mask_margin_m;
  // Returns up to the neighbour's height (and room for pitch) are the neighbour.
  pp.mask.max_height_m = std::max(pp.mask.max_height_m, pc.truck_height_m + 0.3);
  pp.mask.mask_shadow = pc.mask_shadow;
  pp.grid.size_x_m = pp.grid.size_y_m = pc.grid_size_m;
  pp.grid.resolution_m = pc.grid_cell_m;
  pp.grid.min_height_m = pc.obstacle_min_height_m;
  pp.grid.max_height_m = pc.obstacle_max_height_m;
  pp.check.max_range_m = pc.check_range_m;
  pp.check.disagree_to_untrust = pc.untrust_after_scans;
  pp.check.agree_to_trust = pc.trust_after_scans;
  su.perception = std::make_unique<perception::Pipeline>(pp);

  hal::lidar::Vlp16Config vc;
  vc.bind_address = su.simulated_hal ? "127.0.0.1" : lc.address;
  vc.port = su.simulated_hal ? 0 : static_cast<std::uint16_t>(lc.port);
  vc.assembler.min_range_m = static_cast<float>(lc.min_range_m);
  vc.assembler.max_range_m = static_cast<float>(lc.max_range_m);
  try {
    su.lidar = std::make_unique<hal::lidar::Vlp16Driver>(vc);
  } catch (const hal::lidar::Vlp16Error& e) {
    throw StartupError{su.cfg.source + ": lidar: " + e.what()};
  }
}

// The masked cloud's writer, after the backend: the vesc backend's estimator link makes
// the estimator's domain first, and the writer joins it (one participant set, one
// configuration). The configuration is the user's (--dds-config or CYCLONEDDS_URI)
// without the receive-thread scheduling convoyd adds for the neighbour link.
void open_cloud_writer(Setup& su) {
  if (!su.lidar || !su.link) return;
  comms::PointCloudWriterConfig wc;
  wc.domain = static_cast<std::uint32_t>(su.cfg.devices.odometry_domain);
  wc.config_uri = su.dds_user_config_uri;
  wc.topic = su.cfg.perception.cloud_topic;
  try {
    su.cloud_writer = std::make_unique<comms::PointCloudWriter>(wc);
  } catch (const comms::CommsError& e) {
    throw StartupError{su.cfg.source + ": perception.cloud_topic: " + e.what()};
  }
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// --log-dir keeps the newest logs: the oldest convoyd-truck*.mcap files there (by
// modification time) are deleted until the rest take at most max_bytes. Returns how many.
int prune_log_dir(const std::string& dir, std::uint64_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  struct Entry {
    fs::file_time_type mtime;
    std::uint64_t size;
    fs::path path;
  };
  std::vector<Entry> logs;
  std::uint64_t total = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("convoyd-truck", 0) != 0 || e.path().extension() != ".mcap" || !e.is_regular_file(ec)) continue;
    const std::uint64_t size = e.file_size(ec);
    logs.push_back({e.last_write_time(ec), size, e.path()});
    total += size;
  }
  std::sort(logs.begin(), logs.end(), [](const Entry& a, const Entry& b) { return a.mtime < b.mtime; });
  int removed = 0;
  for (const auto& l : logs) {
    if (total <= max_bytes) break;
    if (fs::remove(l.path, ec)) {
      total -= l.size;
      ++removed;
    }
  }
  return removed;
}

// --log-dir: convoyd-truck<k>-<UTC start>.mcap, never an earlier run's name.
std::string log_dir_file(const std::string& dir, int truck) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw StartupError{"--log-dir " + dir + ": cannot create it (" + ec.message() + ")"};
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  const std::string stem = dir + "/convoyd-truck" + std::to_string(truck) + "-" + stamp;
  std::string path = stem + ".mcap";
  for (int k = 1; std::filesystem::exists(path); ++k) path = stem + "-" + std::to_string(k) + ".mcap";
  return path;
}

void open_log(const Options& o, Setup& su) {
  if (!o.log_file.empty() && !o.log_dir.empty()) throw StartupError{"--log and --log-dir: give one of them"};
  std::string path = o.log_file;
  if (!o.log_dir.empty()) {
    try {
      path = log_dir_file(o.log_dir, su.cfg.runtime.truck_index);
    } catch (const StartupError& e) {
      // The log directory is the unit's default, not the operator's request: without it
      // the truck runs, and says so (an explicit --log FILE that cannot be written is a
      // start-up error instead).
      std::fprintf(stderr, "convoyd: %s; running without a field log\n", e.message.c_str());
      return;
    }
    // Reserve room for this run (one rotation's worth) below the directory's limit.
    const auto limit = static_cast<std::uint64_t>(su.cfg.log.dir_max_mb * 1024.0 * 1024.0);
    const auto room = static_cast<std::uint64_t>(su.cfg.log.rotate_mb * 1024.0 * 1024.0);
    const int removed = prune_log_dir(o.log_dir, limit > room ? limit - room : 0);
    if (removed > 0) {
      std::fprintf(stderr, "convoyd: --log-dir %s: deleted the %d oldest log(s) to stay below log.dir_max_mb\n",
                   o.log_dir.c_str(), removed);
    }
  }
  if (path.empty()) return;
  if (ends_with(path, ".csv")) {
    su.log.reset(std::fopen(path.c_str(), "w"));
    if (!su.log) throw StartupError{path + ": cannot open log file (" + std::strerror(errno) + ")"};
    su.log_buffer.resize(1 << 20);
    std::setvbuf(su.log.get(), su.log_buffer.data(), _IOFBF, su.log_buffer.size());
    std::fprintf(su.log.get(), "t,mode,reason,stack_mode,solve_status,iterations,px,py,yaw,v,cmd_speed,cmd_steer,"
                               "ego_s,d_ref_lead,exec_us\n");
    return;
  }
  if (!ends_with(path, ".mcap")) {
    throw StartupError{"--log " + path + ": name it FILE.mcap (the field log, convoy-log reads it) or FILE.csv "
                       "(one line per control period)"};
  }
  const auto& rp = su.cfg.runtime;
  fieldlog::FieldLogOptions lo;
  lo.path = path;
  lo.rotate_s = su.cfg.log.rotate_s;
  lo.rotate_bytes = static_cast<std::uint64_t>(su.cfg.log.rotate_mb * 1024.0 * 1024.0);
  lo.sync_s = su.cfg.log.sync_s;
  utsname host{};
  (void)uname(&host);
  lo.run = {{"version", CONVOY_VERSION},
            {"arch", host.machine},
            {"compiler", __VERSION__},
            {"truck_index", std::to_string(rp.truck_index)},
            {"convoy_size", std::to_string(rp.convoy_size)},
            {"convoy_id", std::to_string(su.convoy_id)},
            {"hal", o.hal.empty() ? su.cfg.hal : o.hal},
            {"control_period_ns", std::to_string(su.control_period_ns)},
            {"truck_file", su.cfg.source},
            {"controller_file", su.cfg.controller_file},
            {"scenario_file", o.scenario_file},
            {"command_line", o.command_line},
            {"started_utc_ns", std::to_string(runtime::realtime_ns())}};
  // The files as they were read: replay rebuilds the truck from exactly these.
  try {
    lo.config = {{"truck.yaml", config::yaml::read_file(su.cfg.source, "truck config")},
                 {"controller.yaml", config::yaml::read_file(su.cfg.controller_file, "controller config")},
                 {"scenario.yaml", config::yaml::read_file(o.scenario_file, "scenario")}};
  } catch (const config::ConfigError& e) {
    throw StartupError{e.what()};
  }
  su.field_log = std::make_unique<fieldlog::FieldLogWriter>();
  if (!su.field_log->open(lo, runtime::now_ns())) {
    if (o.log_dir.empty()) throw StartupError{su.field_log->error()};
    std::fprintf(stderr, "convoyd: %s; running without a field log\n", su.field_log->error().c_str());
    su.field_log.reset();
  }
}

}  // namespace

Setup init(const Options& o) {
  Setup su;
  load_files(o, su);
  su.inject = parse_injection(o);
  make_truck(su);
  su.status = o.status;
  su.convoy_id = o.convoy_id;
  // The neighbour link first: a backend's own DDS reader (the vesc backend's estimator)
  // on the same domain then joins it instead of failing to make a second one.
  su.simulated_hal = (o.hal.empty() ? su.cfg.hal : o.hal) == "mock";
  open_link(o, su);
  open_perception(su);  // before the backend: the mock's simulated LiDAR sends to the driver's port
  make_backend(o, su);
  open_cloud_writer(su);
  if (o.inject_slow_start_ms > 0.0) {
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(o.inject_slow_start_ms));
  }
  open_log(o, su);  // last: an earlier start-up error must not truncate an existing log
  return su;
}

}  // namespace convoy::convoyd
