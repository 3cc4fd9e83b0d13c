// The comms task publishes this truck's state (once per odometry sample) and the sim
// truth, and takes the station's command (truck 1). Neighbour states do not pass here:
// they arrive on Cyclone's receive thread (on_states, below). Not real-time: Cyclone
// allocates per sample, and a new mission's path is built here.
#include <algorithm>
#include <cmath>
#include <limits>

#include "convoyd/comms_task.hpp"
#include "convoyd/wire.hpp"

namespace convoy::convoyd {

namespace {

static_assert(fieldlog::kMaxMissionWaypoints == static_cast<int>(control::kMaxWaypoints),
              "the log carries every waypoint a mission may have");


struct Publisher {
  std::uint32_t seq = 0;
  std::uint64_t own_version = 0;
  double last_sample_t = -1.0;

  // One message per new odometry sample: control can run twice on one sample when hal_io
  // is late, and a repeat under a new sequence number is out of order to the receivers.
  void state(Process& p) {
    stack::NeighbourState own;
    if (p.ch.own.version() == own_version || !p.ch.own.load(own) || own.t_sample <= last_sample_t) return;
    own_version = p.ch.own.version();
    last_sample_t = own.t_sample;
    const auto self = static_cast<std::uint8_t>(p.setup.cfg.runtime.truck_index);
    (void)p.setup.link->publish(to_wire(own, self, p.setup.convoy_id, ++seq, p.t0_real_ns));
  }

  static void truth(Process& p) {
    hal::GroundTruth tr;
    if (!p.ch.truth.load(tr)) return;
    comms::TruthState ts;
    ts.truck = static_cast<std::uint8_t>(p.setup.cfg.runtime.truck_index);
    ts.convoy_id = p.setup.convoy_id;
    ts.sample_time_ns = p.t0_ns + static_cast<std::int64_t>(tr.t * 1e9);  // the host's monotonic clock
    ts.px = tr.px;
    ts.py = tr.py;
    ts.yaw = tr.yaw;
    ts.speed = tr.v;
    ts.steer = tr.steer;
    ts.mode = p.ch.mode.load(std::memory_order_relaxed);
    (void)p.setup.link->publish(ts);
  }
};

// Mock HAL only: the other trucks' simulated truth, for the simulated LiDAR to see (the
// trucks as they are, not as they say they are).
struct Scene {
  std::array<comms::TruthState, 32> buf{};
  hal::SceneTrucks trucks;

  void take(Process& p) {
    const int self = p.setup.cfg.runtime.truck_index;
    bool changed = false;
    for (int n = p.setup.link->take_truth(buf.data(), static_cast<int>(buf.size())); n > 0;
         n = p.setup.link->take_truth(buf.data(), static_cast<int>(buf.size()))) {
      for (int k = 0; k < n; ++k) {
        const comms::TruthState& s = buf[static_cast<std::size_t>(k)];
        if (s.truck == self || s.convoy_id != p.setup.convoy_id) continue;
        if (!(std::isfinite(s.px) && std::isfinite(s.py) && std::isfinite(s.yaw) && std::isfinite(s.speed) &&
              std::isfinite(s.steer))) {
          continue;
        }
        int slot = 0;
        while (slot < trucks.n && trucks.index[static_cast<std::size_t>(slot)] != s.truck) ++slot;
        if (slot == trucks.n) {
          if (trucks.n == hal::kMaxSceneTrucks) continue;  // the nearest 16 are plenty for a LiDAR
          ++trucks.n;
        }
        const auto i = static_cast<std::size_t>(slot);
        trucks.index[i] = s.truck;
        trucks.truth[i] = {s.px, s.py, s.yaw, s.speed, s.steer};
        trucks.t[i] = static_cast<double>(s.sample_time_ns - p.t0_ns) * 1e-9;
        changed = true;
      }
    }
    if (changed) p.setup.scene->store(trucks);
  }
};

struct StationInbox {
  comms::LeaderCmd cmd;
  std::uint32_t mission_seq = 0;  // the last mission offered
  control::PathSpec spec_;        // made once: a mission's waypoints go in its fixed storage

  explicit StationInbox(Process& p) : check(p.setup.convoy_id, limits(p)) { cmd.waypoints.reserve(512); }

