#pragma once
// convoyd's static schedule: every thread the process runs after init, with the function
// it runs, its period, priority, CPU and budget (ArduPilot's SCHED_TASK(fn, hz, max_us)).
//
// Priorities follow rate-monotonic order with one exception on purpose: the stall guard
// is above everything, so a control task spinning at its priority cannot starve the
// thing that stops the truck. hal_io sits above control because it is short and its
// period is shorter. CPU 1 belongs to control alone, so it never queues behind another
// real-time task; guard, hal_io and perception share CPU 0 with the kernel's housekeeping, the DDS
// threads and telemetry, all of which they preempt (the mock backend's world thread is
// not pinned and runs SCHED_OTHER wherever there is room). The guard on
// another CPU than control also keeps watching when the control CPU is wedged.
// perception runs SCHED_FIFO 50 on CPU 0: below the DDS receive thread (55, the
// neighbours' states are short and late ones cost gap), hal_io and the guard, which all
// preempt it; a revolution's work (mask, grid, check: a few hundred microseconds) comes
// once per 100 ms, and its 5 ms period only drains the socket. cloud_out, like comms, is
// SCHED_OTHER: it hands a cloud to Cyclone, which allocates.
// comms runs SCHED_OTHER: a FIFO publisher was measured to double the neighbours'
// publish-to-receive latency (the receiver's wake-up queues behind a FIFO sender instead
// of preempting it). comms is outside the allocation-free path (Cyclone allocates per
// sample), so it feeds control nothing but seqlocks. Neighbour states arrive on
// Cyclone's receive thread (the reader's listener), not through this task.
// Phases: hal_io releases first and publishes a fresh ego state; control follows 1 ms
// later, so it neither queues behind hal_io nor works on a 5 ms old sample; the guard
// checks half a hal_io period later, away from both. telemetry and the logger run
// SCHED_OTHER wherever there is room.
#include <array>
#include <cstddef>
#include <cstdint>

#include "convoy/runtime/task_table.hpp"

namespace convoy::convoyd {

struct Process;

enum class TaskId : std::uint8_t { kGuard, kHalIo, kControl, kPerception, kComms, kCloudOut, kTelemetry, kLogger };
inline constexpr std::size_t kTaskCount = 8;

// The task functions (one file each): set up, then run periodic() until the process stops.
void guard_task(Process& p);
void hal_io_task(Process& p);
void control_task(Process& p);
void perception_task(Process& p);
void comms_task(Process& p);
void cloud_out_task(Process& p);
void telemetry_task(Process& p);
void logger_task(Process& p);

struct Task {
  TaskId id;
  void (*run)(Process&);
  runtime::TaskSpec spec;
  bool realtime_path;  // held to "no allocation after init" by the allocation proof
};

inline constexpr std::array<Task, kTaskCount> kSchedule{{
    {.id = TaskId::kGuard, .run = &guard_task,
     .spec = {.name = "guard", .period_ns = 5'000'000, .priority = 90, .cpu = 0, .budget_ns = 200'000,
              .offset_ns = 2'500'000,
              .does = "stall guard: checks the control task's heartbeat and latches a controlled stop"},
     .realtime_path = true},
    {.id = TaskId::kHalIo, .run = &hal_io_task,
     .spec = {.name = "hal_io", .period_ns = 5'000'000, .priority = 85, .cpu = 0, .budget_ns = 1'000'000,
              .offset_ns = 0,
              .does = "reads odometry, motor, servo and IMU, publishes the ego state, gates and sends the command"},
     .realtime_path = true},
    {.id = TaskId::kControl, .run = &control_task,
     .spec = {.name = "control", .period_ns = 0, .priority = 80, .cpu = 1, .budget_ns = 10'000'000,
              .offset_ns = 1'000'000,
              .does = "the truck's step (mode machine, references, iLQR, limits), command, log record"},
     .realtime_path = true},
    {.id = TaskId::kPerception, .run = &perception_task,
     .spec = {.name = "perception", .period_ns = 5'000'000, .priority = 50, .cpu = 0, .budget_ns = 3'000'000,
              .offset_ns = 4'000'000,
              .does = "drains the LiDAR; per revolution: masks the neighbours, obstacle grid, LiDAR check of their claims"},
     .realtime_path = true},
    {.id = TaskId::kComms, .run = &comms_task,
     .spec = {.name = "comms", .period_ns = 0, .priority = 0, .cpu = 0, .budget_ns = 5'000'000,
              .offset_ns = 3'000'000,
              .does = "publishes this truck's state and sim truth, takes the station's command (DDS; allocates inside Cyclone)"},
     .realtime_path = false},
    {.id = TaskId::kCloudOut, .run = &cloud_out_task,
     .spec = {.name = "cloud_out", .period_ns = 5'000'000, .priority = 0, .cpu = -1, .budget_ns = 0,
              .offset_ns = 4'500'000,
              .does = "publishes the newest masked cloud as sensor_msgs/PointCloud2 (DDS; allocates inside Cyclone)"},
     .realtime_path = false},
    {.id = TaskId::kTelemetry, .run = &telemetry_task,
     .spec = {.name = "telemetry", .period_ns = 100'000'000, .priority = 0, .cpu = -1, .budget_ns = 0,
              .offset_ns = 50'000'000, .does = "systemd watchdog, status line"},
     .realtime_path = false},
    // Its own thread, so that a slow disk (an SD card's fdatasync can take 100s of ms)
    // delays the log and never the watchdog.
    {.id = TaskId::kLogger, .run = &logger_task,
     .spec = {.name = "logger", .period_ns = 100'000'000, .priority = 0, .cpu = -1, .budget_ns = 0,
              .offset_ns = 75'000'000,
              .does = "drains the field log's rings, encodes and writes the log (MCAP or CSV), syncs and rotates it"},
     .realtime_path = false},
}};

[[nodiscard]] constexpr const Task& task(TaskId id) { return kSchedule[static_cast<std::size_t>(id)]; }

// The table is in TaskId order and its priorities keep the guard on top.
static_assert([] {
  for (std::size_t i = 0; i < kTaskCount; ++i) {
    if (static_cast<std::size_t>(kSchedule[i].id) != i) return false;
  }
  for (const auto& t : kSchedule) {
    if (t.id != TaskId::kGuard && t.spec.priority >= kSchedule[0].spec.priority) return false;
    if (t.spec.priority < 0 || t.spec.priority > 99) return false;
  }
  return true;
}());

}  // namespace convoy::convoyd
