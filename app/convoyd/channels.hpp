#pragma once
// Everything that crosses between convoyd's threads (but the other trucks' sim truth for
// the mock's world thread: Setup::scene, made before the backend): one typed channel per direction,
// each named with its one writer and its readers. Seqlock: a small latest value. Triple
// buffer: a big snapshot. SPSC ring: a stream. No locks, no allocation after init.
#include <array>
#include <atomic>
#include <cstdint>

#include "convoy/comms/station_check.hpp"
#include "convoy/control/bicycle_model.hpp"
#include "convoy/fieldlog/records.hpp"
#include "convoy/hal/lidar.hpp"
#include "convoy/hal/types.hpp"
#include "convoy/lockfree/seqlock.hpp"
#include "convoy/lockfree/triple_buffer.hpp"
#include "convoy/perception/obstacle_grid.hpp"
#include "convoy/runtime/histogram.hpp"
#include "convoy/runtime/spsc_ring.hpp"
#include "convoy/stack/truck.hpp"
#include "convoyd/schedule.hpp"

namespace convoy::convoyd {

struct EgoSample {  // hal_io -> control
  hal::Odometry odom{};
  double speed_measured = 0.0;  // motor controller's wheel speed [m/s]
  double steer_measured = 0.0;  // servo angle [rad]
  std::uint32_t faults = 0;     // motor controller's and servo's fault bits
  hal::ImuSample imu{};         // the newest IMU sample (for the log; the truck does not use it yet)
};

struct CommandSample {  // control -> hal_io
  hal::ActuatorCommand cmd{};
  std::int64_t release_ns = 0;  // the control activation that computed it
};

struct LeaderIn {  // comms -> control (truck 1): the station's newest command
  stack::LeaderCommand::Kind kind = stack::LeaderCommand::Kind::kSpeed;
  double target_speed = 0.0, steer = 0.0;  // already within this truck's limits
  std::int64_t recv_mono_ns = 0;
};

// comms -> logger: a mission the station sent, as offered to control (fixed size for the ring).
struct MissionLog {
  double t = 0.0;
  std::uint32_t seq = 0;
  bool accepted = false;
  int n = 0;
  std::array<double, fieldlog::kMaxMissionWaypoints> x{}, y{};
};

inline constexpr int kMaxPlan = 81;
struct PlanSnapshot {  // control -> telemetry
  double t = 0.0;
  int n = 0;
  std::array<control::State, kMaxPlan> x{};
};

struct ModeChange {
  double t;
  std::int64_t t_real_ns;
  stack::RunMode from, to;
  stack::ModeReason reason;
};
inline constexpr std::size_t kMaxModeChanges = 256;

struct MaskedCloud {  // perception -> cloud_out: one revolution without the neighbours
  std::int64_t stamp_ns = 0;  // CLOCK_MONOTONIC of the scan's first firing
  std::uint64_t seq = 0;      // the scan's
  hal::LidarCloud cloud;      // reserved at init for hal::kMaxScanPoints (perception::reserve_cloud)
};

struct NeighbourTrust {  // perception -> control: the LiDAR check's verdicts
  bool untrusted[2] = {false, false};  // [perception::Side]: lead, follower
  std::uint64_t scan_seq = 0;
  double t = 0.0;  // the scan's mission time [s]
};

struct Channels {
  lockfree::Seqlock<EgoSample> ego;              // hal_io -> control
  lockfree::Seqlock<CommandSample> command;      // control -> hal_io
  lockfree::Seqlock<hal::GroundTruth> truth;     // hal_io -> comms (simulated backends)
  lockfree::Seqlock<stack::HeardState> lead, follow;  // DDS receive thread -> control
  lockfree::Seqlock<stack::NeighbourState> own;  // control -> comms: what we publish
  lockfree::Seqlock<LeaderIn> leader_cmd;        // comms -> control (truck 1)
  lockfree::TripleBuffer<stack::Mission> mission;  // comms -> control: a new mission (truck 1)
  // The field log's streams, each to the logger task (app/fieldlog/records.hpp). A full
  // ring drops the record and counts it; it never blocks its writer.
  runtime::SpscRing<fieldlog::Period, 1024> log;              // control -> logger: every period
  // 16 grids: 1.6 s of a logger held up by the disk (1 MiB).
  runtime::SpscRing<perception::ObstacleGrid, 16> grid_log;   // perception -> logger: every grid published
  runtime::SpscRing<fieldlog::NeighbourRx, 1024> rx_log;      // DDS receive thread -> logger: every sample offered
  runtime::SpscRing<fieldlog::StationCommand, 64> station_log;  // comms -> logger: every station command taken
  runtime::SpscRing<MissionLog, 4> mission_log;               // comms -> logger: every mission offered
  runtime::SpscRing<fieldlog::CanFrame, 4096> can_log;        // hal_io (the CAN bus) -> logger: every frame (~8 s)
  lockfree::TripleBuffer<PlanSnapshot> plan;     // control -> telemetry
  lockfree::TripleBuffer<MaskedCloud> cloud;     // perception -> cloud_out
  lockfree::TripleBuffer<perception::ObstacleGrid> grid;  // perception -> control (the local planner's)
  lockfree::Seqlock<NeighbourTrust> trust;       // perception -> control
  std::atomic<std::uint64_t> grid_seq{0};        // control -> report: the newest grid control took
  // control -> report (read after the join): every mode change, in order.
  std::array<ModeChange, kMaxModeChanges> mode_changes{};
  std::atomic<std::size_t> mode_change_count{0};
  std::atomic<std::uint8_t> mode{0};             // control -> comms, telemetry, report

