#pragma once
// Either per-truck stack (ours at any compiled horizon, or the paper's base controller)
// behind one call, so the simulator and convoyd pick it from configuration. Built at
// init; step() is the stack's own and allocates nothing.
#include <memory>
#include <span>

#include "convoy/control/base_controller.hpp"
#include "convoy/stack/truck_stack.hpp"

namespace convoy::stack {

class AnyStack {
 public:
  virtual ~AnyStack() = default;
  virtual StackOutputs step(const StackInputs& in, double t) = 0;
  // The latest plan (predicted states, now to the horizon) into `out`; returns the
  // number written, 0 for a stack without a plan (the base controller).
  virtual int plan(std::span<control::State> out) const = 0;
  // A new mission path (ours only; false for the base controller).
  virtual bool replace_path(const control::Path& p) = 0;
  // For fault injection only: the next `solves` solves report divergence through the
  // solver's own failure path (control::ConvoyController::inject_divergence). False for
  // the base controller, which has no solver.
  virtual bool inject_solver_divergence(int solves) = 0;
  // How far ahead of the speed now the setpoint must run to drive the actuators' lag [s]
  // (StackParams::speed_lead_s).
  [[nodiscard]] virtual double speed_lead_s() const = 0;
};

// Ours, at the horizon in p.controller.horizon (20, 40 or 80).
[[nodiscard]] std::unique_ptr<AnyStack> make_convoy_stack(const StackParams& p, const control::Path* path);
// The paper's base controller.
[[nodiscard]] std::unique_ptr<AnyStack> make_base_stack(const control::BaseParams& b, const StackParams& p,
                                                        const control::Path* path);

}  // namespace convoy::stack
