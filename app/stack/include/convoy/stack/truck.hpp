#pragma once
// THE TRUCK: every decision one truck makes in one control period, as one pure object.
//
//   Truck::step(TruckInputs) -> TruckOutputs
//
// In: time, the ego estimate and motor feedback, each neighbour as last delivered, the
// station's command, a new mission, and the process's own flags (stall guard, stop,
// reset). Out: the actuator command (finite, within limits), the state to publish, the
// mode and why, and what the log records. It reads no clock, socket or file.
//
// Three hosts call exactly this: convoyd's control task (app/convoyd/control_task.cpp),
// the lock-step simulator (app/sim), and tests. The `hosts` test feeds one recorded input
// sequence through the first two and requires identical commands.
//
// Fixed allocation: construct at init; step() allocates nothing, locks nothing, throws
// nothing.
#include <cstdint>
#include <memory>
#include <span>

#include "convoy/control/path.hpp"
#include "convoy/hal/types.hpp"
#include "convoy/stack/any_stack.hpp"
#include "convoy/stack/controlled_stop.hpp"
#include "convoy/stack/mode_machine.hpp"
#include "convoy/stack/neighbour_state.hpp"

namespace convoy::stack {

struct TruckParams {
  int index = 1;        // 1 = the first truck (the leader)
  int convoy_size = 1;
  double ego_timeout_s = 0.1;        // odometry older than this latches SAFE_STOP [s]
  double neighbour_timeout_s = 0.5;  // a neighbour older than this is lost [s]
  double init_timeout_s = 5.0;       // INIT without odometry this long is a FAULT [s]
  int fallbacks_to_stop = 25;        // consecutive stack fallbacks that latch SAFE_STOP
  double stop_decel = 3.0;           // controlled stop and follower-lost stop [m/s^2]
  double leader_command_timeout_s = 1.0;  // station silence after which truck 1 stops [s]
  // Degrade, don't stop: a neighbour lost (silent; an untrusted one is not driven beside)
  // leaves the truck driving on for degrade_s at degrade_speed_factor of its v_t, behind
  // what it can see of the truck ahead at a time gap of degrade_time_gap_s; then it stops.
  // degrade_s 0: it stops at once.
  double degrade_s = 10.0;              // [s]
  double degrade_speed_factor = 0.5;    // [-] of v_t
  double degrade_time_gap_s = 1.0;      // [s] behind the truck ahead, beyond K
};

struct EgoInput {
  bool have = false;  // an odometry sample has arrived at all
  hal::Odometry odom{};
  double speed_measured = 0.0;  // motor controller's wheel speed [m/s]
  double steer_measured = 0.0;  // servo angle [rad]
  std::uint32_t faults = 0;     // hal::fault bits of the motor controller and the servo
};

// The station's command to truck 1, as last accepted (already within this truck's limits).
struct LeaderCommand {
  enum class Kind : std::uint8_t { kSpeed = 0, kJoystick = 1 };
  bool heard = false;
  Kind kind = Kind::kSpeed;
  double target_speed = 0.0;  // [m/s]
  double steer = 0.0;         // [rad], joystick only
  double received_t = 0.0;    // [s] mission clock
};

// A mission sent by the station: the path truck 1 drives from now on.
struct Mission {
  control::Path path;
  std::uint32_t seq = 0;  // the station's command that carried it
};

struct TruckInputs {
  double t = 0.0;  // [s] mission clock: this control activation
  EgoInput ego;
  NeighbourInput lead, follow;
  LeaderCommand command;                // truck 1 only
  const Mission* new_mission = nullptr;  // truck 1 only; copied, not kept
  double mission_target_speed = 0.0;    // v_t of the configured mission at t, for truck 1
                                        // until the station speaks
  bool guard_tripped = false;  // the stall guard has latched
  bool stop_request = false;   // the process is stopping (SIGINT/SIGTERM)
  bool reset_request = false;  // the operator asks to leave SAFE_STOP
  bool impostor = false;       // another sender published as this truck (own_index) within the last second
  // Perception's latest obstacle grid (StackInputs::grid); invalid: no obstacle information.
  control::OccupancyView grid{};
};

struct TruckOutputs {
  hal::ActuatorCommand cmd{};  // finite, within the vehicle limits
  NeighbourState own{};        // what this truck publishes...
  bool own_valid = false;      // ...once it has an ego state at all: never a made-up one
  RunMode mode = RunMode::kInit;
  ModeReason reason = ModeReason::kNone;  // of the last transition
  bool mode_changed = false;
  RunMode previous = RunMode::kInit;      // before this step
  bool lead_fresh = false, follow_fresh = false;
  bool lead_trusted = true, follow_trusted = true;  // NeighbourInput::untrusted, negated
  double target_speed = 0.0;  // v_t this period [m/s]
  StackOutputs stack{};       // the controller's own outputs (default when it did not run)
};

struct TruckCounters {
  std::uint64_t nonfinite_commands = 0;  // commands that were not finite and became a stop
  double target_speed_max = 0.0;         // the highest v_t aimed for [m/s]
};

class Truck {
 public:
  // `stack`: ours or the base controller (any_stack.hpp), built for this truck.
  Truck(const TruckParams& p, const control::ControllerParams& controller, std::unique_ptr<AnyStack> stack);

