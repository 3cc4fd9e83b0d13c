#pragma once
// What convoyd's tasks share: the set-up made in init (read-only while running), the
// channels between them, the lifecycle, and the counters. One object, built in init.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "convoy/comms/cloud_link.hpp"
#include "convoy/comms/dds_link.hpp"
#include "convoy/comms/neighbour_table.hpp"
#include "convoy/config/truck_config.hpp"
#include "convoy/control/path.hpp"
#include "convoy/fieldlog/field_log.hpp"
#include "convoy/hal/backend.hpp"
#include "convoy/hal/lidar/vlp16_driver.hpp"
#include "convoy/perception/pipeline.hpp"
#include "convoy/sim/scenario.hpp"
#include "convoy/stack/truck.hpp"
#include "convoyd/channels.hpp"

namespace convoy::convoyd {

// Fault injection for the tests (--inject-stall, --inject-alloc).
struct Injection {
  double stall_at_s = -1.0;
  std::int64_t stall_ns = 0;
  double alloc_at_s = -1.0;
};

struct Process;
// The motor controller's CAN frames into the field log: hal_io's bus calls it, it copies
// the frame into the logger's ring. Made before the backend; finds the process once it runs.
struct CanLogTap final : hal::CanTap {
  std::atomic<Process*> process{nullptr};
  void on_frame(std::uint32_t id, std::uint8_t len, const std::uint8_t* data, std::int64_t t_mono_ns,
                bool received) noexcept override;
};

// Where Cyclone's receive callback finds the process: made before the link (a stable
// address), filled once the run switch is near.
struct ReceiveContext {
  std::atomic<Process*> process{nullptr};
};

// Made in init; the tasks read it and own the parts named theirs.
struct Setup {
  config::TruckConfig cfg;
  sim::Scenario scenario;
  std::unique_ptr<control::Path> mission;
  std::unique_ptr<stack::Truck> truck;       // control's
  // The backend's CAN bus shows it every frame (null without an MCAP log); declared before
  // the backend, so it outlives it.
  std::unique_ptr<CanLogTap> can_tap;
  std::unique_ptr<hal::Backend> backend;      // hal_io's
  std::int64_t control_period_ns = 20'000'000;
  Injection inject;
  std::vector<char> log_buffer;  // before the FILE that uses it, so it outlives it
  struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, FileCloser> log;  // the logger's CSV (--log FILE.csv); null otherwise
  std::unique_ptr<fieldlog::FieldLogWriter> field_log;  // the logger's MCAP (--log FILE.mcap, --log-dir); null otherwise
  [[nodiscard]] bool logging() const { return log != nullptr || field_log != nullptr; }
  bool status = false;
  std::string dds_config_uri;                  // the link's Cyclone configuration, with the receive thread's scheduling
  std::string dds_security_dir;                // the DDS Security identity; empty: --no-security
  std::string dds_user_config_uri;             // the user's alone (--dds-config or CYCLONEDDS_URI): the cloud writer's
  std::string dds_receive_sched;                // what Cyclone's receive thread runs at
  std::unique_ptr<comms::NeighbourTable> table;  // the DDS receive thread's
  std::unique_ptr<ReceiveContext> receive = std::make_unique<ReceiveContext>();
  // After the table and the receive context its listener uses: destroyed before them
  // (deleting the link waits for a listener call in progress).
  std::unique_ptr<comms::DdsLink> link;        // null with --comms off
  std::uint32_t convoy_id = 1;
  // Mock HAL: the other trucks' simulated truth (comms writes, the backend's world thread
  // reads it for its simulated LiDAR). Made here so its address is fixed before configure.
  std::unique_ptr<lockfree::Seqlock<hal::SceneTrucks>> scene = std::make_unique<lockfree::Seqlock<hal::SceneTrucks>>();
  bool simulated_hal = false;  // the backend is the mock
  std::unique_ptr<hal::lidar::Vlp16Driver> lidar;       // perception's; null with perception off
  std::unique_ptr<perception::Pipeline> perception;     // perception's
  std::unique_ptr<comms::PointCloudWriter> cloud_writer;  // cloud_out's; null without DDS
};

struct Process {
  explicit Process(Setup& s) : setup(s) {}
  Setup& setup;
  Channels ch;
  TaskCounters tasks;
  FaultCounters faults;
  PerceptionCounters perception;
  PlannerCounters planner;
  LogStatus log;
  std::atomic<Lifecycle> life{Lifecycle::kStarting};
  std::atomic<int> tasks_ready{0};
  std::atomic<int> tasks_finished{0};  // tasks whose loop has ended (the logger drains last)
  std::int64_t t0_ns = 0;       // CLOCK_MONOTONIC at mission time 0, set before kRunning
  std::int64_t t0_real_ns = 0;  // CLOCK_REALTIME at the same instant (message sample times)

  [[nodiscard]] Lifecycle lifecycle() const { return life.load(std::memory_order_acquire); }
  [[nodiscard]] double seconds_since_start(std::int64_t t_ns) const {
    return static_cast<double>(t_ns - t0_ns) * 1e-9;
  }
};

// Runs `body(release_ns)` every period from the common start until the process stops,
// measuring wake-up latency, run time and deadlines into the task's histograms.
template <class Body>
void periodic(Process& p, TaskId id, std::int64_t period_ns, Body&& body);

}  // namespace convoy::convoyd

#include "convoyd/periodic.hpp"