  static comms::CommandLimits limits(const Process& p) {
    comms::CommandLimits l;
    l.speed_max = p.setup.cfg.controller.vehicle.speed_max;
    l.steer_max = p.setup.cfg.controller.vehicle.steer_max;
    l.max_waypoints = control::kMaxWaypoints;
    return l;
  }

  // A command is taken whole, within this truck's limits, or refused whole and counted
  // by reason: a refused command changes nothing (comms::StationCheck).
  void take(Process& p) {
    if (!p.setup.link->take_leader_command(cmd)) return;
    const auto refused = check.check(cmd.convoy_id, cmd.kind, cmd.target_speed, cmd.steer, cmd.waypoints,
                                     runtime::now_ns());
    if (refused) {
      p.faults.leader_commands_rejected.fetch_add(1, std::memory_order_relaxed);
      p.faults.leader_command_rejections[static_cast<std::size_t>(*refused)].fetch_add(1, std::memory_order_relaxed);
      log_command(p, 2);
      return;
    }
    log_command(p, 0);
    p.ch.leader_cmd.store({static_cast<stack::LeaderCommand::Kind>(cmd.kind), cmd.target_speed, cmd.steer,
                           runtime::now_ns()});
    if (cmd.kind == 0 && !cmd.waypoints.empty() && cmd.seq != mission_seq) offer_mission(p);
  }

  comms::StationCheck check;  // the comms task's

  // To the field log: every command taken (re-sends too: the station repeats its
  // newest command, and the log shows that it did).
  void log_command(Process& p, std::uint8_t verdict) const {
    if (!p.setup.field_log) return;
    const std::int64_t now = runtime::now_ns();
    fieldlog::StationCommand r;
    r.t = p.seconds_since_start(now);
    r.t_real_ns = runtime::realtime_ns();
    r.seq = cmd.seq;
    r.convoy_id = cmd.convoy_id;
    r.kind = cmd.kind;
    r.target_speed = cmd.target_speed;
    r.steer = cmd.steer;
    r.waypoints = static_cast<std::uint32_t>(cmd.waypoints.size());
    r.verdict = verdict;
    (void)p.ch.station_log.try_push(r);
  }

  // Waypoints through the same spline as scenario files; control gets a finished path.
  void offer_mission(Process& p) {
    mission_seq = cmd.seq;
    spec_.kind = control::PathSpec::Kind::kWaypoints;
    spec_.waypoints.clear();
    bool ok = cmd.waypoints.size() >= 2;
    for (const auto& [x, y] : cmd.waypoints) {
      ok = ok && std::isfinite(x) && std::isfinite(y) && std::abs(x) < 1e5 && std::abs(y) < 1e5 &&
           spec_.waypoints.push({x, y});
    }
    if (ok) {
      stack::Mission& next = p.ch.mission.write_slot();
      // Refused whole (too long, too short, waypoints on top of each other), as a
      // scenario file would be; the truck keeps the mission it has.
      ok = control::build_path(spec_, next.path).ok() && next.path.usable();
      next.seq = cmd.seq;
      if (ok && p.setup.field_log) log_mission(p, true);  // before control can take it
      if (ok) p.ch.mission.publish();
    }
    if (!ok && p.setup.field_log) log_mission(p, false);
    (ok ? p.faults.missions_received : p.faults.missions_rejected).fetch_add(1, std::memory_order_relaxed);
  }

