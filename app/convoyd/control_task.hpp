#pragma once
// The control task: once per control period, gathers the truck's inputs from the
// channels, calls stack::Truck::step (the same object the simulator runs), and hands the
// command to hal_io, the state to comms and the record to the logger. A class so that
// tests can drive single activations without threads (tests/unit/test_hosts.cpp).
#include <cstdint>

#include "convoy/stack/truck_record.hpp"
#include "convoyd/process.hpp"

namespace convoy::convoyd {

class ControlTask {
 public:
  explicit ControlTask(Process& p);

  // One activation released at `release_ns` (CLOCK_MONOTONIC).
  void activate(std::int64_t release_ns);

 private:
  stack::NeighbourInput neighbour(lockfree::Seqlock<stack::HeardState>& ch, int index);
  void inject_faults(double t);
  // What the period's log record names by reference, and the step's own time.
  struct Logged {
    bool mission_taken;
    std::uint32_t mission_seq;
    bool grid_used;
    std::uint64_t grid_seq;
    std::int64_t step_ns;
    std::int64_t real_ns;  // CLOCK_REALTIME as the activation started
  };
  void record(const stack::TruckInputs& in, const stack::TruckOutputs& out, const Logged& logged,
              std::int64_t release_ns);

  Process& p_;
  stack::Truck& truck_;
  bool leader_;
  EgoSample ego_{};
  bool have_ego_ = false;
  std::uint32_t reset_seen_ = 0;
  int reset_pending_ = 0;
  bool stall_injected_ = false, alloc_injected_ = false;
  const perception::ObstacleGrid* grid_ = nullptr;  // the grid slot read last (the reader's)
  fieldlog::Period period_{};      // the log record, filled in place (it is large for the stack)
  std::uint64_t period_count_ = 0;
};

}  // namespace convoy::convoyd
