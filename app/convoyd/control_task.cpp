#include "convoyd/control_task.hpp"

#include <cerrno>
#include <ctime>

namespace convoy::convoyd {

namespace {
constexpr double kTrustMaxAgeS = 0.5;  // [s] five revolutions at 10 Hz
// [s] the obstacle grid's: three revolutions. Not longer than the lead's cleared way back
// (stack::grid_without_lead, 0.3 s), or the lead's unmasked returns in an old grid lie
// behind the cleared area.
constexpr double kGridMaxAgeS = 0.3;
// Someone published as this truck within this long: the truck stops (and a reset waits
// for it to be quiet this long).
constexpr std::int64_t kImpostorHoldNs = 1'000'000'000;
}  // namespace

ControlTask::ControlTask(Process& p)
    : p_(p), truck_(*p.setup.truck), leader_(p.setup.cfg.runtime.truck_index == 1) {}

stack::NeighbourInput ControlTask::neighbour(lockfree::Seqlock<stack::HeardState>& ch, int index) {
  stack::NeighbourInput n;
  stack::HeardState heard;
  if (!ch.load(heard)) return n;
  n.heard = heard;
  const std::int64_t recv_mono_ns = p_.t0_ns + heard.received_ns;
  // DDS reports a missed deadline or lost liveliness per writer; either one after the
  // sample arrived means the link is gone, whatever the sample's age says.
  if (p_.setup.link && index >= 1 && index <= comms::kMaxTrucks) {
    const auto& ev = p_.setup.link->events();
    const auto i = static_cast<std::size_t>(index);
    n.link_lost = ev.deadline_missed_ns[i].load(std::memory_order_acquire) > recv_mono_ns ||
                  ev.liveliness_lost_ns[i].load(std::memory_order_acquire) > recv_mono_ns;
  }
  return n;
}

void ControlTask::inject_faults(double t) {
  const Injection& inj = p_.setup.inject;
  if (inj.stall_at_s >= 0.0 && !stall_injected_ && t >= inj.stall_at_s) {
    stall_injected_ = true;  // this activation hangs
    timespec ts{static_cast<time_t>(inj.stall_ns / 1'000'000'000), static_cast<long>(inj.stall_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) == EINTR) {
    }
  }
  if (inj.alloc_at_s >= 0.0 && !alloc_injected_ && t >= inj.alloc_at_s) {
    alloc_injected_ = true;  // the allocation counter must see this one
    auto* x = new std::array<double, 16>();
    asm volatile("" : : "g"(x) : "memory");
    delete x;
  }
}

void ControlTask::activate(std::int64_t release_ns) {
  Channels& ch = p_.ch;
  const double t = p_.seconds_since_start(release_ns);
  const std::int64_t real_ns = runtime::realtime_ns();  // the log's wall-clock stamp of this period
  inject_faults(t);

  if (ch.ego.load(ego_)) {
    have_ego_ = true;
  } else if (have_ego_) {
    p_.faults.seqlock_misses.fetch_add(1, std::memory_order_relaxed);
  }
  stack::TruckInputs in;
  in.t = t;
  in.ego = {have_ego_, ego_.odom, ego_.speed_measured, ego_.steer_measured, ego_.faults};
  const int self = p_.setup.cfg.runtime.truck_index;
  in.lead = neighbour(ch.lead, self - 1);
  in.follow = neighbour(ch.follow, self + 1);
  // The LiDAR check's newest verdicts, while they are recent: a LiDAR that stopped
  // delivering leaves the neighbours as they would be without one (counted, and shown in
  // the report), not frozen at the last verdict.
  NeighbourTrust trust;
  if (ch.trust.load(trust)) {
    if (t - trust.t <= kTrustMaxAgeS) {
      in.lead.untrusted = trust.untrusted[perception::index(perception::Side::kLead)];
      in.follow.untrusted = trust.untrusted[perception::index(perception::Side::kFollow)];
    } else {
      p_.perception.trust_stale.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // The newest obstacle grid, the local planner's input: taken every period, so the
  // report can say which scan control last had.
  if (ch.grid.read(grid_)) ch.grid_seq.store(grid_->seq, std::memory_order_relaxed);
  // The slot read last stays the reader's until the next read: the planner uses the
  // newest grid every period while it is recent, and none from a LiDAR that stopped.
  if (grid_ != nullptr && grid_->valid()) {
    const double age = t - grid_->t;
    if (age <= kGridMaxAgeS && age >= -1e-3) {
      in.grid = grid_->view();
    } else {
      p_.planner.grid_stale.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (leader_) {
    LeaderIn cmd;
    if (ch.leader_cmd.load(cmd)) {
      in.command = {true, cmd.kind, cmd.target_speed, cmd.steer, p_.seconds_since_start(cmd.recv_mono_ns)};
    }
    const stack::Mission* mission = nullptr;
    if (ch.mission.read(mission)) in.new_mission = mission;
    in.mission_target_speed = sim::target_speed_at(p_.setup.scenario, t);
  }
  const std::uint32_t gen = ch.reset_generation.load(std::memory_order_acquire);
  if (gen != reset_seen_) {
    reset_seen_ = gen;
    reset_pending_ = 25;  // the guard clears its latch on its own period: give it time
  }
  in.guard_tripped = ch.guard_trip.load(std::memory_order_acquire) != 0;
  in.stop_request = p_.lifecycle() >= Lifecycle::kStopping;
  in.reset_request = reset_pending_ > 0;
  const std::int64_t impostor = p_.faults.impostor_mono_ns.load(std::memory_order_acquire);
  in.impostor = impostor != 0 && release_ns - impostor < kImpostorHoldNs;
  if (reset_pending_ > 0) --reset_pending_;

  const std::int64_t step0 = runtime::now_ns();
  const stack::TruckOutputs out = truck_.step(in);
  const std::int64_t step_ns = runtime::now_ns() - step0;
  const stack::PlannerOutputs& po = out.stack.planner;
  if (po.checked) p_.planner.periods_checked.fetch_add(1, std::memory_order_relaxed);
  if (po.active) {
    p_.planner.step_ns.record(step_ns);
    p_.planner.periods_active.fetch_add(1, std::memory_order_relaxed);
    if (!po.path_found) p_.planner.periods_no_path.fetch_add(1, std::memory_order_relaxed);
  }
  if (out.mode_changed && out.mode == stack::RunMode::kPlanner) p_.planner.entries.fetch_add(1, std::memory_order_relaxed);
  if (out.mode_changed && out.previous == stack::RunMode::kSafeStop) reset_pending_ = 0;
  Logged logged{in.new_mission != nullptr, in.new_mission ? in.new_mission->seq : 0u, control::view_valid(in.grid),
                grid_ != nullptr ? grid_->seq : 0u, step_ns, real_ns};
  record(in, out, logged, release_ns);
}

void ControlTask::record(const stack::TruckInputs& in, const stack::TruckOutputs& out, const Logged& logged,
                         std::int64_t release_ns) {
  const double t = in.t;
  Channels& ch = p_.ch;
  if (out.mode_changed) {
    const std::size_t k = ch.mode_change_count.load(std::memory_order_relaxed);
    if (k < kMaxModeChanges) {
      ch.mode_changes[k] = {t, runtime::realtime_ns(), out.previous, out.mode, out.reason};
      ch.mode_change_count.store(k + 1, std::memory_order_release);
    }
  }
  ch.mode.store(static_cast<std::uint8_t>(out.mode), std::memory_order_relaxed);
  if (out.own_valid) ch.own.store(out.own);
  ch.command.store({out.cmd, release_ns});

  PlanSnapshot& ps = ch.plan.write_slot();
  ps.t = t;
  ps.n = truck_.plan(ps.x);
  ch.plan.publish();

  const std::int64_t end = runtime::now_ns();
  if (p_.setup.logging()) {
    // The period's record, by copy into the logger's ring: no allocation, no I/O here.
    fieldlog::Period& r = period_;
    stack::record_inputs(in, r);
    stack::record_outputs(out, std::span<const control::State>(ps.x.data(), static_cast<std::size_t>(ps.n)), r);
    r.t_real_ns = logged.real_ns;
    r.period = period_count_;
    r.mission_taken = logged.mission_taken;
    r.mission_seq = logged.mission_seq;
    r.grid_used = logged.grid_used;
    r.grid_seq = logged.grid_used ? logged.grid_seq : 0;
    r.step_ns = logged.step_ns;
    r.exec_ns = end - release_ns;
    (void)ch.log.try_push(r);  // full: dropped and counted (the logger reports it)
  }
  ++period_count_;
  ch.hb_release_ns.store(release_ns, std::memory_order_release);
  ch.hb_end_ns.store(end, std::memory_order_release);
}

void control_task(Process& p) {
  ControlTask task(p);
  periodic(p, TaskId::kControl, p.setup.control_period_ns, [&](std::int64_t release) { task.activate(release); });
}

}  // namespace convoy::convoyd
