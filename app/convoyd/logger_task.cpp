// The logger task, not real-time: drains the field log's rings (control's periods,
// perception's grids, the DDS receive thread's samples, comms' station commands and
// missions), encodes and writes them (MCAP through fieldlog::FieldLogWriter, or the old
// CSV), adds the profiler's figures once a second and the fault counters whenever one
// changes, and hands the file to the kernel every period (100 ms), to the disk every
// log.sync_s. A write that fails stops the log for good: counted, said in the status and
// the report, and the truck drives on.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "convoyd/process.hpp"

namespace convoy::convoyd {

static_assert(fieldlog::kLogTasks == static_cast<int>(kTaskCount), "Profile's arrays hold every task");
static_assert(fieldlog::kLogRejectReasons == static_cast<int>(comms::kRejectReasons),
              "Counters hold every rejection reason");

namespace {

void write_csv(std::FILE* f, const fieldlog::Period& r) {
  std::fprintf(f, "%.3f,%s,%s,%u,%u,%d,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,%.3f,%.3f,%.1f\n", r.t,
               stack::to_string(static_cast<stack::RunMode>(r.mode)),
               stack::to_string(static_cast<stack::ModeReason>(r.reason)), r.stack_mode, r.solve_status, r.iterations,
               r.odom_px, r.odom_py, r.odom_yaw, r.odom_v, r.cmd_speed, r.cmd_steer_out, r.ego_s, r.d_ref_lead,
               static_cast<double>(r.exec_ns) * 1e-3);
}

// Every message's log time: the wall clock at the mission's start plus the mission clock,
// one time line for all channels even when NTP steps CLOCK_REALTIME during the run (the
// records keep the raw wall clock where they read it).
std::uint64_t real_ns(const Process& p, double t) {
  return static_cast<std::uint64_t>(p.t0_real_ns + static_cast<std::int64_t>(t * 1e9));
}

class Logger {
 public:
  explicit Logger(Process& p) : p_(p), log_(p.setup.field_log.get()), csv_(p.setup.log.get()) {
    grid_.cell.reserve(1 << 16);
    grid_.count.reserve(1 << 16);
    mission_.x.reserve(fieldlog::kMaxMissionWaypoints);
    mission_.y.reserve(fieldlog::kMaxMissionWaypoints);
    std::string names;
    for (const auto& t : kSchedule) names += (names.empty() ? "" : ",") + std::string(t.spec.name);
    profile_.tasks = names;
    for (auto* s : {&mode_change_.from_name, &mode_change_.to_name, &mode_change_.reason_name}) s->reserve(64);
  }

  // Nothing escapes: a logger that cannot go on (out of memory while encoding) stops
  // logging and says why; the process and the truck go on.
  void period(std::int64_t now) {
    try {
      drain();
      if (csv_) std::fflush(csv_);  // a killed process keeps every line up to the last period
      if (!log_) return;
      const double t = p_.seconds_since_start(now);
      if (now - last_profile_ns_ >= 1'000'000'000) {
        last_profile_ns_ = now;
        profile(t);
      }
      counters(t, false);
      if (!log_->tick(now)) fail(log_->error());
      publish_status();
    } catch (const std::exception& e) {
      broken(e.what());
    }
  }

  void finish() {
    try {
      drain();
      if (csv_) std::fflush(csv_);
      if (!log_) return;
      const double t = p_.seconds_since_start(runtime::now_ns());
      profile(t);
      counters(t, true);
      if (!log_->close()) fail(log_->error());
      publish_status();
    } catch (const std::exception& e) {
      broken(e.what());
    }
  }

 private:
  void drain() {
    // Grids and missions before the periods that refer to them.
    while (p_.ch.grid_log.try_pop(grid_in_)) grid(grid_in_);
    MissionLog m;
    while (p_.ch.mission_log.try_pop(m)) mission(m);
    fieldlog::CanFrame cf;
    while (p_.ch.can_log.try_pop(cf)) write(cf, real_ns(p_, cf.t));
    fieldlog::StationCommand sc;
    while (p_.ch.station_log.try_pop(sc)) write(sc, real_ns(p_, sc.t));
    fieldlog::NeighbourRx rx;
    while (p_.ch.rx_log.try_pop(rx)) {
      if (rx.verdict == 1 && rx.reason < fieldlog::kLogRejectReasons) ++rejected_[rx.reason];
      if (rx.verdict == 2) ++not_ours_;
      write(rx, real_ns(p_, rx.t));
    }
    fieldlog::Period r;
    while (p_.ch.log.try_pop(r)) {
      if (csv_) write_csv(csv_, r);
      write(r, real_ns(p_, r.t));
      if (r.mode_changed) {
        fieldlog::ModeChange& mc = mode_change_;
        mc.t = r.t;
        mc.t_real_ns = r.t_real_ns;
        mc.from = r.previous;
        mc.to = r.mode;
        mc.reason = r.reason;
        mc.from_name = stack::to_string(static_cast<stack::RunMode>(r.previous));
        mc.to_name = stack::to_string(static_cast<stack::RunMode>(r.mode));
        mc.reason_name = stack::to_string(static_cast<stack::ModeReason>(r.reason));
        write(mc, real_ns(p_, r.t));
      }
    }
  }

