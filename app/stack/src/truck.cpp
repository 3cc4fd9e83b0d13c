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
      lead_silent_since_ = follow_silent_since_ = lead_back_since_ = follow_back_since_ = -1.0;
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
  const bool command_fresh =
      leader_ && in.command.heard && in.t - in.command.received_t <= p_.leader_command_timeout_s;
  const double live_v_t = choose_target_speed(in, command_fresh, lead_usable);
  target_speed_ = live_v_t;

  // Degrade, don't stop. A silent neighbour (its messages lost; not an untrusted one,
  // whose claims the LiDAR contradicts: that truck is not driven beside) leaves the truck
  // driving on for degrade_s at degrade_speed_factor of the v_t it was given when the
  // neighbour fell silent (never above a live v_t, where it has one: a station's stop
  // reaches a truck whose follower is silent), with the lead silent behind what it can
  // see of the truck ahead (lead_lost_speed_cap). It publishes that v_t, which its
  // followers take as always; its lead, hearing it DEGRADED, drives at degrade_speed_factor
  // of the v_t it is given (below), so the two slow together. A neighbour heard again for less
  // than kBackForS is still the silence it was when it goes silent again: its bound and
  // its v_t go on (a link that flaps neither restarts the bound nor halves the speed
  // twice); while it is heard the truck drives as usual.
  constexpr double kBackForS = 1.0;
  const bool lead_silent = lead_expected_ && !out.lead_fresh;
  const bool follow_silent = follow_expected_ && !out.follow_fresh;
  auto track = [&](bool silent, double& since, double& back_since, double& v_t) {
    if (silent) {
      back_since = -1.0;
      if (since < 0.0) {
        since = in.t;
        v_t = given_v_t_;
      }
    } else if (since >= 0.0) {
      if (back_since < 0.0) back_since = in.t;
      if (in.t - back_since >= kBackForS) since = -1.0;
    }
  };
  const bool lead_was_silent = lead_silent_since_ >= 0.0;
  track(lead_silent, lead_silent_since_, lead_back_since_, lead_v_t_);
  track(follow_silent, follow_silent_since_, follow_back_since_, follow_v_t_);
  if (lead_silent && !lead_was_silent) gap_holds_still_ = false;
  const bool degrade_lead =
      lead_silent && out.lead_trusted && p_.degrade_s > 0.0 && in.t - lead_silent_since_ < p_.degrade_s;
  const bool degrade_follow =
      follow_silent && out.follow_trusted && p_.degrade_s > 0.0 && in.t - follow_silent_since_ < p_.degrade_s;
  // The v_t this truck is given, before any degrade: what a silence starting next period
  // scales. Not while a silence goes on, nor while the lead's v_t is unknown.
  if (!lead_silent && !follow_silent && lead_silent_since_ < 0.0 && follow_silent_since_ < 0.0) given_v_t_ = live_v_t;
  if (degrade_lead) target_speed_ = p_.degrade_speed_factor * std::min(lead_v_t_, controller_.vehicle.speed_max);
  if (degrade_follow) target_speed_ = std::min(target_speed_, p_.degrade_speed_factor * follow_v_t_);
  // A follower heard DEGRADED: this truck drives at degrade_speed_factor of the v_t it is
  // given (its lead's live one, or the one it had when its lead fell silent; not the
  // follower's, which is ours passed down: that would feed back), unless its lead is heard
  // DEGRADED too, whose v_t is scaled already. One that asks for 0 for longer than the
  // neighbour timeout while we are given more (it stands, its bound ran out, or for a lead
  // it distrusts), or stands for good (SAFE_STOP or FAULT: it waits for an operator), is
  // waited for as a follower lost for good: the convoy stays together for whoever comes.
  // (The timeout's hold lets a station's resume reach it first: it asks for 0 one message
  // longer than we do.)
  bool follow_waits = false;
  const double given_now = degrade_lead ? lead_v_t_ : live_v_t;
  if (follow_usable) {
    const NeighbourState& f = in.follow.heard->state;
    const bool lead_degraded =
        lead_usable && in.lead.heard->state.mode == static_cast<std::uint8_t>(RunMode::kDegraded);
    const bool follow_degraded = f.mode == static_cast<std::uint8_t>(RunMode::kDegraded);
    if (follow_degraded && !lead_degraded) {
      target_speed_ = std::min(target_speed_, p_.degrade_speed_factor * given_now);
    }
    const bool asks_zero = follow_degraded && !(f.target_speed > 0.0) && given_now > 0.0;
    if (!asks_zero) {
      follow_zero_since_ = -1.0;
    } else if (follow_zero_since_ < 0.0) {
      follow_zero_since_ = in.t;
    }
    follow_waits = (asks_zero && in.t - follow_zero_since_ > p_.neighbour_timeout_s) ||
                   f.mode == static_cast<std::uint8_t>(RunMode::kSafeStop) ||
                   f.mode == static_cast<std::uint8_t>(RunMode::kFault);
  } else {
    follow_zero_since_ = -1.0;
  }
  const bool lead_stops = lead_lost && !degrade_lead;
  const bool follow_stops = (follow_lost && !degrade_follow) || follow_waits;
  if (!lead_stops) lead_stop_.clear();
  if (!follow_stops) follow_stop_.clear();
  // Waiting for its follower, the truck says so: its own lead waits for it in turn.
  if (follow_stops) target_speed_ = 0.0;
  double speed_cap = degrade_lead ? lead_lost_speed_cap(in, target_speed_) : controller_.vehicle.speed_max;
  if (!std::isfinite(speed_cap)) speed_cap = 0.0;

  StackInputs si;
  si.ego = in.ego.odom;
  if (lead_usable) si.lead = in.lead.heard->state;
  if (follow_usable) si.follow = in.follow.heard->state;
  si.lead_expected = lead_expected_;
  si.drive_on_without_lead = degrade_lead;
  // Follower lost for good: its term is dropped (it is absent); slow down and wait for it.
  si.target_speed = follow_stops ? 0.0 : std::min(target_speed_, speed_cap);
  si.grid = in.grid;
  out.stack = stack_->step(si, in.t);
  stack_fallback_ = out.stack.mode == Mode::kFallback;
  planner_active_ = out.stack.planner.active;
  free_road_m_ = out.stack.free_road_m;
  path_left_m_ = out.stack.path_left_m;
  hal::ActuatorCommand cmd = out.stack.cmd;
  cmd.speed = std::min(cmd.speed, speed_cap);
  // v_t 0 alone stops a first truck, but a middle truck's lead term keeps it with a lead
  // that does not know: the stop at stop_decel makes it wait, and its lead then waits for
  // it through its own follow term (the paper's tunnel case).
  if (follow_stops) {
    if (!follow_stop_.active()) follow_stop_.start(in.ego.speed_measured, cmd.steer, p_.stop_decel);
    cmd.speed = std::min(cmd.speed, follow_stop_.next(dt).speed);
  }
  // Lead lost (for good, or untrusted): where it is is unknown. Stop at the deceleration
  // limit, still steering along the path.
  // Both stops at the limit below: the ramp leads the speed loop by speed_lead_s, as the
  // stack's setpoints do, so the loop's lag behind its setpoint is driven, not added to
  // the stop.
  auto brake_at_limit = [&](ControlledStop& stop) {
    const double decel = -controller_.vehicle.accel_min;
    if (!stop.active()) stop.start(in.ego.speed_measured - decel * stack_->speed_lead_s(), cmd.steer, decel);
    cmd.speed = std::min(cmd.speed, stop.next(dt).speed);
  };
  if (lead_stops) brake_at_limit(lead_stop_);
  // A commanded stop (v_t 0: the station's or the mission's for truck 1, passed down the
  // convoy to the others) brakes at the deceleration limit, still steering along the
  // path, and holds the truck standing: the convoy cost alone eases into a stop over
  // metres and creeps at the end (a quadratic speed error, weighed against acceleration).
  // Every truck brakes as soon as it hears the stop, so gaps shrink by no more than a
  // message's delay at the speed; a lead braking harder than that is a lead whose lost
  // messages stop its follower the same way (lead_lost above).
  // Only a stop from a target above 0: a convoy starting up passes its first v_t down one
  // truck at a time, and a follower not told yet must not hold still for it.
  // A lost lead's v_t of 0 is not a command: lead_stop_ above stops the truck for it, or
  // the degrade drives on. After the joystick, its speed counts as the last target: the
  // station's silence then stops a truck the joystick left moving.
  const bool joystick = command_fresh && in.command.kind == LeaderCommand::Kind::kJoystick;
  // Decided on the live v_t, before any degrade: a station's stop is a stop whatever else
  // holds the truck back.
  const bool stop_commanded =
      live_v_t <= 0.0 && !joystick && !lead_lost && (command_stop_.active() || last_target_ > 0.0);
  // With the lead lost, the v_t it had before: a stop its lead passes on when heard again
  // is a commanded stop (the station stopped truck 1 during the silence).
  last_target_ = joystick ? std::max(0.0, in.command.target_speed) : lead_lost ? given_v_t_ : live_v_t;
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