  TruckOutputs step(const TruckInputs& in);

  // The latest plan (now to the horizon) into `out`; the number of states written.
  int plan(std::span<control::State> out) const { return stack_->plan(out); }
  [[nodiscard]] const TruckCounters& counters() const { return counters_; }
  [[nodiscard]] RunMode mode() const { return machine_.mode(); }
  [[nodiscard]] const TruckParams& params() const { return p_; }
  // For fault injection only (convoy-sim's `solver_divergence` fault): the next `solves`
  // solves of this truck's controller report divergence, through the same path a real
  // divergence takes (fallback command, then SAFE_STOP after fallbacks_to_stop). False
  // for the base controller.
  bool inject_solver_divergence(int solves) { return stack_->inject_solver_divergence(solves); }

  // Decided here and nowhere else: a neighbour counts while its last sample arrived within
  // the timeout on our clock, is itself no older than that, and the transport has not
  // reported the link lost since.
  [[nodiscard]] bool fresh(const NeighbourInput& n, double t) const;

 private:
  hal::ActuatorCommand drive(const TruckInputs& in, TruckOutputs& out);
  double choose_target_speed(const TruckInputs& in, bool command_fresh, bool lead_fresh);
  hal::ActuatorCommand within_limits(hal::ActuatorCommand c);
  // Degrade with the lead lost: the speed the gap to what is ahead allows (see truck.cpp).
  double lead_lost_speed_cap(const TruckInputs& in, double v_deg);

  TruckParams p_;
  control::ControllerParams controller_;
  std::unique_ptr<AnyStack> stack_;
  ModeMachine machine_;
  ControlledStop stop_, lead_stop_, follow_stop_;
  ControlledStop command_stop_;  // v_t 0: a commanded stop, at the deceleration limit
  double last_target_ = 0.0;     // v_t of the last driving period (the joystick's speed after one)
  bool lead_expected_, follow_expected_, leader_;
  bool stack_fallback_ = false;  // the last step fell back: an input of the mode machine
  bool planner_active_ = false;  // the last step's planner drove: an input of the mode machine
  bool ever_commanded_ = false;  // the station has spoken at least once
  double target_speed_ = 0.0;
  // Degrade: since when each neighbour has been silent (-1: it is not), the v_t driven
  // when it fell silent, the free road and path end the stack saw last period, and
  // whether the gap has the truck standing.
  double lead_silent_since_ = -1.0, follow_silent_since_ = -1.0;
  double lead_back_since_ = -1.0, follow_back_since_ = -1.0;  // heard again since (-1: silent or never lost)
  double lead_v_t_ = 0.0, follow_v_t_ = 0.0;  // the given v_t when each fell silent
  double given_v_t_ = 0.0;                     // the v_t given before any silence
  double follow_zero_since_ = -1.0;            // a DEGRADED follower has asked for 0 since
  double free_road_m_ = control::kNaN, path_left_m_ = control::kNaN;
  bool gap_holds_still_ = false;
  std::uint32_t mission_seq_ = 0;
  hal::ActuatorCommand last_{};
  TruckCounters counters_;
};

}  // namespace convoy::stack