  // control -> guard: the heartbeat.
  std::atomic<std::int64_t> hb_release_ns{0}, hb_end_ns{0};
  // guard -> control, hal_io: a latched runtime::GuardTrip, and when.
  std::atomic<std::uint8_t> guard_trip{0};
  std::atomic<std::int64_t> guard_trip_ns{0};
  // main (SIGUSR1) -> guard, control: a reset request, counted.
  std::atomic<std::uint32_t> reset_generation{0};
};

// The process's life, one value for every thread: tasks set themselves up in kStarting,
// run in kRunning, command the stop in kStopping and leave their loops at kStopped.
// kAborted: init failed after the threads were made; they leave without running.
enum class Lifecycle : std::uint8_t { kStarting, kRunning, kStopping, kStopped, kAborted };

// Per-task timing and allocation counts, each written by its own task.
struct TaskCounters {
  std::array<runtime::TaskStats, kTaskCount> stats;
  std::array<std::atomic<std::int64_t>, kTaskCount> allocations{};  // after init, updated every activation
};

// Algorithm 1 as the control task saw it, for the report. Written by control only.
struct PlannerCounters {
  std::atomic<std::uint64_t> periods_checked{0};  // the convoy trajectory was checked against a grid
  std::atomic<std::uint64_t> periods_active{0};   // the local planner drove
  std::atomic<std::uint64_t> periods_no_path{0};  // ...without a path free for the stopping distance: braking
  std::atomic<std::uint64_t> entries{0};          // changes into mode PLANNER
  std::atomic<std::uint64_t> grid_stale{0};       // periods whose newest grid was older than 0.3 s: not used
  runtime::LatencyHistogram step_ns;              // the truck's step while the planner drove
};

// The perception task's counters, for the report.
struct PerceptionCounters {
  std::atomic<std::uint64_t> scans{0};        // revolutions processed
  std::atomic<std::uint64_t> points_in{0}, points_kept{0};
  std::atomic<std::uint64_t> non_finite{0}, overflow{0};
  std::atomic<std::uint64_t> invalid_input{0};  // scans not placed: bad pose or times, or the scan 0.3 s from the pose
  std::atomic<std::uint64_t> imu_stale{0};      // scans placed without the gyro (its sample 0.1 s from the pose)
  std::atomic<std::uint64_t> trust_stale{0};    // control periods whose newest verdict was older than 0.5 s
  std::atomic<std::uint32_t> occupied_cells{0};  // in the newest grid
  struct Side {
    std::atomic<std::uint64_t> agrees{0}, disagrees{0}, unknown{0};  // the check's verdicts
    std::atomic<std::uint64_t> removed{0};  // points masked on its footprint and shadow
    std::atomic<bool> untrusted_now{false};
  };
  std::array<Side, 2> side;  // [perception::Side]
};

// The field log as the logger task keeps it, for the status line and the report.
struct LogStatus {
  std::atomic<bool> failed{false};        // a write failed: logging stopped, the truck drives on
  std::array<char, 256> error{};          // why (written once, before `failed` is set)
  std::atomic<std::uint64_t> records{0};  // messages written
  std::atomic<std::uint64_t> bytes{0};    // in all files
  std::atomic<std::uint32_t> files{0};    // files started (rotation)
  std::atomic<std::uint64_t> dropped{0};  // records the real-time tasks could not hand over (full rings)
};

// Counters of things that went wrong or were refused, for the report.
struct FaultCounters {
  std::atomic<std::uint64_t> hal_send_errors{0};   // hal_io
  std::atomic<std::uint64_t> nonfinite_at_hal{0};  // hal_io: a non-finite command refused
  std::atomic<std::uint64_t> shutdown_stops{0};    // hal_io
  std::atomic<std::uint64_t> seqlock_misses{0};    // control: no consistent ego copy
  std::atomic<std::uint32_t> missions_received{0}, missions_rejected{0};  // comms
  std::atomic<std::uint32_t> leader_commands_rejected{0}, leader_commands_clamped{0};  // comms
  std::array<std::atomic<std::uint64_t>, comms::kCommandRejectReasons> leader_command_rejections{};  // comms, by reason
  // DDS receive thread: the last sample someone else sent as this truck (own_index), our
  // CLOCK_MONOTONIC (0: never), and how many.
  std::atomic<std::int64_t> impostor_mono_ns{0};
  std::atomic<std::uint64_t> impostor_samples{0};
  runtime::LatencyHistogram link_latency;  // DDS receive thread: neighbour publish -> receive
};

}  // namespace convoy::convoyd