  void log_mission(Process& p, bool accepted) {
    MissionLog& m = mission_log_;
    m.t = p.seconds_since_start(runtime::now_ns());
    m.seq = cmd.seq;
    m.accepted = accepted;
    m.n = static_cast<int>(std::min(cmd.waypoints.size(), m.x.size()));
    for (std::size_t i = 0; i < static_cast<std::size_t>(m.n); ++i) {
      m.x[i] = cmd.waypoints[i].first;
      m.y[i] = cmd.waypoints[i].second;
    }
    (void)p.ch.mission_log.try_push(m);
  }
  MissionLog mission_log_{};
};

}  // namespace

void comms_task(Process& p) {
  Publisher pub;
  StationInbox station(p);
  Scene scene;
  const bool leader = p.setup.cfg.runtime.truck_index == 1;
  // Clock requests to the neighbours ten times a second (the filter looks at the last
  // eight), and every period while a neighbour's clock is not known: three exchanges and
  // it is, and until then its samples are not taken.
  const std::int64_t clock_every = std::max<std::int64_t>(1, 100'000'000 / p.setup.control_period_ns);
  const int self = p.setup.cfg.runtime.truck_index, size = p.setup.cfg.runtime.convoy_size;
  std::int64_t activation = 0;
  periodic(p, TaskId::kComms, p.setup.control_period_ns, [&](std::int64_t now) {
    if (!p.setup.link) return;
    const bool known = (self <= 1 || p.setup.link->clock(self - 1, now).usable()) &&
                       (self >= size || p.setup.link->clock(self + 1, now).usable());
    if (!known || activation % clock_every == 0) p.setup.link->request_clocks();
    ++activation;
    pub.state(p);
    Publisher::truth(p);
    if (p.setup.simulated_hal) scene.take(p);
    if (leader) station.take(p);
  });
}

void on_states(void* ctx, const comms::WireState* states, int n, std::int64_t recv_mono, std::int64_t recv_real) {
  auto& rc = *static_cast<ReceiveContext*>(ctx);
  Process* pp = rc.process.load(std::memory_order_acquire);
  if (!pp) return;  // still in init: nothing to hand the samples to yet
  Process& p = *pp;
  const Lifecycle life = p.lifecycle();
  if (life != Lifecycle::kRunning && life != Lifecycle::kStopping) return;
  const int self = p.setup.cfg.runtime.truck_index;
  const double t = p.seconds_since_start(recv_mono);
  for (int k = 0; k < n; ++k) {
    const comms::WireState& m = states[k];
    comms::Reject why = comms::Reject::kCount;
    // The sample's times moved onto our monotonic clock by the clock exchange's estimate
    // of the sender's clock: two trucks' wall clocks are never compared, and the table
    // compares a restarted sender's samples with its earlier ones on one clock. An
    // unknown clock: the table does not take the sample.
    const comms::ClockView clock = p.setup.link->clock(m.truck, recv_mono);
    comms::WireState ours = m;
    ours.sample_time_ns = onto_our_clock(m.sample_time_ns, clock.offset_ns);
    ours.publish_time_ns = onto_our_clock(m.publish_time_ns, clock.offset_ns);
    const comms::NeighbourTable::Verdict verdict =
        p.setup.table->offer(ours, recv_mono, recv_mono, &why, clock.usable());
    if (verdict == comms::NeighbourTable::Verdict::kRejected && why == comms::Reject::kOwnIndex) {
      p.faults.impostor_mono_ns.store(recv_mono, std::memory_order_release);
      p.faults.impostor_samples.fetch_add(1, std::memory_order_relaxed);
    }
    if (p.setup.field_log) {
      fieldlog::NeighbourRx r;
      r.t = t;
      r.t_real_ns = recv_real;
      r.truck = m.truck;
      r.convoy_id = m.convoy_id;
      r.seq = m.seq;
      r.verdict = static_cast<std::uint8_t>(verdict);
      r.reason = verdict == comms::NeighbourTable::Verdict::kRejected ? static_cast<std::uint8_t>(why) : 255;
      const double unknown = std::numeric_limits<double>::quiet_NaN();
      const auto secs = [&](std::int64_t at) { return (static_cast<double>(recv_mono) - static_cast<double>(at)) * 1e-9; };
      r.sample_age_s = clock.usable() ? secs(ours.sample_time_ns) : unknown;
      r.latency_s = clock.usable() ? secs(ours.publish_time_ns) : unknown;
      r.px = m.px;
      r.py = m.py;
      r.yaw = m.yaw;
      r.speed = m.speed;
      r.steer = m.steer;
      r.accel = m.accel;
      r.path_s = m.path_s;
      r.target_speed = m.target_speed;
      r.mode = m.mode;
      r.faults = m.faults;
      r.mission_seq = m.mission_seq;
      (void)p.ch.rx_log.try_push(r);
    }
    if (verdict != comms::NeighbourTable::Verdict::kAccepted) continue;
    // The publish time is the sender's word alone (the table checks the sample time).
    const double latency_s = (static_cast<double>(recv_mono) - static_cast<double>(ours.publish_time_ns)) * 1e-9;
    if (latency_s >= 0.0 && latency_s < 10.0) p.faults.link_latency.record(static_cast<std::int64_t>(latency_s * 1e9));
    const stack::HeardState heard{from_wire(ours, t, recv_mono), recv_mono - p.t0_ns};
    (m.truck + 1 == self ? p.ch.lead : p.ch.follow).store(heard);
  }
}

}  // namespace convoy::convoyd