  template <class R>
  void write(const R& r, std::uint64_t log_time) {
    if (log_) log_->write(r, log_time);
  }

  void grid(const perception::ObstacleGrid& g) {
    fieldlog::Grid& r = grid_;
    r.seq = g.seq;
    r.t = g.t;
    r.stamp_ns = g.stamp_ns;
    r.px = g.px;
    r.py = g.py;
    r.yaw = g.yaw;
    r.cells_x = g.cells_x;
    r.cells_y = g.cells_y;
    r.resolution = g.resolution;
    r.min_points = g.min_points;
    r.cell.clear();
    r.count.clear();
    r.occupied = 0;
    const auto n = static_cast<std::size_t>(g.cells_x) * static_cast<std::size_t>(g.cells_y);
    for (std::size_t i = 0; i < n && i < g.count.size(); ++i) {
      if (g.count[i] == 0) continue;
      r.cell.push_back(static_cast<std::uint32_t>(i));
      r.count.push_back(g.count[i]);
      r.occupied += g.count[i] >= g.min_points;
    }
    write(r, real_ns(p_, g.t));
  }

  void mission(const MissionLog& m) {
    mission_.t = m.t;
    mission_.seq = m.seq;
    mission_.accepted = m.accepted;
    mission_.x.assign(m.x.begin(), m.x.begin() + m.n);
    mission_.y.assign(m.y.begin(), m.y.begin() + m.n);
    write(mission_, real_ns(p_, m.t));
  }

  void profile(double t) {
    fieldlog::Profile& r = profile_;
    r.t = t;
    r.t_real_ns = runtime::realtime_ns();
    for (std::size_t k = 0; k < kTaskCount; ++k) {
      const runtime::TaskStats& s = p_.tasks.stats[k];
      r.activations[k] = s.activations.load(std::memory_order_relaxed);
      r.missed_deadlines[k] = s.missed_deadlines.load(std::memory_order_relaxed);
      r.allocations[k] =
          static_cast<std::uint64_t>(std::max<std::int64_t>(0, p_.tasks.allocations[k].load(std::memory_order_relaxed)));
      r.wake_p99_us[k] = static_cast<double>(s.wakeup.percentile_us(0.99));
      r.wake_max_us[k] = static_cast<double>(s.wakeup.max_ns()) * 1e-3;
      r.exec_p50_us[k] = static_cast<double>(s.exec.percentile_us(0.50));
      r.exec_p99_us[k] = static_cast<double>(s.exec.percentile_us(0.99));
      r.exec_max_us[k] = static_cast<double>(s.exec.max_ns()) * 1e-3;
    }
    write(r, real_ns(p_, t));
  }

  std::uint64_t dropped() const {
    const Channels& ch = p_.ch;
    return ch.log.dropped() + ch.grid_log.dropped() + ch.rx_log.dropped() + ch.station_log.dropped() +
           ch.mission_log.dropped() + ch.can_log.dropped();
  }

