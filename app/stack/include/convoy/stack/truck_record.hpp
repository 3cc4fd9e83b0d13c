#pragma once
// The truck step's inputs and outputs as the field log records them
// (fieldlog::Period), and the inputs back from a record. One pair of conversions, so
// that what convoyd logs and what `convoy-log replay` feeds the truck are the same
// numbers bit for bit.
#include "convoy/fieldlog/records.hpp"
#include "convoy/stack/truck.hpp"

namespace convoy::stack {

// The inputs half of `r`. The new mission and the grid are recorded by reference (their
// own records carry them): r.mission_taken / r.mission_seq and r.grid_used / r.grid_seq
// are the caller's to set.
void record_inputs(const TruckInputs& in, fieldlog::Period& r);
// The outputs half of `r`, and the first states of the plan.
void record_outputs(const TruckOutputs& out, std::span<const control::State> plan, fieldlog::Period& r);
// The inputs of a recorded period but the mission and the grid (the caller's).
[[nodiscard]] TruckInputs inputs_from(const fieldlog::Period& r);

}  // namespace convoy::stack
