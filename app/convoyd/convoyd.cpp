// convoyd: one truck's whole stack as one statically scheduled real-time process.
//
//   convoyd --config FILE --hal mock [--scenario FILE] [--profile SECONDS] ...
//
// init: parse the config and the scenario, build the per-truck stack, the HAL and the
// channels, tune malloc and lock memory, spawn one thread per entry of the task table
// (each applies its priority and CPU, prefaults its stack and waits). Everything that
// allocates or can fail happens here, before any actuator is touched.
// run: release the tasks on one common start time; the main thread only waits for
// signals. SIGINT/SIGTERM: stop command to the actuators, join, flush, report, exit 0.
// SIGUSR1: reset out of SAFE_STOP (only once its cause is gone).
#include <sys/resource.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "convoy/comms/dds_link.hpp"
#include "convoy/comms/neighbour_table.hpp"
#include "convoy/config/truck_config.hpp"
#include "convoy/hal/mock/mock_vehicle.hpp"
#include "convoy/runtime/alloc_hook.hpp"
#include "convoy/runtime/histogram.hpp"
#include "convoy/runtime/mode_machine.hpp"
#include "convoy/runtime/profile_report.hpp"
#include "convoy/runtime/realtime.hpp"
#include "convoy/runtime/seqlock.hpp"
#include "convoy/runtime/spsc_ring.hpp"
#include "convoy/runtime/stall_guard.hpp"
#include "convoy/runtime/task_table.hpp"
#include "convoy/runtime/triple_buffer.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/sim/simulator.hpp"
#include "convoy/stack/any_stack.hpp"
#include "convoy/stack/neighbour_report.hpp"

namespace {

using namespace convoy;
using runtime::now_ns;
using runtime::RunMode;
using runtime::TaskId;

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;  // the process cannot vouch for itself (self-test failed)
constexpr int kExitStartup = 2;   // bad command line, config, scenario or device

struct Options {
  std::string config_file = std::string(CONVOY_CONFIG_DIR) + "/truck.yaml";
  std::string hal;
  std::string scenario_file = std::string(CONVOY_CONFIG_DIR) + "/scenarios/infinity.yaml";
  double profile_s = 0.0;
  std::string profile_json;
  std::string log_file;
  bool status = false;
  std::uint64_t seed = 1;
  int truck = 0;                 // > 0 overrides truck.index
  int convoy_size = 0;           // > 0 overrides truck.convoy_size
  std::uint32_t convoy_id = 1;
  std::uint32_t domain = 0;
  std::string dds_config;        // Cyclone XML file; empty = Cyclone's defaults
  std::string comms = "dds";     // dds | off
  std::string inject_stall;      // "T:MS"
  double inject_alloc_s = -1.0;  // fault injection: one heap allocation in control at T
};

// A start-up failure, phrased for the operator.
struct StartupError {
  std::string message;
};

// ---- what crosses between threads ------------------------------------------------

struct EgoSample {
  hal::Odometry odom{};
  double speed_measured = 0.0;  // motor controller's wheel speed [m/s]
  double steer_measured = 0.0;  // servo angle [rad]
  std::uint32_t faults = 0;
};

struct CommandSample {
  hal::ActuatorCommand cmd{};
  std::int64_t release_ns = 0;  // the control activation that computed it
};

struct LogRecord {  // one control period, for the log file
  double t;
  std::uint8_t mode, reason, stack_mode, status;
  std::int32_t iterations;
  double px, py, yaw, v, cmd_speed, cmd_steer, ego_s, d_ref;
  std::int64_t exec_ns;
};

constexpr int kMaxPlan = 81;
struct PlanSnapshot {
  double t = 0.0;
  int n = 0;
  std::array<control::State, kMaxPlan> x{};
};

// A neighbour's state as accepted, in our mission clock.
struct NeighbourIn {
  stack::NeighbourReport report{};
  std::int64_t recv_mono_ns = 0;  // when it arrived (our CLOCK_MONOTONIC)
  double target_speed = 0.0;      // v_t as the neighbour knows it
  std::uint8_t mode = 0;
};

struct OwnState {  // what this truck tells its neighbours
  double sample_t = 0.0;  // mission time of the odometry sample [s]
  double px = 0, py = 0, yaw = 0, speed = 0, steer = 0, accel = 0, path_s = 0, target_speed = 0;
  std::uint8_t mode = 0;
  std::uint32_t faults = 0;
};

struct TruthSample {
  double t = 0.0;
  double px = 0, py = 0, yaw = 0, speed = 0, steer = 0;
};

struct LeaderIn {  // the station's newest command, for truck 1
  std::uint8_t kind = 0;
  double target_speed = 0.0, steer = 0.0;
  std::int64_t recv_mono_ns = 0;
};

struct ModeChange {
  double t;
  std::int64_t t_real_ns;
  RunMode from, to;
  runtime::ModeReason reason;
};
constexpr std::size_t kMaxModeChanges = 256;

struct Shared {
  runtime::Seqlock<EgoSample> ego;
  runtime::Seqlock<CommandSample> command;
  // Neighbours as the comms task last accepted them.
  runtime::Seqlock<NeighbourIn> lead, follow;
  runtime::Seqlock<OwnState> own;         // control -> comms: what we publish
  runtime::Seqlock<TruthSample> truth;    // hal_io -> comms: mock ground truth
  runtime::Seqlock<LeaderIn> leader_cmd;  // comms -> control (truck 1)
  runtime::TripleBuffer<control::Path> mission;  // comms -> control: a new mission path (truck 1)
  std::atomic<std::uint32_t> missions_received{0}, missions_rejected{0}, leader_commands_rejected{0}, leader_commands_clamped{0};
  std::atomic<double> target_speed_max{0.0};  // the highest v_t control aimed for [m/s]
  runtime::SpscRing<LogRecord, 4096> log;
  runtime::TripleBuffer<PlanSnapshot> plan;

  std::array<runtime::TaskStats, runtime::kTaskCount> stats;
  std::atomic<std::int64_t> hb_release_ns{0}, hb_end_ns{0};
  std::atomic<std::uint8_t> guard_trip{0};  // runtime::GuardTrip
  std::atomic<std::int64_t> guard_trip_ns{0};
  std::atomic<std::uint32_t> reset_generation{0};
  std::atomic<std::uint8_t> mode{0};

  std::atomic<int> prepared{0};
  std::atomic<bool> go{false};
  std::atomic<bool> shutting_down{false};  // stop commands to the actuators
  std::atomic<bool> running{true};         // tasks leave their loops when false
  std::int64_t t0_ns = 0;                  // common start, set before go
  std::int64_t t0_real_ns = 0;             // CLOCK_REALTIME at t0 (message sample times)
  std::array<std::int64_t, runtime::kTaskCount> allocations{};  // per task, after init

