#pragma once
// The static schedule of convoyd: every thread the process runs after init, with its
// period, priority, CPU and time budget, fixed at compile time (ArduPilot's SCHED_TASK
// table, PX4's work-queue table). Threads are created once, in init, from this table.
#include <array>
#include <cstdint>
#include <string_view>

namespace convoy::runtime {

enum class TaskId : std::uint8_t { kGuard, kHalIo, kControl, kComms, kTelemetry };
inline constexpr std::size_t kTaskCount = 5;

struct TaskSpec {
  TaskId id;
  std::string_view name;
  // Release period [ns]. 0 = the period comes from configuration at init (the control
  // rate is a controller parameter, control.period_s).
  std::int64_t period_ns;
  int priority;   // SCHED_FIFO priority 1..99; 0 = SCHED_OTHER (not real-time)
  int cpu;        // CPU to pin to; -1 = not pinned
  std::int64_t budget_ns;  // run time above this counts as an overrun; 0 = period
  std::int64_t offset_ns;  // release phase after the common start
  std::string_view does;
};

// Priorities follow rate-monotonic order with one exception on purpose: the stall guard
// is above everything so that a control task spinning at its priority cannot starve the
// thing that stops the truck. The HAL I/O task sits above control because it is short
// and its period is shorter. CPU 1 belongs to the control task alone, so it never
// queues behind another real-time task; the guard and the HAL task share CPU 0 with the
// kernel's housekeeping, the DDS threads (comms) and the telemetry writer, all of which
// they preempt. The guard on another CPU than control also keeps watching when the
// control CPU is wedged. comms runs SCHED_OTHER on purpose: measured, a FIFO publisher
// doubled the neighbours' publish-to-receive latency (p50 95-172 us against 49-74 us),
// because the receiving side's wake-up queues behind a FIFO sender instead of
// preempting it. comms is not part of the allocation-free path (Cyclone DDS allocates
// per sample), so it feeds control nothing but seqlocks. Neighbour states arrive on
// Cyclone's receive thread (the reader's listener), not through this task.
// Phases: the HAL task releases first and publishes a fresh ego state; control follows
// 1 ms later, so it neither queues behind the HAL task nor works on a 5 ms old sample;
// the guard checks half a HAL period later, away from both.
inline constexpr std::array<TaskSpec, kTaskCount> kTaskTable{{
    {TaskId::kGuard, "guard", 5'000'000, 90, 0, 200'000, 2'500'000,
     "stall guard: checks the control task's heartbeat and latches a controlled stop"},
    {TaskId::kHalIo, "hal_io", 5'000'000, 85, 0, 1'000'000, 0,
     "reads odometry and motor status, publishes the ego state, gates and sends the actuator command"},
    {TaskId::kControl, "control", 0, 80, 1, 10'000'000, 1'000'000,
     "mode machine, per-truck stack step (references, iLQR), actuator command, log record"},
    {TaskId::kComms, "comms", 0, 0, 0, 5'000'000, 3'000'000,
     "publishes this truck's state and sim truth, takes the station's command (DDS; allocates inside Cyclone)"},
    {TaskId::kTelemetry, "telemetry", 100'000'000, 0, -1, 0, 50'000'000,
     "drains log records to the log file, systemd watchdog"},
}};

[[nodiscard]] constexpr const TaskSpec& task(TaskId id) { return kTaskTable[static_cast<std::size_t>(id)]; }

// The table is in TaskId order and its priorities keep the guard on top.
static_assert([] {
  for (std::size_t i = 0; i < kTaskCount; ++i) {
    if (static_cast<std::size_t>(kTaskTable[i].id) != i) return false;
  }
  for (const auto& t : kTaskTable) {
    if (t.id != TaskId::kGuard && t.priority >= kTaskTable[0].priority) return false;
    if (t.priority < 0 || t.priority > 99) return false;
  }
  return true;
}());

}  // namespace convoy::runtime