// The lead silent, the truck driving on: no faster than v_deg, and keeping the time gap
// degrade_time_gap_s beyond K to what is ahead, at a distance d between rear axles:
//   v = (d - K) / time_gap (an ACC's constant time gap on range alone),
// and no faster than it can stand within d less a body at the deceleration limit (the
// actuators' lag driven at the speed now). What is ahead:
//  - with a grid, once the lead's mask cannot be in it (its last sample older than the
//    neighbour timeout, perception's, by a grid's latency), the free road ahead on the
//    path: the LiDAR's range to the lead, or to whatever is nearer;
//  - without one (or before, or when the grid goes), the lead's last state braked at the
//    deceleration limit from its sample, straight on along its heading, the distance
//    taken along that heading: the worst a lead that still drives can have done. The
//    truck closes up to it and stands: without a sensor it cannot know the gap;
//  - and never beyond its own path's end (a follower on the lead's breadcrumbs knows the
//    way only as far as the lead's last report).
// Below kHoldBelow m/s it stands, until the gap allows kGoAbove: "the gap cannot be kept".
double Truck::lead_lost_speed_cap(const TruckInputs& in, double v_deg) {
  constexpr double kGridLatencyS = 0.3;  // a revolution, perception and the hand-over to control, with slack
  constexpr double kHoldBelow = 0.3, kGoAbove = 0.6;  // [m/s]
  const auto& veh = controller_.vehicle;
  const auto& lp = controller_.planner.paths;
  const double decel = -veh.accel_min;
  const hal::Odometry& o = in.ego.odom;
  double d = 0.0;
  const NeighbourState* l = in.lead.heard ? &in.lead.heard->state : nullptr;
  // Perception masks the lead while its last sample is younger than the neighbour timeout
  // at the scan (neighbour_track.hpp), whenever control declared it lost (a link's missed
  // deadline declares it sooner): the free road counts from a grid that cannot have been.
  const bool unmasked = l == nullptr || in.t - l->t_sample > p_.neighbour_timeout_s + kGridLatencyS;
  if (std::isfinite(free_road_m_) && unmasked) {
    d = free_road_m_ + lp.margin_m + lp.length_m;  // free advance to rear-axle distance
  } else if (l != nullptr) {
    // Along the lead's last heading, so a worst case the truck has passed is behind it.
    const double v = std::isfinite(l->v) ? std::max(0.0, l->v) : 0.0;
    const double ahead = v * v / (2.0 * decel);
    const double c = std::cos(l->yaw), sn = std::sin(l->yaw);
    d = (l->px + ahead * c - o.px) * c + (l->py + ahead * sn - o.py) * sn;
    if (!std::isfinite(d)) d = 0.0;
  }
  if (std::isfinite(path_left_m_)) d = std::min(d, path_left_m_);
  const double k = controller_.gains.k_min_gap;
  const double v_now = std::isfinite(o.v) ? std::max(0.0, o.v) : 0.0;
  double cap = std::min(v_deg, std::max(0.0, d - k) / p_.degrade_time_gap_s);
  cap = std::min(cap, speed_to_stand_within(d - lp.length_m - lp.margin_m, v_now, veh, stack_->speed_lead_s(),
                                            controller_.planner.stop_buffer_m));
  gap_holds_still_ = gap_holds_still_ ? cap < kGoAbove : cap < kHoldBelow;
  return gap_holds_still_ ? 0.0 : cap;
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