  std::array<ModeChange, kMaxModeChanges> mode_changes{};
  std::atomic<std::size_t> mode_change_count{0};
  std::atomic<std::uint64_t> hal_send_errors{0}, nonfinite_commands{0}, shutdown_stops{0};
  std::atomic<std::uint64_t> seqlock_misses{0};
  runtime::LatencyHistogram link_latency;  // neighbour state, publish to receive (written on the DDS thread)
};

std::atomic<bool> g_armed{false};  // actuators may be commanded (set at the end of init)

// ---- the tasks ---------------------------------------------------------------------

struct Setup;
// Where the DDS receive callback finds the process; set once the run switch is near.
struct ReceiveContext {
  std::atomic<Shared*> sh{nullptr};
  std::atomic<Setup*> su{nullptr};
};

struct Setup {
  config::TruckConfig cfg;
  sim::Scenario scenario;
  std::unique_ptr<control::Path> mission;
  std::unique_ptr<stack::AnyStack> stack;
  std::unique_ptr<hal::mock::MockVehicle> vehicle;
  std::int64_t control_period_ns = 20'000'000;
  double inject_stall_at_s = -1.0;
  std::int64_t inject_stall_ns = 0;
  double inject_alloc_at_s = -1.0;
  std::vector<char> log_buffer;  // declared before the FILE that uses it, so it outlives it
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> log_file;
  std::FILE* log = nullptr;  // log_file.get()
  bool status = false;
  std::unique_ptr<comms::DdsLink> link;  // null with --comms off
  std::string dds_receive_sched;          // what Cyclone's receive thread runs at (read back)
  std::unique_ptr<comms::NeighbourTable> table;
  std::unique_ptr<ReceiveContext> receive = std::make_unique<ReceiveContext>();  // stable address
  std::uint32_t link_convoy_id = 1;
  bool publish_truth = false;
};

double seconds_since(const Shared& sh, std::int64_t t_ns) { return static_cast<double>(t_ns - sh.t0_ns) * 1e-9; }

template <class Body>
void periodic(Shared& sh, TaskId id, std::int64_t period_ns, std::int64_t budget_ns, Body&& body) {
  runtime::TaskStats& stats = sh.stats[static_cast<std::size_t>(id)];
  // wait() adds one period before the first release.
  sh.prepared.fetch_add(1, std::memory_order_acq_rel);  // set-up done
  while (!sh.go.load(std::memory_order_acquire)) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  if (!sh.running.load(std::memory_order_acquire)) return;
  runtime::PeriodicRelease rel(sh.t0_ns + runtime::task(id).offset_ns - period_ns, period_ns);
  const std::int64_t allocs0 = runtime::alloc::thread_count();
  while (sh.running.load(std::memory_order_acquire)) {
    const std::int64_t release = rel.wait(stats);
    const std::int64_t start = now_ns();
    body(release);
    rel.finish(stats, release, start, now_ns(), budget_ns);
  }
  sh.allocations[static_cast<std::size_t>(id)] = runtime::alloc::thread_count() - allocs0;
}

void guard_task(Shared& sh, const Setup& su) {
  runtime::StallGuardParams gp;
  gp.control_period_ns = su.control_period_ns;
  gp.missed_deadlines = static_cast<std::uint32_t>(su.cfg.runtime.stall_missed_deadlines);
  gp.stall_ns = static_cast<std::int64_t>(su.cfg.runtime.stall_ms * 1e6);
  runtime::StallGuard guard(gp);
  std::uint32_t reset_seen = 0;
  const auto& spec = runtime::task(TaskId::kGuard);
  const auto& control_stats = sh.stats[static_cast<std::size_t>(TaskId::kControl)];
  periodic(sh, TaskId::kGuard, spec.period_ns, spec.budget_ns, [&](std::int64_t) {
    runtime::Heartbeat hb;
    hb.last_release_ns = sh.hb_release_ns.load(std::memory_order_acquire);
    hb.last_end_ns = sh.hb_end_ns.load(std::memory_order_acquire);
    hb.missed_in_a_row = control_stats.missed_in_a_row.load(std::memory_order_relaxed);
    const std::int64_t now = now_ns();
    const std::uint32_t gen = sh.reset_generation.load(std::memory_order_acquire);
    if (gen != reset_seen) {
      reset_seen = gen;
      if (guard.trip() != runtime::GuardTrip::kNone && guard.reset(now, hb)) {
        sh.guard_trip.store(0, std::memory_order_release);
      }
    }
    if (sh.guard_trip.load(std::memory_order_relaxed) == 0) {
      const runtime::GuardTrip trip = guard.check(now, hb);
      if (trip != runtime::GuardTrip::kNone) {
        sh.guard_trip_ns.store(now, std::memory_order_relaxed);
        sh.guard_trip.store(static_cast<std::uint8_t>(trip), std::memory_order_release);
      }
    }
  });
}

hal::ActuatorCommand within_limits(hal::ActuatorCommand c, const control::ControllerParams& p, Shared& sh) {
  if (!std::isfinite(c.speed) || !std::isfinite(c.steer)) {
    sh.nonfinite_commands.fetch_add(1, std::memory_order_relaxed);
    return {0.0, 0.0};
  }
  c.speed = std::clamp(c.speed, 0.0, p.vehicle.speed_max);
  c.steer = std::clamp(c.steer, -p.vehicle.steer_max, p.vehicle.steer_max);
  return c;
}

// Reads the devices, publishes the ego state, and is the one place that talks to the
// motor controller: it forwards the control task's command unless the stall guard has
// tripped, the command is stale, or the process is shutting down; then it stops the
// truck itself.
void hal_task(Shared& sh, Setup& su) {
  const auto& spec = runtime::task(TaskId::kHalIo);
  const double dt = static_cast<double>(spec.period_ns) * 1e-9;
  const std::int64_t stale_ns = static_cast<std::int64_t>(su.cfg.runtime.stall_ms * 1e6);
  runtime::ControlledStop stop;
  bool commanded = false;
  EgoSample ego;
  periodic(sh, TaskId::kHalIo, spec.period_ns, spec.budget_ns, [&](std::int64_t release) {
    su.vehicle->advance_to(seconds_since(sh, release));
    hal::MotorStatus ms;
    if (su.vehicle->read(ms) == hal::HalStatus::kOk) {
      ego.speed_measured = ms.speed;
      ego.steer_measured = ms.steer;
      ego.faults = ms.faults;
    }
    if (su.vehicle->read(ego.odom) == hal::HalStatus::kOk) {
      sh.ego.store(ego);
    }
    const auto& tr = su.vehicle->truth();
    sh.truth.store({su.vehicle->time(), tr.px, tr.py, tr.yaw, tr.v, tr.steer});

    CommandSample c;
    const bool have = sh.command.load(c);
    const bool fresh = have && now_ns() - c.release_ns <= stale_ns;
    hal::ActuatorCommand out{};
    if (sh.shutting_down.load(std::memory_order_acquire)) {
      out = {0.0, ego.steer_measured};  // stop now; the speed loop brakes within traction
      sh.shutdown_stops.fetch_add(1, std::memory_order_relaxed);
    } else if (sh.guard_trip.load(std::memory_order_acquire) != 0 || (commanded && !fresh)) {
      if (!stop.active()) stop.start(ego.speed_measured, ego.steer_measured, su.cfg.runtime.stop_decel);
      out = stop.next(dt);
    } else if (fresh) {
      stop.clear();
      out = c.cmd;
    } else {
      return;  // control has not commanded yet: the actuators stay untouched
    }
    if (!g_armed.load(std::memory_order_acquire)) return;
    commanded = true;
    if (su.vehicle->send(within_limits(out, su.cfg.controller, sh)) != hal::HalStatus::kOk) {
      sh.hal_send_errors.fetch_add(1, std::memory_order_relaxed);
    }
  });
}

void control_task(Shared& sh, Setup& su) {
  const auto& spec = runtime::task(TaskId::kControl);
  const auto& rp = su.cfg.runtime;
  const double dt = su.cfg.controller.dt;
  runtime::ModeParams mp;
  mp.init_timeout_s = rp.init_timeout_s;
  mp.fallbacks_to_stop = rp.fallbacks_to_stop;
  runtime::ModeMachine machine(mp);
  runtime::ControlledStop stop, lead_stop, follow_stop;
  const bool lead_expected = rp.truck_index > 1;
  const bool follow_expected = rp.truck_index < rp.convoy_size;
  const bool leader = rp.truck_index == 1;
  bool stack_fallback = false;
  bool stall_injected = false;
  bool alloc_injected = false;
  std::uint32_t reset_seen = 0;
  int reset_pending = 0;
  hal::ActuatorCommand last{};
  EgoSample ego;
  bool have_ego = false;
  double target_speed = 0.0;
  bool ever_commanded = false;

  periodic(sh, TaskId::kControl, su.control_period_ns, spec.budget_ns, [&](std::int64_t release) {
    const double t = seconds_since(sh, release);
    if (su.inject_stall_at_s >= 0.0 && !stall_injected && t >= su.inject_stall_at_s) {
      stall_injected = true;  // fault injection: this activation hangs
      timespec ts{static_cast<time_t>(su.inject_stall_ns / 1'000'000'000),
                  static_cast<long>(su.inject_stall_ns % 1'000'000'000)};
      while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) == EINTR) {
      }
    }

    if (su.inject_alloc_at_s >= 0.0 && !alloc_injected && t >= su.inject_alloc_at_s) {
      alloc_injected = true;  // fault injection: the counter must see this
      auto* p = new std::array<double, 16>();
      asm volatile("" : : "g"(p) : "memory");
      delete p;
    }
    if (sh.ego.load(ego)) {
      have_ego = true;
    } else if (have_ego) {
      sh.seqlock_misses.fetch_add(1, std::memory_order_relaxed);
    }
    stack::StackInputs in;
    in.ego = ego.odom;
    // A neighbour counts while its last sample is younger than the timeout on our own
    // monotonic clock and DDS has not reported a missed deadline or lost liveliness
    // for it since.
    const std::int64_t now_mono = now_ns();
    const auto timeout_ns = static_cast<std::int64_t>(rp.neighbour_timeout_s * 1e9);
    auto neighbour = [&](runtime::Seqlock<NeighbourIn>& ch, int index, NeighbourIn& n) {
      if (!ch.load(n) || now_mono - n.recv_mono_ns > timeout_ns) return false;
      if (su.link && index >= 1 && index <= comms::kMaxTrucks) {
        const auto& ev = su.link->events();
        const auto i = static_cast<std::size_t>(index);
        if (ev.deadline_missed_ns[i].load(std::memory_order_acquire) > n.recv_mono_ns) return false;
        if (ev.liveliness_lost_ns[i].load(std::memory_order_acquire) > n.recv_mono_ns) return false;
      }
      return true;
    };
    NeighbourIn lead_in, follow_in;
    const bool lead_fresh = lead_expected && neighbour(sh.lead, rp.truck_index - 1, lead_in);
    const bool follow_fresh = follow_expected && neighbour(sh.follow, rp.truck_index + 1, follow_in);
    if (lead_fresh) in.lead = lead_in.report;
    if (follow_fresh) in.follow = follow_in.report;
    const control::Path* new_mission = nullptr;
    if (leader && sh.mission.read(new_mission)) su.stack->replace_path(*new_mission);
    LeaderIn cmd_in;
    const bool command_fresh = leader && sh.leader_cmd.load(cmd_in) && now_mono - cmd_in.recv_mono_ns <= 1'000'000'000;

    const std::uint32_t gen = sh.reset_generation.load(std::memory_order_acquire);
    if (gen != reset_seen) {
      reset_seen = gen;
      reset_pending = 25;  // the guard clears its latch on its own period; give it time
    }
    runtime::ModeInputs mi;
    mi.t = t;
    mi.ego_fresh = have_ego && t - ego.odom.t <= rp.ego_timeout_s;
    mi.hal_fault = have_ego && ego.faults != 0;
    mi.lead_expected = lead_expected;
    mi.lead_fresh = lead_fresh;
    mi.follow_expected = follow_expected;
    mi.follow_fresh = follow_fresh;
    mi.stack_fallback = stack_fallback;
    mi.guard_tripped = sh.guard_trip.load(std::memory_order_acquire) != 0;
    mi.stop_request = sh.shutting_down.load(std::memory_order_acquire);
    mi.reset_request = reset_pending > 0;
    if (reset_pending > 0) --reset_pending;
    const RunMode before = machine.mode();
    const RunMode mode = machine.update(mi);
    if (mode != before) {
      const std::size_t k = sh.mode_change_count.load(std::memory_order_relaxed);
      if (k < kMaxModeChanges) {
        sh.mode_changes[k] = {t, runtime::realtime_ns(), before, mode, machine.reason()};
        sh.mode_change_count.store(k + 1, std::memory_order_release);
      }
      if (before == RunMode::kSafeStop) reset_pending = 0;
    }
    sh.mode.store(static_cast<std::uint8_t>(mode), std::memory_order_relaxed);

    stack::StackOutputs out;
    hal::ActuatorCommand cmd{0.0, 0.0};
    switch (mode) {
      case RunMode::kInit:
      case RunMode::kWaitNeighbours:
        stop.clear();
        stack_fallback = false;
        break;  // hold still
      case RunMode::kConvoy:
      case RunMode::kDegraded: {
        if (!(lead_expected && !lead_fresh)) lead_stop.clear();
        if (!(follow_expected && !follow_fresh)) follow_stop.clear();
        // v_t: the station's for truck 1 (else the scenario's); the lead's for the rest,
        // passed down the convoy.
        if (leader) {
          // Once the station has spoken, silence from it means stop and wait.
          ever_commanded = ever_commanded || command_fresh;
          in.target_speed = command_fresh ? (cmd_in.kind == 0 ? cmd_in.target_speed : 0.0)
                                          : (ever_commanded ? 0.0 : sim::target_speed_at(su.scenario, t));
        } else {
          in.target_speed = lead_fresh ? lead_in.target_speed : 0.0;
        }
        // Never aim for more than this truck may drive (the scenario's, the station's or
        // a faster lead's v_t): a target the motor clamp forbids is a standing error.
        in.target_speed = std::min(in.target_speed, su.cfg.controller.vehicle.speed_max);
        target_speed = in.target_speed;
        if (target_speed > sh.target_speed_max.load(std::memory_order_relaxed)) {
          sh.target_speed_max.store(target_speed, std::memory_order_relaxed);
        }
        // Follower lost: drop its term (it is absent), slow down and wait for it.
        if (follow_expected && !follow_fresh) in.target_speed = 0.0;
        out = su.stack->step(in, t);
        stack_fallback = out.mode == stack::Mode::kFallback;
        cmd = out.cmd;
        // v_t 0 alone stops a first truck, but a middle truck's lead term keeps it with a
        // lead that does not know: the stop at runtime.stop_decel makes it wait, and its
        // lead then waits for it through its own follow term (the paper's tunnel case).
        if (follow_expected && !follow_fresh) {
          if (!follow_stop.active()) follow_stop.start(ego.speed_measured, cmd.steer, rp.stop_decel);
          cmd.speed = std::min(cmd.speed, follow_stop.next(dt).speed);
        }
        // Lead lost: we no longer know where it is. Stop at the deceleration limit, the
        // stack still steering along the path.
        if (lead_expected && !lead_fresh) {
          if (!lead_stop.active()) lead_stop.start(ego.speed_measured, cmd.steer, -su.cfg.controller.vehicle.accel_min);
          cmd.speed = std::min(cmd.speed, lead_stop.next(dt).speed);
        }
        if (leader && command_fresh && cmd_in.kind == 1 && mode == RunMode::kConvoy) {
          cmd = {std::max(0.0, cmd_in.target_speed), cmd_in.steer};  // joystick drives truck 1
        }
        break;
      }
      case RunMode::kSafeStop:
      case RunMode::kFault:
        lead_stop.clear();
        follow_stop.clear();
        if (!stop.active()) stop.start(ego.speed_measured, last.steer, rp.stop_decel);
        cmd = stop.next(dt);
        break;
    }
    cmd = within_limits(cmd, su.cfg.controller, sh);
    sh.own.store({ego.odom.t, ego.odom.px, ego.odom.py, ego.odom.yaw, ego.odom.v, ego.steer_measured,
                  out.accel, out.ego_s, target_speed, static_cast<std::uint8_t>(mode),
                  (mi.hal_fault ? 1u : 0u) | (mi.guard_tripped ? 2u : 0u)});
    last = cmd;
    sh.command.store({cmd, release});

    PlanSnapshot& ps = sh.plan.write_slot();
    ps.t = t;
    ps.n = su.stack->plan(ps.x);
    sh.plan.publish();

    const std::int64_t end = now_ns();
    (void)sh.log.try_push({t, static_cast<std::uint8_t>(mode), static_cast<std::uint8_t>(machine.reason()),
                           static_cast<std::uint8_t>(out.mode), static_cast<std::uint8_t>(out.status),
                           out.iterations, ego.odom.px, ego.odom.py, ego.odom.yaw, ego.odom.v, cmd.speed, cmd.steer,
                           out.ego_s, out.d_ref_lead, end - release});
    sh.hb_release_ns.store(release, std::memory_order_release);
    sh.hb_end_ns.store(end, std::memory_order_release);
  });
}

// Publishes our state and ground truth, and takes the station's command (truck 1).
// Neighbour states do not pass here: they arrive in the DDS listener (on_states).
void comms_task(Shared& sh, Setup& su) {
  const auto& spec = runtime::task(TaskId::kComms);
  const auto& rp = su.cfg.runtime;
  const auto self = static_cast<std::uint8_t>(rp.truck_index);
  const std::uint32_t convoy_id = su.link_convoy_id;
  std::uint32_t seq = 0;
  std::uint64_t own_version = 0;
  double last_sample_t = -1.0;
  std::uint32_t mission_seq = 0;     // the last mission offered
  std::uint32_t mission_driven = 0;  // the last mission accepted, reported to the station
  std::uint32_t clamped_seq = 0;     // the last command counted as clamped
  comms::LeaderCmd cmd;
  cmd.waypoints.reserve(512);
  periodic(sh, TaskId::kComms, su.control_period_ns, spec.budget_ns, [&](std::int64_t) {
    if (!su.link) return;
    OwnState own;
    // One message per new odometry sample. Control can run twice on one sample when
    // hal_io is late, and a repeat under a new sequence number is out of order to the
    // receivers (the convoy test caught exactly that under load).
    if (sh.own.version() != own_version && sh.own.load(own) && own.sample_t > last_sample_t) {
      own_version = sh.own.version();
      last_sample_t = own.sample_t;
      comms::WireState w;
      w.truck = self;
      w.convoy_id = convoy_id;
      w.seq = ++seq;
      w.sample_time_ns = sh.t0_real_ns + static_cast<std::int64_t>(own.sample_t * 1e9);
      w.px = own.px;
      w.py = own.py;
      w.yaw = own.yaw;
      w.speed = own.speed;
      w.steer = own.steer;
      w.accel = own.accel;
      w.path_s = own.path_s;
      w.target_speed = own.target_speed;
      w.mode = own.mode;
      w.faults = own.faults;
      w.mission_seq = mission_driven;
      (void)su.link->publish(w);
    }
    TruthSample tr;
    if (su.publish_truth && sh.truth.load(tr)) {
      comms::TruthState ts;
      ts.truck = self;
      ts.convoy_id = convoy_id;
      ts.sample_time_ns = sh.t0_real_ns + static_cast<std::int64_t>(tr.t * 1e9);
      ts.px = tr.px;
      ts.py = tr.py;
      ts.yaw = tr.yaw;
      ts.speed = tr.speed;
      ts.steer = tr.steer;
      ts.mode = sh.mode.load(std::memory_order_relaxed);
      (void)su.link->publish(ts);
    }
    const bool got = rp.truck_index == 1 && su.link->take_leader_command(cmd);
    const bool valid = got && cmd.convoy_id == convoy_id && std::isfinite(cmd.target_speed) &&
                       std::isfinite(cmd.steer) && cmd.target_speed >= 0.0 && cmd.target_speed <= 12.0 &&
                       (cmd.kind == 0 || cmd.kind == 1);
    if (got && !valid) sh.leader_commands_rejected.fetch_add(1, std::memory_order_relaxed);
    if (valid) {
      // Speed and steering beyond this truck's limits are clamped to them, not refused
      // (the wire allows 12 m/s, the fastest any truck may be configured for); counted.
      const auto& veh = su.cfg.controller.vehicle;
      const bool clamped = cmd.target_speed > veh.speed_max || (cmd.kind == 1 && std::abs(cmd.steer) > veh.steer_max);
      if (clamped && cmd.seq != clamped_seq) {  // once per command, not per re-send
        clamped_seq = cmd.seq;
        sh.leader_commands_clamped.fetch_add(1, std::memory_order_relaxed);
      }
      sh.leader_cmd.store({cmd.kind, std::min(cmd.target_speed, veh.speed_max),
                           std::clamp(cmd.steer, -veh.steer_max, veh.steer_max), now_ns()});
      if (cmd.kind == 0 && !cmd.waypoints.empty() && cmd.seq != mission_seq) {
        mission_seq = cmd.seq;
        // A new mission: waypoints through the same spline as scenario files. Not the
        // real-time path: this thread may allocate; control gets a finished Path.
        sim::PathSpec mission_spec;
        mission_spec.kind = sim::PathSpec::Kind::kWaypoints;
        bool ok = cmd.waypoints.size() >= 2;
        for (const auto& [x, y] : cmd.waypoints) {
          ok = ok && std::isfinite(x) && std::isfinite(y) && std::abs(x) < 1e5 && std::abs(y) < 1e5;
          mission_spec.waypoints.emplace_back(x, y);
        }
        if (ok) {
          control::Path& next = sh.mission.write_slot();
          sim::build_path(mission_spec, next);
          ok = next.usable();
          if (ok) {
            sh.mission.publish();
            mission_driven = cmd.seq;
          }
        }
        (ok ? sh.missions_received : sh.missions_rejected).fetch_add(1, std::memory_order_relaxed);
      }
    }
  });
}

// Runs on Cyclone's receive thread the moment neighbour states arrive: validate them in
// the neighbour table and hand the accepted ones to control through the seqlocks.
void on_states(void* ctx, const comms::WireState* states, int n, std::int64_t recv_mono, std::int64_t recv_real) {
  auto& c = *static_cast<ReceiveContext*>(ctx);
  Shared* shp = c.sh.load(std::memory_order_acquire);
  Setup* sup = c.su.load(std::memory_order_acquire);
  if (!shp || !sup) return;  // still in init: nothing to hand the samples to yet
  Shared& sh = *shp;
  if (!sh.go.load(std::memory_order_acquire) || !sh.running.load(std::memory_order_acquire)) return;
  const auto self = sup->cfg.runtime.truck_index;
  const double t = seconds_since(sh, recv_mono);
  for (int k = 0; k < n; ++k) {
    const comms::WireState& m = states[k];
    if (sup->table->offer(m, recv_mono, recv_real) != comms::NeighbourTable::Verdict::kAccepted) continue;
    sh.link_latency.record(recv_real - m.publish_time_ns);
    const NeighbourIn ni{comms::to_report(m, t, recv_real), recv_mono, m.target_speed, m.mode};
    (m.truck + 1 == self ? sh.lead : sh.follow).store(ni);
  }
}

// Not real-time: drains the log ring to the log file, prints the status line, pets the
// systemd watchdog while the control task is alive.
void telemetry_task(Shared& sh, Setup& su) {
  const auto& spec = runtime::task(TaskId::kTelemetry);
  std::int64_t last_status = 0;
  const bool watchdog = sd_watchdog_enabled(0, nullptr) > 0;
  auto drain = [&] {
    LogRecord r;
    while (sh.log.try_pop(r)) {
      if (!su.log) continue;
      std::fprintf(su.log, "%.3f,%s,%s,%u,%u,%d,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,%.3f,%.3f,%.1f\n", r.t,
                   runtime::to_string(static_cast<RunMode>(r.mode)),
                   runtime::to_string(static_cast<runtime::ModeReason>(r.reason)), r.stack_mode, r.status,
                   r.iterations, r.px, r.py, r.yaw, r.v, r.cmd_speed, r.cmd_steer, r.ego_s, r.d_ref,
                   static_cast<double>(r.exec_ns) * 1e-3);
    }
  };
  periodic(sh, TaskId::kTelemetry, spec.period_ns, spec.budget_ns, [&](std::int64_t release) {
    drain();
    if (watchdog && release - sh.hb_end_ns.load(std::memory_order_acquire) < 500'000'000) {
      sd_notify(0, "WATCHDOG=1");
    }
    const PlanSnapshot* p = nullptr;
    const bool new_plan = sh.plan.read(p);
    if (su.status && release - last_status >= 1'000'000'000) {
      last_status = release;
      EgoSample e;
      const bool have = sh.ego.load(e);
      const auto& cs = sh.stats[static_cast<std::size_t>(TaskId::kControl)];
      std::fprintf(stderr,
                   "convoyd: t=%.1f s mode=%s v=%.2f m/s plan_end=(%.1f, %.1f)%s control wake p99=%lld us "
                   "exec p99=%lld us missed=%llu\n",
                   seconds_since(sh, release), runtime::to_string(static_cast<RunMode>(sh.mode.load())),
                   have ? e.odom.v : 0.0, p->n ? p->x[static_cast<std::size_t>(p->n - 1)](0) : 0.0,
                   p->n ? p->x[static_cast<std::size_t>(p->n - 1)](1) : 0.0, new_plan ? "" : " (old)",
                   static_cast<long long>(cs.wakeup.percentile_us(0.99)),
                   static_cast<long long>(cs.exec.percentile_us(0.99)),
                   static_cast<unsigned long long>(cs.missed_deadlines.load()));
    }
  });
  drain();
  if (su.log) std::fflush(su.log);
}

// ---- init --------------------------------------------------------------------------

Setup init(const Options& o) {
  Setup su;
  if (o.hal != "mock") {
    throw StartupError{"--hal '" + o.hal +
                        "': no such HAL in this build; available: mock (the simulated truck). The SocketCAN "
                        "motor controller and IMU drivers are not built yet."};
  }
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
  if (o.truck > 0) su.cfg.runtime.truck_index = o.truck;
  if (o.convoy_size > 0) su.cfg.runtime.convoy_size = o.convoy_size;
  if (su.cfg.runtime.truck_index > su.cfg.runtime.convoy_size) {
    throw StartupError{"truck " + std::to_string(su.cfg.runtime.truck_index) + " is beyond the convoy size " +
                       std::to_string(su.cfg.runtime.convoy_size) + " (--truck / --convoy-size / " + o.config_file + ")"};
  }
  const auto& rp = su.cfg.runtime;
  su.control_period_ns = static_cast<std::int64_t>(std::llround(su.cfg.controller.dt * 1e9));
  if (o.profile_s < 0.0) throw StartupError{"--profile " + std::to_string(o.profile_s) + ": must be >= 0 s"};
  if (!o.inject_stall.empty()) {
    double at = 0, ms = 0;
    char tail = 0;
    if (std::sscanf(o.inject_stall.c_str(), "%lf:%lf%c", &at, &ms, &tail) != 2 || !(at >= 0) || !(ms > 0) ||
        ms > 60000) {
      throw StartupError{"--inject-stall '" + o.inject_stall + "': expected T:MS (seconds after start, stall in ms)"};
    }
    su.inject_stall_at_s = at;
    su.inject_stall_ns = static_cast<std::int64_t>(ms * 1e6);
  }

  su.inject_alloc_at_s = o.inject_alloc_s;

  su.mission = std::make_unique<control::Path>();
  sim::build_path(su.scenario.path, *su.mission);
  const int L = rp.convoy_size;
  const int i = rp.truck_index - 1;
  const auto starts = sim::start_poses(su.scenario, *su.mission, L, o.seed);

  stack::StackParams sp;
  sp.controller = su.cfg.controller;
  sp.neighbour_timeout_s = rp.neighbour_timeout_s;
  const bool knows_path = i == 0 || su.scenario.path_known_to_followers;
  su.stack = stack::make_convoy_stack(sp, knows_path ? su.mission.get() : nullptr);

  hal::mock::WorldParams wp;
  wp.seed = o.seed + static_cast<std::uint64_t>(i);
  wp.walls = su.scenario.walls;
  wp.columns = su.scenario.columns;
  wp.ground = su.scenario.ground;
  hal::mock::TruckParams tp;
  tp.wheelbase = su.cfg.controller.vehicle.wheelbase_m;
  tp.steer_max = su.cfg.controller.vehicle.steer_max;
  for (const auto& c : su.scenario.speed_caps) {
    if (c.truck == rp.truck_index) tp.speed_cap = c.max_speed;
  }
  su.vehicle = std::make_unique<hal::mock::MockVehicle>(wp, tp, starts[static_cast<std::size_t>(i)]);

  su.status = o.status;

  if (o.comms == "dds") {
    comms::LinkConfig lc;
    lc.domain = o.domain;
    if (!o.dds_config.empty()) {
      if (!std::ifstream(o.dds_config)) throw StartupError{o.dds_config + ": cannot open the DDS configuration"};
      lc.config_uri = "file://" + o.dds_config;
    } else if (const char* env = std::getenv("CYCLONEDDS_URI"); env && *env) {
      lc.config_uri = env;  // what Cyclone would have read; the fragment below adds to it
    }
    // Neighbour states are delivered on Cyclone's receive thread: on a loaded truck it
    // must not wait behind SCHED_OTHER work. Cyclone creates that thread
    // itself and fails to start when its scheduling is refused, so ask only when granted.
    // One receive thread: unicast reception would otherwise run on a second thread that
    // this setting does not reach.
    const int rx_prio = rp.dds_receive_priority;
    if (rx_prio > 0 && runtime::fifo_permitted(rx_prio)) {
      const std::string fragment =
          "<Threads><Thread name=\"recv\"><Scheduling><Class>realtime</Class><Priority>" + std::to_string(rx_prio) +
          "</Priority></Scheduling></Thread></Threads><Internal><MultipleReceiveThreads>false</MultipleReceiveThreads>"
          "</Internal>";
      // First: Cyclone takes the first <Thread name="recv"> it finds, and a fragment
      // after an unclosed one from the environment would land inside it.
      lc.config_uri = lc.config_uri.empty() ? fragment : fragment + "," + lc.config_uri;
    } else if (rx_prio > 0) {
      std::fprintf(stderr, "convoyd: warning: DDS receive thread: SCHED_FIFO %d not permitted (no CAP_SYS_NICE, "
                           "RLIMIT_RTPRIO or RT budget), running SCHED_OTHER\n", rx_prio);
    }
    lc.convoy_id = o.convoy_id;
    lc.self = rp.truck_index;
    lc.convoy_size = rp.convoy_size;
    lc.deadline_s = 3.0 * su.cfg.controller.dt;
    lc.write_truth = true;
    lc.read_leader_command = rp.truck_index == 1;
    lc.on_states = &on_states;
    lc.on_states_ctx = su.receive.get();  // filled in run(), before the first sample can count
    try {
      su.link = std::make_unique<comms::DdsLink>(lc);
    } catch (const comms::CommsError& e) {
      throw StartupError{e.what()};
    }
    // What the receive thread really runs at, not what was asked for. It names itself
    // once running, which can be after the link is up: wait up to a second for it.
    su.dds_receive_sched = runtime::thread_sched("recv", 1'000'000'000);
    if (su.dds_receive_sched.empty()) su.dds_receive_sched = "unknown: no thread named recv";
    su.table = std::make_unique<comms::NeighbourTable>(rp.truck_index, rp.convoy_size, o.convoy_id);
    su.link_convoy_id = o.convoy_id;
    su.publish_truth = true;
  } else if (o.comms != "off") {
    throw StartupError{"--comms '" + o.comms + "': expected dds or off"};
  }
  // Last: an earlier start-up error must not truncate an existing log.
  if (!o.log_file.empty()) {
    su.log_file.reset(std::fopen(o.log_file.c_str(), "w"));
    su.log = su.log_file.get();
    if (!su.log) throw StartupError{o.log_file + ": cannot open log file (" + std::strerror(errno) + ")"};
    su.log_buffer.resize(1 << 20);
    std::setvbuf(su.log, su.log_buffer.data(), _IOFBF, su.log_buffer.size());
    std::fprintf(su.log, "t,mode,reason,stack_mode,solve_status,iterations,px,py,yaw,v,cmd_speed,cmd_steer,ego_s,"
                         "d_ref_lead,exec_us\n");
  }
  return su;
}

int run(const Options& o) {
  // Signals are taken synchronously by the main thread only (sigtimedwait); every thread
  // started later inherits the mask, and Cyclone's threads block all signals themselves.
  // Linux queues a blocked signal even when its disposition is SIG_IGN (as for a job a
  // shell starts in the background), so sigtimedwait still sees it. Blocked before
  // start-up: a stop asked for while DDS comes up is kept and honoured on the first wait
  // (unblocked, SIG_IGN would discard it and SIGTERM would kill start-up half way).
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  Setup su;
  try {
    su = init(o);
  } catch (const StartupError& e) {
    std::fprintf(stderr, "convoyd: start-up failed: %s\n", e.message.c_str());
    return kExitStartup;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoyd: start-up failed: %s\n", e.what());
    return kExitStartup;
  }

  const runtime::ProcessSetup ps = runtime::prepare_process();
  for (const auto& w : ps.warnings) std::fprintf(stderr, "convoyd: warning: %s\n", w.c_str());

  auto sh = std::make_unique<Shared>();
  // The DDS link goes before the shared state it writes into (Cyclone waits for a
  // running listener when the link is deleted).
  struct LinkCloser {
    Setup& su;
    ~LinkCloser() { su.link.reset(); }
  } link_closer{su};
  su.receive->su.store(&su, std::memory_order_release);
  su.receive->sh.store(sh.get(), std::memory_order_release);
  std::array<runtime::ThreadSetup, runtime::kTaskCount> setups{};
  std::vector<std::thread> threads;
  threads.reserve(runtime::kTaskCount);
  for (const auto& spec : runtime::kTaskTable) {
    threads.emplace_back([&, spec] {
      setups[static_cast<std::size_t>(spec.id)] = runtime::prepare_thread(spec);
      // Each task function does its own set-up, then waits in periodic() for the run
      // switch: everything a task allocates for itself happens before the baseline.
      switch (spec.id) {
        case TaskId::kGuard: guard_task(*sh, su); break;
        case TaskId::kHalIo: hal_task(*sh, su); break;
        case TaskId::kControl: control_task(*sh, su); break;
        case TaskId::kComms: comms_task(*sh, su); break;
        case TaskId::kTelemetry: telemetry_task(*sh, su); break;
      }
    });
  }
  while (sh->prepared.load(std::memory_order_acquire) < static_cast<int>(runtime::kTaskCount)) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  bool any_rt_refused = false;
  for (std::size_t k = 0; k < runtime::kTaskCount; ++k) {
    if (!setups[k].warning.empty()) {
      std::fprintf(stderr, "convoyd: warning: task %.*s: %s\n", static_cast<int>(runtime::kTaskTable[k].name.size()),
                   runtime::kTaskTable[k].name.data(), setups[k].warning.c_str());
      any_rt_refused = any_rt_refused || (runtime::kTaskTable[k].priority > 0 && !setups[k].realtime);
    }
  }
  if (any_rt_refused) {
    std::fprintf(stderr, "convoyd: warning: real-time scheduling refused; running SCHED_OTHER without timing "
                         "guarantees (grant CAP_SYS_NICE / LimitRTPRIO, or an RT budget under cgroup v1)\n");
  }

  // The allocation counter proves itself before it is trusted.
  const bool counter_ok = runtime::alloc::self_test();
  if (runtime::alloc::available() && !counter_ok) {
    std::fprintf(stderr, "convoyd: allocation counter self-test failed; refusing to run unverified\n");
    sh->running = false;
    sh->go = true;
    for (auto& th : threads) th.join();
    return kExitInternal;
  }

  // ---- the switch to run: nothing below allocates until the tasks are joined. ----
  rusage ru0{};
  getrusage(RUSAGE_SELF, &ru0);
  const std::int64_t allocs0 = runtime::alloc::process_count();
  sh->t0_ns = now_ns() + 2'000'000;
  sh->t0_real_ns = runtime::realtime_ns() + 2'000'000;
  sh->hb_release_ns = sh->t0_ns + runtime::task(TaskId::kControl).offset_ns - su.control_period_ns;
  sh->hb_end_ns = sh->t0_ns + runtime::task(TaskId::kControl).offset_ns;
  g_armed.store(true, std::memory_order_release);
  sh->go.store(true, std::memory_order_release);
  sd_notify(0, "READY=1");

  const std::int64_t end_ns = o.profile_s > 0.0 ? sh->t0_ns + static_cast<std::int64_t>(o.profile_s * 1e9) : 0;
  int stop_signal = 0;
  for (;;) {
    timespec wait{0, 100'000'000};
    const int s = sigtimedwait(&sigs, nullptr, &wait);
    if (s == SIGINT || s == SIGTERM) {
      stop_signal = s;
      break;
    }
    if (s == SIGUSR1) sh->reset_generation.fetch_add(1, std::memory_order_acq_rel);
    if (end_ns && now_ns() >= end_ns) break;
  }
  // Stop command to the actuators, repeated for shutdown_stop_s so a lost frame does not
  // leave the truck running on its last setpoint.
  sh->shutting_down.store(true, std::memory_order_release);
  const auto hold = static_cast<long>(su.cfg.runtime.shutdown_stop_s * 1e9);
  timespec ts{hold / 1'000'000'000, hold % 1'000'000'000};
  while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
  }
  const std::int64_t run_end_ns = now_ns();
  sh->running.store(false, std::memory_order_release);
  for (auto& th : threads) th.join();
  const std::int64_t allocs = runtime::alloc::process_count() - allocs0;
  // Close DDS before reading what its listener wrote (the table, the latency
  // histogram): deleting the link waits for a listener call in progress.
  std::array<std::uint32_t, comms::kMaxTrucks + 1> deadline_missed{}, liveliness_lost{};
  std::uint64_t dds_write_errors = 0;
  if (su.link) {
    for (std::size_t i = 0; i <= static_cast<std::size_t>(comms::kMaxTrucks); ++i) {
      deadline_missed[i] = su.link->events().deadline_missed[i].load();
      liveliness_lost[i] = su.link->events().liveliness_lost[i].load();
    }
    dds_write_errors = su.link->write_errors();
    su.link.reset();
  }
  rusage ru1{};
  getrusage(RUSAGE_SELF, &ru1);
  // ---- report (allocates freely from here) ----

  const double seconds = static_cast<double>(run_end_ns - sh->t0_ns) * 1e-9;
  std::vector<runtime::TaskReport> reports;
  for (std::size_t k = 0; k < runtime::kTaskCount; ++k) {
    const auto& spec = runtime::kTaskTable[k];
    runtime::TaskReport r;
    r.spec = &spec;
    // control and comms run at the configured control period (0 in the table).
    r.period_ns = spec.id == TaskId::kControl || spec.id == TaskId::kComms ? su.control_period_ns : spec.period_ns;
    r.budget_ns = spec.budget_ns;
    r.realtime = setups[k].realtime;
    r.pinned = setups[k].pinned;
    r.stats = &sh->stats[k];
    reports.push_back(r);
  }
  const long majflt = ru1.ru_majflt - ru0.ru_majflt;
  const long minflt = ru1.ru_minflt - ru0.ru_minflt;
  const auto final_mode = static_cast<RunMode>(sh->mode.load());
  const std::size_t nchanges = sh->mode_change_count.load();

  if (o.profile_s > 0.0 || !o.profile_json.empty()) print_profile_table(stdout, reports, seconds);
  std::int64_t rt_allocs = 0;
  for (std::size_t k = 0; k < runtime::kTaskCount; ++k) {
    const TaskId id = runtime::kTaskTable[k].id;
    if (id == TaskId::kGuard || id == TaskId::kHalIo || id == TaskId::kControl) rt_allocs += sh->allocations[k];
  }
  std::printf("after init: %lld heap allocations on the real-time tasks, %lld in the process (%s), %ld major and %ld "
              "minor page faults; memory %s\n",
              static_cast<long long>(rt_allocs), static_cast<long long>(allocs),
              runtime::alloc::available() ? (counter_ok ? "counter self-test passed" : "counter self-test FAILED")
                                          : "not counted in sanitizer builds",
              majflt, minflt, ps.memory_locked ? "locked" : "NOT locked");
  std::printf("final mode %s; stall guard %s; %zu mode changes; vehicle %.2f m/s, %zu collisions\n",
              runtime::to_string(final_mode),
              runtime::to_string(static_cast<runtime::GuardTrip>(sh->guard_trip.load())), nchanges,
              su.vehicle->truth().v, su.vehicle->collisions());
  for (std::size_t k = 0; k < nchanges; ++k) {
    const ModeChange& m = sh->mode_changes[k];
    std::printf("  %8.3f s  %s -> %s (%s)\n", m.t, runtime::to_string(m.from), runtime::to_string(m.to),
                runtime::to_string(m.reason));
  }
  if (stop_signal) std::printf("stopped by %s\n", stop_signal == SIGINT ? "SIGINT" : "SIGTERM");

  if (!o.profile_json.empty()) {
    nlohmann::json j;
    j["duration_s"] = seconds;
    j["control_rate_hz"] = 1.0 / su.cfg.controller.dt;
    j["tasks"] = runtime::profile_json(reports);
    j["allocations_after_init"] = runtime::alloc::available() ? nlohmann::json(allocs) : nlohmann::json(nullptr);
    j["alloc_counter_self_test"] = counter_ok;
    j["major_faults_after_init"] = majflt;
    j["minor_faults_after_init"] = minflt;
    j["memory_locked"] = ps.memory_locked;
    j["final_mode"] = runtime::to_string(final_mode);
    j["guard_trip"] = runtime::to_string(static_cast<runtime::GuardTrip>(sh->guard_trip.load()));
    j["guard_trip_s"] = sh->guard_trip.load() ? nlohmann::json(seconds_since(*sh, sh->guard_trip_ns.load()))
                                              : nlohmann::json(nullptr);
    nlohmann::json changes = nlohmann::json::array();
    for (std::size_t k = 0; k < nchanges; ++k) {
      const ModeChange& m = sh->mode_changes[k];
      changes.push_back({{"t", m.t},
                         {"t_real_s", static_cast<double>(m.t_real_ns) * 1e-9},
                         {"from", runtime::to_string(m.from)},
                         {"to", runtime::to_string(m.to)},
                         {"reason", runtime::to_string(m.reason)}});
    }
    j["mode_changes"] = changes;
    j["truck"] = su.cfg.runtime.truck_index;
    j["convoy_size"] = su.cfg.runtime.convoy_size;
    j["t0_real_s"] = static_cast<double>(sh->t0_real_ns) * 1e-9;
    nlohmann::json per_task = nlohmann::json::object();
    for (std::size_t k = 0; k < runtime::kTaskCount; ++k) {
      per_task[std::string(runtime::kTaskTable[k].name)] = sh->allocations[k];
    }
    j["allocations_by_task"] = per_task;
    j["rt_allocations_after_init"] = runtime::alloc::available() ? nlohmann::json(rt_allocs) : nlohmann::json(nullptr);
    if (su.table) {
      nlohmann::json rej = nlohmann::json::object();
      for (std::size_t r = 0; r < comms::kRejectReasons; ++r) {
        rej[comms::to_string(static_cast<comms::Reject>(r))] = su.table->rejected(static_cast<comms::Reject>(r));
      }
      j["rejected"] = rej;
      nlohmann::json nb = nlohmann::json::array();
      for (int idx : {su.cfg.runtime.truck_index - 1, su.cfg.runtime.truck_index + 1}) {
        if (idx < 1 || idx > su.cfg.runtime.convoy_size) continue;
        const auto& slot = idx < su.cfg.runtime.truck_index ? su.table->lead() : su.table->follow();
        const auto i = static_cast<std::size_t>(idx);
        nb.push_back({{"truck", idx},
                      {"accepted", slot.accepted},
                      {"seq_gaps", slot.seq_gaps},
                      {"restarts", slot.restarts},
                      {"deadline_missed", deadline_missed[i]},
                      {"liveliness_lost", liveliness_lost[i]}});
      }
      j["neighbours"] = nb;
      j["link_latency_us"] = {{"p50", sh->link_latency.percentile_us(0.5)},
                              {"p99", sh->link_latency.percentile_us(0.99)},
                              {"max", static_cast<double>(sh->link_latency.max_ns()) / 1000.0},
                              {"mean", sh->link_latency.mean_us()},
                              {"samples", sh->link_latency.count()}};
      j["not_neighbour_samples"] = su.table->not_neighbour();
      j["dds_receive_thread"] = su.dds_receive_sched;
      j["dds_write_errors"] = dds_write_errors;
      j["missions_received"] = sh->missions_received.load();
      j["missions_rejected"] = sh->missions_rejected.load();
      j["leader_commands_rejected"] = sh->leader_commands_rejected.load();
      j["leader_commands_clamped"] = sh->leader_commands_clamped.load();
      j["target_speed_max"] = sh->target_speed_max.load();
    }
    j["log_dropped"] = sh->log.dropped();
    j["seqlock_misses"] = sh->seqlock_misses.load();  // ego reads that gave no consistent copy
    j["hal_send_errors"] = sh->hal_send_errors.load();
    j["nonfinite_commands"] = sh->nonfinite_commands.load();
    j["shutdown_stop_commands"] = sh->shutdown_stops.load();
    j["vehicle"] = {{"speed", su.vehicle->truth().v},
                    {"px", su.vehicle->truth().px},
                    {"py", su.vehicle->truth().py},
                    {"commands", su.vehicle->commands()},
                    {"last_command_speed", su.vehicle->last_command().speed},
                    {"collisions", su.vehicle->collisions()}};
    j["stop_signal"] = stop_signal == SIGINT ? "SIGINT" : stop_signal == SIGTERM ? "SIGTERM" : "";
    std::ofstream f(o.profile_json);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "convoyd: %s: cannot write the profile JSON\n", o.profile_json.c_str());
      return kExitInternal;
    }
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"convoyd: one truck's convoy stack as a statically scheduled real-time process"};
  app.add_option("--config", o.config_file, "truck config (YAML; names its controller file)")->capture_default_str();
  app.add_option("--hal", o.hal, "hardware backend: mock (the simulated truck)")->required();
  app.add_option("--scenario", o.scenario_file, "scenario: path, target speed, world (mock HAL)")
      ->capture_default_str();
  app.add_option("--profile", o.profile_s, "run this many seconds, then print the timing table and exit");
  app.add_option("--profile-json", o.profile_json, "write the timing figures and run summary as JSON");
  app.add_option("--log", o.log_file, "write one CSV record per control period");
  app.add_flag("--status", o.status, "print a status line every second (stderr)");
  app.add_option("--seed", o.seed, "mock HAL noise seed")->capture_default_str();
  app.add_option("--inject-stall", o.inject_stall,
                 "fault injection: T:MS stalls the control task once, T s after start, for MS ms");
  app.add_option("--truck", o.truck, "this truck's place in the convoy (overrides truck.index)");
  app.add_option("--convoy-size", o.convoy_size, "trucks in the convoy (overrides truck.convoy_size)");
  app.add_option("--convoy-id", o.convoy_id, "convoy id; also the DDS partitions convoy-<id> and convoy-<id>.truck-<index>")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS XML (config/dds/loopback.xml, config/dds/mesh.xml)");
  app.add_option("--comms", o.comms, "neighbour link: dds or off")->capture_default_str();
  app.add_option("--inject-alloc", o.inject_alloc_s,
                 "fault injection: one heap allocation in the control task T s after start");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitStartup;
  }
  return run(o);
}