  void counters(double t, bool force) {
    const FaultCounters& f = p_.faults;
    const PerceptionCounters& pc = p_.perception;
    fieldlog::Counters c;
    c.hal_send_errors = f.hal_send_errors.load(std::memory_order_relaxed);
    c.nonfinite_at_hal = f.nonfinite_at_hal.load(std::memory_order_relaxed);
    c.shutdown_stops = f.shutdown_stops.load(std::memory_order_relaxed);
    c.seqlock_misses = f.seqlock_misses.load(std::memory_order_relaxed);
    c.missions_received = f.missions_received.load(std::memory_order_relaxed);
    c.missions_rejected = f.missions_rejected.load(std::memory_order_relaxed);
    c.leader_commands_rejected = f.leader_commands_rejected.load(std::memory_order_relaxed);
    c.leader_commands_clamped = f.leader_commands_clamped.load(std::memory_order_relaxed);
    c.neighbour_rejected = rejected_;
    c.neighbour_not_ours = not_ours_;
    c.scans = pc.scans.load(std::memory_order_relaxed);
    c.lidar_non_finite = pc.non_finite.load(std::memory_order_relaxed);
    c.lidar_overflow = pc.overflow.load(std::memory_order_relaxed);
    c.scan_invalid_input = pc.invalid_input.load(std::memory_order_relaxed);
    c.imu_stale = pc.imu_stale.load(std::memory_order_relaxed);
    c.trust_stale = pc.trust_stale.load(std::memory_order_relaxed);
    c.grid_stale = p_.planner.grid_stale.load(std::memory_order_relaxed);
    c.lead_disagrees = pc.side[0].disagrees.load(std::memory_order_relaxed);
    c.follow_disagrees = pc.side[1].disagrees.load(std::memory_order_relaxed);
    c.guard_trip = p_.ch.guard_trip.load(std::memory_order_relaxed);
    c.log_dropped = dropped();
    // Scans count up with every revolution: a change of that alone is no news.
    fieldlog::Counters cmp = c;
    cmp.t = last_.t;
    cmp.t_real_ns = last_.t_real_ns;
    cmp.scans = last_.scans;
    if (!force && have_last_ && cmp == last_) return;
    c.t = t;
    c.t_real_ns = runtime::realtime_ns();
    write(c, real_ns(p_, t));
    last_ = c;
    have_last_ = true;
  }

  void fail(const std::string& why) {
    LogStatus& s = p_.log;
    if (s.failed.load(std::memory_order_relaxed)) return;
    std::snprintf(s.error.data(), s.error.size(), "%s", why.c_str());
    s.failed.store(true, std::memory_order_release);
    std::fprintf(stderr, "convoyd: field log stopped, the truck drives on: %s\n", why.c_str());
  }

  // The logger itself failed: no more writing (the rings are still drained and dropped).
  void broken(const char* what) noexcept {
    try {
      fail(std::string("the logger failed: ") + what);
    } catch (...) {
      p_.log.failed.store(true, std::memory_order_release);
    }
    log_ = nullptr;
    csv_ = nullptr;
  }

  void publish_status() {
    LogStatus& s = p_.log;
    s.records.store(log_->messages(), std::memory_order_relaxed);
    s.bytes.store(log_->bytes(), std::memory_order_relaxed);
    s.files.store(static_cast<std::uint32_t>(log_->files().size()), std::memory_order_relaxed);
    s.dropped.store(dropped(), std::memory_order_relaxed);
  }

  Process& p_;
  fieldlog::FieldLogWriter* log_;
  std::FILE* csv_;
  perception::ObstacleGrid grid_in_{};
  fieldlog::Grid grid_;
  fieldlog::Mission mission_;
  fieldlog::Profile profile_;
  fieldlog::ModeChange mode_change_;  // its names' storage reserved once
  std::array<std::uint64_t, fieldlog::kLogRejectReasons> rejected_{};
  std::uint64_t not_ours_ = 0;
  fieldlog::Counters last_{};
  bool have_last_ = false;
  std::int64_t last_profile_ns_ = 0;
};

}  // namespace

void CanLogTap::on_frame(std::uint32_t id, std::uint8_t len, const std::uint8_t* data, std::int64_t t_mono_ns,
                         bool received) noexcept {
  Process* p = process.load(std::memory_order_acquire);
  if (!p) return;  // configure and activate: before the mission clock starts
  fieldlog::CanFrame f;
  f.t = p->seconds_since_start(t_mono_ns);
  f.id = id;
  f.dlc = len;
  f.rx = received ? 1 : 0;
  for (std::size_t k = 0; k < f.data.size() && k < len; ++k) f.data[k] = data[k];
  (void)p->ch.can_log.try_push(f);
}

void logger_task(Process& p) {
  auto logger = std::make_unique<Logger>(p);  // holds a grid: too large for the thread's stack
  periodic(p, TaskId::kLogger, task(TaskId::kLogger).spec.period_ns,
           [&](std::int64_t release) { logger->period(release); });
  // The last drain after every other task has left its loop, so that control's last
  // periods are in the log too (2 s at most: a task hung for good must not hold the exit).
  const std::int64_t give_up = runtime::now_ns() + 2'000'000'000;
  while (p.lifecycle() != Lifecycle::kAborted &&
         p.tasks_finished.load(std::memory_order_acquire) < static_cast<int>(kTaskCount) &&
         runtime::now_ns() < give_up) {
    timespec ts{0, 1'000'000};
    nanosleep(&ts, nullptr);
  }
  logger->finish();
}

}  // namespace convoy::convoyd
