#pragma once
// The controller side of a truck: path, references and iLQR for one control period.
// stack::Truck (truck.hpp) wraps it with the truck's policy (mode machine, v_t, lost
// neighbours, limits); hosts call the Truck, not this.
//
//   step(inputs, t) -> outputs
//
// It never reads a clock, a socket or a file. Fixed allocation: construct at init, then
// step() allocates nothing.
#include <cstdint>
#include <memory>
#include <optional>

#include "convoy/control/convoy_controller.hpp"
#include "convoy/control/path.hpp"
#include "convoy/hal/types.hpp"
#include "convoy/stack/breadcrumbs.hpp"
#include "convoy/stack/neighbour_state.hpp"

namespace convoy::stack {

struct StackInputs {
  hal::Odometry ego{};
  // Fresh neighbours only (Truck decides freshness); absent when lost or not there.
  std::optional<NeighbourState> lead;     // truck i-1
  std::optional<NeighbourState> follow;   // truck i+1
  bool lead_expected = false;             // this truck has a truck i-1 (not the first)
  double target_speed = 0.0;              // v_t [m/s], from the mission (leader command)
};

enum class Mode : std::uint8_t {
  kConvoy,    // normal: convoy iLQR on the path
  kLeadLost,  // a follower without a fresh lead report: controlled stop on its path
  kFallback,  // invalid input or solver failure this period: braking, steering held
};
[[nodiscard]] const char* to_string(Mode m);

struct StackParams {
  control::ControllerParams controller{};
  double breadcrumb_spacing_m = 0.5;  // followers' path resolution [m]
  // Look-ahead into the plan for the setpoints, compensating the actuators' lag [s].
  double speed_lead_s = 0.12;
  double steer_lead_s = 0.04;
  // A neighbour's report older than this is stale [s]: five control periods, four
  // messages lost in a row at the link's 50 Hz (or a latency that long). A fresh report
  // is brought to now holding its speed and steering, and the controller's horizon holds
  // them too (the paper's prediction). A stale one is not trusted that far: its steering
  // is dropped (held over a long age it draws a circle the truck is not driving, and at
  // 90 % loss that fed a lateral oscillation back and forth between the trucks until they
  // left the road), and a lead is taken to have braked at the deceleration limit since
  // its report went stale, the worst a follower must be ready for. Up to this age
  // nothing changes, so a link that delivers (the paper's environments) runs as before.
  double stale_after_s = 0.1;
  // v_t and the speed setpoint are capped at controller.vehicle.speed_max.
};

struct StackOutputs {
  hal::ActuatorCommand cmd{};
  Mode mode = Mode::kConvoy;
  control::SolveStatus status = control::SolveStatus::kInvalidInput;
  int iterations = 0;
  double ego_s = 0.0;          // arc length on this truck's path [m]
  double d_ref_lead = 0.0;     // [m], 0 without a lead
  double accel = 0.0;          // commanded acceleration this period [m/s^2]
  bool lead_used = false;
  bool follow_used = false;
};

template <int N>
class TruckStack {
 public:
  // `path`: a predefined path (the leader's mission path, or a path every truck knows).
  // Without one the truck builds its path from the lead truck's reported positions.
  TruckStack(const StackParams& p, const control::Path* path);

  StackOutputs step(const StackInputs& in, double t);
  // Drives `p` from now on (the station sent a new mission). No allocation.
  void replace_path(const control::Path& p) {
    path_.replace(p);
    ego_s_ = control::kNaN;  // project afresh
  }

  // For fault injection only: control::ConvoyController::inject_divergence.
  void inject_solver_divergence(int solves) { controller_.inject_divergence(solves); }

  [[nodiscard]] const control::Path& path() const { return path_.path(); }
  [[nodiscard]] const control::ConvoyController<N>& controller() const { return controller_; }

 private:
  std::optional<control::NeighbourState> predicted(const std::optional<NeighbourState>& r, double t, bool is_lead) const;

  StackParams params_;
  ConvoyPath path_;
  control::ConvoyController<N> controller_;
  double ego_s_ = control::kNaN;
};

}  // namespace convoy::stack
