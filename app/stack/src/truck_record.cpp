#include "convoy/stack/truck_record.hpp"

#include <algorithm>

namespace convoy::stack {

namespace {

void to_record(const NeighbourInput& n, double t, fieldlog::NeighbourIn& r) {
  r = {};
  r.heard = n.heard.has_value();
  if (n.heard) {
    const NeighbourState& s = n.heard->state;
    r.t_sample = s.t_sample;
    r.px = s.px;
    r.py = s.py;
    r.yaw = s.yaw;
    r.v = s.v;
    r.steer = s.steer;
    r.accel = s.accel;
    r.path_s = s.path_s;
    r.target_speed = s.target_speed;
    r.mode = s.mode;
    r.faults = s.faults;
    r.mission_seq = s.mission_seq;
    r.received_ns = n.heard->received_ns;
    r.age_s = t - s.t_sample;
  }
  r.link_lost = n.link_lost;
  r.untrusted = n.untrusted;
}

NeighbourInput from_record(const fieldlog::NeighbourIn& r) {
  NeighbourInput n;
  if (r.heard) {
    HeardState h;
    NeighbourState& s = h.state;
    s.t_sample = r.t_sample;
    s.px = r.px;
    s.py = r.py;
    s.yaw = r.yaw;
    s.v = r.v;
    s.steer = r.steer;
    s.accel = r.accel;
    s.path_s = r.path_s;
    s.target_speed = r.target_speed;
    s.mode = r.mode;
    s.faults = r.faults;
    s.mission_seq = r.mission_seq;
    h.received_ns = r.received_ns;
    n.heard = h;
  }
  n.link_lost = r.link_lost;
  n.untrusted = r.untrusted;
  return n;
}

}  // namespace

void record_inputs(const TruckInputs& in, fieldlog::Period& r) {
  r.t = in.t;
  r.ego_have = in.ego.have;
  r.odom_t = in.ego.odom.t;
  r.odom_px = in.ego.odom.px;
  r.odom_py = in.ego.odom.py;
  r.odom_yaw = in.ego.odom.yaw;
  r.odom_v = in.ego.odom.v;
  r.odom_faults = in.ego.odom.faults;
  r.speed_measured = in.ego.speed_measured;
  r.steer_measured = in.ego.steer_measured;
  r.hal_faults = in.ego.faults;
  to_record(in.lead, in.t, r.lead);
  to_record(in.follow, in.t, r.follow);
  r.cmd_heard = in.command.heard;
  r.cmd_kind = static_cast<std::uint8_t>(in.command.kind);
  r.cmd_target_speed = in.command.target_speed;
  r.cmd_steer = in.command.steer;
  r.cmd_received_t = in.command.received_t;
  r.mission_target_speed = in.mission_target_speed;
  r.guard_tripped = in.guard_tripped;
  r.stop_request = in.stop_request;
  r.reset_request = in.reset_request;
  r.impostor = in.impostor;
}

void record_outputs(const TruckOutputs& out, std::span<const control::State> plan, fieldlog::Period& r) {
  r.cmd_speed = out.cmd.speed;
  r.cmd_steer_out = out.cmd.steer;
  r.mode = static_cast<std::uint8_t>(out.mode);
  r.previous = static_cast<std::uint8_t>(out.previous);
  r.reason = static_cast<std::uint8_t>(out.reason);
  r.mode_changed = out.mode_changed;
  r.lead_fresh = out.lead_fresh;
  r.follow_fresh = out.follow_fresh;
  r.lead_trusted = out.lead_trusted;
  r.follow_trusted = out.follow_trusted;
  r.target_speed = out.target_speed;
  const StackOutputs& so = out.stack;
  r.stack_mode = static_cast<std::uint8_t>(so.mode);
  r.solve_status = static_cast<std::uint8_t>(so.status);
  r.iterations = so.iterations;
  r.ego_s = so.ego_s;
  r.d_ref_lead = so.d_ref_lead;
  r.accel = so.accel;
  r.lead_used = so.lead_used;
  r.follow_used = so.follow_used;
  const PlannerOutputs& po = so.planner;
  r.planner_checked = po.checked;
  r.planner_blocked = po.convoy_blocked;
  r.planner_active = po.active;
  r.planner_creeping = po.creeping;
  r.planner_path_found = po.path_found;
  r.planner_path = po.path;
  r.planner_free_paths = po.free_paths;
  r.planner_free_length = po.free_length;
  r.planner_target_heading = po.target_heading;
  r.planner_speed = po.speed;
  r.planner_status = static_cast<std::uint8_t>(po.status);
  r.plan_n = static_cast<std::int32_t>(plan.size());
  const std::size_t n = std::min(plan.size(), static_cast<std::size_t>(fieldlog::kPlanStates));
  for (std::size_t k = 0; k < static_cast<std::size_t>(fieldlog::kPlanStates); ++k) {
    const bool have = k < n;
    r.plan_px[k] = have ? plan[k](0) : 0.0;
    r.plan_py[k] = have ? plan[k](1) : 0.0;
    r.plan_yaw[k] = have ? plan[k](2) : 0.0;
    r.plan_v[k] = have ? plan[k](3) : 0.0;
  }
}

TruckInputs inputs_from(const fieldlog::Period& r) {
  TruckInputs in;
  in.t = r.t;
  in.ego.have = r.ego_have;
  in.ego.odom = {r.odom_t, r.odom_px, r.odom_py, r.odom_yaw, r.odom_v, r.odom_faults};
  in.ego.speed_measured = r.speed_measured;
  in.ego.steer_measured = r.steer_measured;
  in.ego.faults = r.hal_faults;
  in.lead = from_record(r.lead);
  in.follow = from_record(r.follow);
  in.command = {r.cmd_heard, static_cast<LeaderCommand::Kind>(r.cmd_kind), r.cmd_target_speed, r.cmd_steer,
                r.cmd_received_t};
  in.mission_target_speed = r.mission_target_speed;
  in.guard_tripped = r.guard_tripped;
  in.stop_request = r.stop_request;
  in.reset_request = r.reset_request;
  in.impostor = r.impostor;
  return in;
}

}  // namespace convoy::stack
