#include "convoy/stack/truck.hpp"

#include <algorithm>
#include <cmath>

namespace convoy::stack {

namespace {
ModeParams mode_params(const TruckParams& p) {
  ModeParams mp;
  mp.init_timeout_s = p.init_timeout_s;
  mp.fallbacks_to_stop = p.fallbacks_to_stop;
  return mp;
}
}  // namespace

Truck::Truck(const TruckParams& p, const control::ControllerParams& controller, std::unique_ptr<AnyStack> stack)
    : p_(p),
      controller_(controller),
      stack_(std::move(stack)),
      machine_(mode_params(p)),
      lead_expected_(p.index > 1),
      follow_expected_(p.index < p.convoy_size),
      leader_(p.index == 1) {}

bool Truck::fresh(const NeighbourInput& n, double t) const {
  if (!n.heard || n.link_lost) return false;
  const double received_t = static_cast<double>(n.heard->received_ns) * 1e-9;
  if (!(t - received_t <= p_.neighbour_timeout_s)) return false;
  // A sample from the future beyond a microsecond is not trusted either.
  const double age = t - n.heard->state.t_sample;
  return age >= -1e-6 && age <= p_.neighbour_timeout_s;
}

TruckOutputs Truck::step(const TruckInputs& in) {
  TruckOutputs out;
  out.lead_fresh = lead_expected_ && fresh(in.lead, in.t);
  out.follow_fresh = follow_expected_ && fresh(in.follow, in.t);
  out.lead_trusted = !(lead_expected_ && in.lead.untrusted);
  out.follow_trusted = !(follow_expected_ && in.follow.untrusted);
  if (leader_ && in.new_mission && stack_->replace_path(in.new_mission->path)) mission_seq_ = in.new_mission->seq;

  ModeInputs mi;
  mi.t = in.t;
  mi.ego_fresh = in.ego.have && in.t - in.ego.odom.t <= p_.ego_timeout_s;
  mi.hal_fault = in.ego.have && (in.ego.faults & hal::fault::kDevice) != 0;
  mi.hal_link_lost = in.ego.have && (in.ego.faults & hal::fault::kLink) != 0;
  mi.pose_jump = in.ego.have && (in.ego.odom.faults & hal::fault::kPoseJump) != 0;
  mi.lead_expected = lead_expected_;
  mi.lead_fresh = out.lead_fresh;
  mi.follow_expected = follow_expected_;
  mi.follow_fresh = out.follow_fresh;
  mi.lead_untrusted = !out.lead_trusted;
  mi.follow_untrusted = !out.follow_trusted;
  mi.stack_fallback = stack_fallback_;
  mi.planner_active = planner_active_;
  mi.guard_tripped = in.guard_tripped;
  mi.stop_request = in.stop_request;
  mi.reset_request = in.reset_request;
  mi.impostor = in.impostor;
  out.previous = machine_.mode();
  out.mode = machine_.update(mi);
  out.reason = machine_.reason();
  out.mode_changed = out.mode != out.previous;

  const hal::ActuatorCommand cmd = within_limits(drive(in, out));
  last_ = cmd;
  out.cmd = cmd;
  out.target_speed = target_speed_;

  const hal::Odometry& o = in.ego.odom;
  out.own_valid = in.ego.have;
  NeighbourState& own = out.own;
  own.t_sample = o.t;
  own.px = o.px;
  own.py = o.py;
  own.yaw = o.yaw;
  own.v = o.v;
  own.steer = in.ego.steer_measured;
  own.accel = out.stack.accel;
  own.path_s = out.stack.ego_s;
  own.target_speed = target_speed_;
  own.mode = static_cast<std::uint8_t>(out.mode);
  own.faults = (mi.hal_fault ? 1u : 0u) | (mi.guard_tripped ? 2u : 0u) | (mi.hal_link_lost ? 4u : 0u);
  own.mission_seq = mission_seq_;
  return out;
}

double Truck::choose_target_speed(const TruckInputs& in, bool command_fresh, bool lead_fresh) {
  double v_t = 0.0;
  if (leader_) {
    // Truck 1 drives the station's v_t, or the configured mission's until the station
    // speaks; once it has spoken, its silence means stop and wait.
    ever_commanded_ = ever_commanded_ || command_fresh;
    if (command_fresh) {
      v_t = in.command.kind == LeaderCommand::Kind::kSpeed ? in.command.target_speed : 0.0;
    } else {
      v_t = ever_commanded_ ? 0.0 : in.mission_target_speed;
    }
  } else {
    v_t = lead_fresh ? in.lead.heard->state.target_speed : 0.0;  // passed down the convoy
  }
  // Never aim above this truck's own limit: a target the motor clamp forbids is a
  // standing error.
  v_t = std::min(v_t, controller_.vehicle.speed_max);
  counters_.target_speed_max = std::max(counters_.target_speed_max, v_t);
  return v_t;
}

hal::ActuatorCommand Truck::drive(const TruckInputs& in, TruckOutputs& out) {
  const double dt = controller_.dt;
  // An untrusted neighbour is driven as a lost one: its state is not used.
  const bool lead_usable = out.lead_fresh && out.lead_trusted;
  const bool follow_usable = out.follow_fresh && out.follow_trusted;
  const bool lead_lost = lead_expected_ && !lead_usable;
  const bool follow_lost = follow_expected_ && !follow_usable;
  switch (out.mode) {
    case RunMode::kInit:
    case RunMode::kWaitNeighbours:
      stop_.clear();
      command_stop_.clear();
      last_target_ = 0.0;
      stack_fallback_ = false;
      planner_active_ = false;
      return {0.0, 0.0};  // hold still
    case RunMode::kSafeStop:
    case RunMode::kFault:
      lead_stop_.clear();
      follow_stop_.clear();
      planner_active_ = false;
      if (!stop_.active()) stop_.start(in.ego.speed_measured, last_.steer, p_.stop_decel);
      return stop_.next(dt);
    case RunMode::kConvoy:
    case RunMode::kPlanner:
    case RunMode::kDegraded:
      break;
  }
  if (!lead_lost) lead_stop_.clear();
  if (!follow_lost) follow_stop_.clear();
  const bool command_fresh =
      leader_ && in.command.heard && in.t - in.command.received_t <= p_.leader_command_timeout_s;
  target_speed_ = choose_target_speed(in, command_fresh, lead_usable);

  StackInputs si;
  si.ego = in.ego.odom;
  if (lead_usable) si.lead = in.lead.heard->state;
  if (follow_usable) si.follow = in.follow.heard->state;
  si.lead_expected = lead_expected_;
  // Follower lost: its term is dropped (it is absent); slow down and wait for it.
  si.target_speed = follow_lost ? 0.0 : target_speed_;
  si.grid = in.grid;
  out.stack = stack_->step(si, in.t);
  stack_fallback_ = out.stack.mode == Mode::kFallback;
  planner_active_ = out.stack.planner.active;
  hal::ActuatorCommand cmd = out.stack.cmd;
  // v_t 0 alone stops a first truck, but a middle truck's lead term keeps it with a lead
  // that does not know: the stop at stop_decel makes it wait, and its lead then waits for
  // it through its own follow term (the paper's tunnel case).
  if (follow_lost) {
    if (!follow_stop_.active()) follow_stop_.start(in.ego.speed_measured, cmd.steer, p_.stop_decel);
    cmd.speed = std::min(cmd.speed, follow_stop_.next(dt).speed);
  }
  // Lead lost: where it is is unknown. Stop at the deceleration limit, still steering
  // along the path.
  // Both stops at the limit below: the ramp leads the speed loop by speed_lead_s, as the
  // stack's setpoints do, so the loop's lag behind its setpoint is driven, not added to
  // the stop.
  auto brake_at_limit = [&](ControlledStop& stop) {
    const double decel = -controller_.vehicle.accel_min;
    if (!stop.active()) stop.start(in.ego.speed_measured - decel * stack_->speed_lead_s(), cmd.steer, decel);
    cmd.speed = std::min(cmd.speed, stop.next(dt).speed);
  };
  if (lead_lost) brake_at_limit(lead_stop_);
  // A commanded stop (v_t 0: the station's or the mission's for truck 1, passed down the
  // convoy to the others) brakes at the deceleration limit, still steering along the
  // path, and holds the truck standing: the convoy cost alone eases into a stop over
  // metres and creeps at the end (a quadratic speed error, weighed against acceleration).
  // Every truck brakes as soon as it hears the stop, so gaps shrink by no more than a
  // message's delay at the speed; a lead braking harder than that is a lead whose lost
  // messages stop its follower the same way (lead_lost above).
  // Only a stop from a target above 0: a convoy starting up passes its first v_t down one
  // truck at a time, and a follower not told yet must not hold still for it.
  // A lost lead's v_t of 0 is not a command: lead_stop_ above stops the truck for it. After
  // the joystick, its speed counts as the last target: the station's silence then stops
  // a truck the joystick left moving.
  const bool joystick = command_fresh && in.command.kind == LeaderCommand::Kind::kJoystick;
  const bool stop_commanded =
      target_speed_ <= 0.0 && !joystick && !lead_lost && (command_stop_.active() || last_target_ > 0.0);
  last_target_ = joystick ? std::max(0.0, in.command.target_speed) : target_speed_;
  if (stop_commanded) {
    brake_at_limit(command_stop_);
  } else {
    command_stop_.clear();
  }
  // The operator's joystick overrides the local planner as it does the convoy controller.
  if (joystick && (out.mode == RunMode::kConvoy || out.mode == RunMode::kPlanner)) {
    cmd = {std::max(0.0, in.command.target_speed), in.command.steer};  // the joystick drives truck 1
  }
  return cmd;
}

hal::ActuatorCommand Truck::within_limits(hal::ActuatorCommand c) {
  if (!std::isfinite(c.speed) || !std::isfinite(c.steer)) {
    ++counters_.nonfinite_commands;
    return {0.0, 0.0};
  }
  const auto& v = controller_.vehicle;
  c.speed = std::clamp(c.speed, 0.0, v.speed_max);
  c.steer = std::clamp(c.steer, -v.steer_max, v.steer_max);
  return c;
}

}  // namespace convoy::stack
