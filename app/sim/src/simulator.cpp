#include "convoy/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "convoy/perception/pipeline.hpp"
#include "convoy/stack/any_stack.hpp"
#include "convoy/stack/neighbour_track.hpp"
#include "convoy/world/lidar_scan.hpp"
#include "convoy/world/lidar_sim.hpp"
#include "convoy/world/radio_link.hpp"
#include "convoy/world/world.hpp"
#include "string_gains.hpp"

namespace convoy::sim {

const char* to_string(ControllerKind k) { return k == ControllerKind::kConvoy ? "convoy" : "base"; }

namespace {

using world::World;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

std::unique_ptr<stack::AnyStack> make_stack(const SimParams& sp, const stack::StackParams& p, ControllerKind kind,
                                            const control::Path* path) {
  if (kind == ControllerKind::kBase) return stack::make_base_stack(sp.base, p, path);
  return stack::make_convoy_stack(p, path);
}

std::optional<stack::HeardState> heard(const world::RadioLink<stack::NeighbourState>& link, int receiver, int sender) {
  const auto& d = link.latest(receiver, sender);
  if (!d) return std::nullopt;
  return stack::HeardState{d->msg, std::llround(d->arrived * 1e9)};
}

// One truck's simulated VLP-16 and its perception, as convoyd runs them (its perception
// task): the same pipeline on the same cloud type, fed straight from the ray caster
// instead of through packets.
struct TruckLidar {
  world::LidarSim caster;
  world::LidarScanBuilder builder;
  perception::Pipeline pipeline;
  hal::LidarCloud masked;
  std::unique_ptr<perception::ObstacleGrid> grid = std::make_unique<perception::ObstacleGrid>();
  std::vector<world::LidarFiring> firings;
  std::optional<stack::HeardState> lead, follow;  // what the truck was last given
  world::OdometryReading odom{};
  double gyro_z = 0.0;    // [rad/s] yaw rate over the last physics step, as the IMU measures it
  double last_yaw = 0.0;  // [rad] truth at the last step
  bool untrusted[perception::kSides] = {false, false};

  TruckLidar(const world::LidarSimParams& lp, const perception::PipelineParams& pp, double step_s)
      : caster(lp), builder(lp), pipeline(pp),
        firings(world::max_firings(lp, step_s) + 64) {
    perception::reserve_cloud(masked);
  }
};

}  // namespace

std::vector<world::TruckTruth> start_poses(const Scenario& sc, const control::Path& mission, int L,
                                              std::uint64_t seed) {
  // The first truck at start_s + (L-1) gap, the others one gap behind each other,
  // scattered along and across the path by up to start_scatter.
  std::mt19937_64 start_rng(seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> scatter(-1.0, 1.0);
  std::vector<world::TruckTruth> init(static_cast<std::size_t>(L));
  for (int i = 0; i < L; ++i) {
    const double s = sc.start_s + (L - 1 - i) * sc.start_gap + (i > 0 ? sc.start_scatter * scatter(start_rng) : 0.0);
    const double lat = i > 0 ? 0.5 * sc.start_scatter * scatter(start_rng) : 0.0;
    const control::Vec2 p = mission.point_at(s);
    const double h = mission.heading_at(s);
    init[i] = {p.x() - lat * std::sin(h), p.y() + lat * std::cos(h), h, 0.0, 0.0};
  }
  return init;
}

namespace {

// One run in the making: the world, the link, the trucks and the metrics so far.
class Run {
 public:
  Run(const Scenario& sc, const SimParams& sp, const RunOptions& opt)
      : sc_(sc), sp_(sp), opt_(opt), L_(opt.trucks > 0 ? opt.trucks : sc.trucks),
        v_t_(opt.speed >= 0.0 ? opt.speed : sc.target_speed), dt_(sp.controller.dt),
        period_ns_(std::llround(dt_ * 1e9)), mission_(std::make_unique<control::Path>()),
        world_(make_world()), link_(sc.link, L_), strings_(L_, dt_) {
    make_trucks();
    if (sc.lidar) make_lidars();
    r_.scenario = sc.name;
    r_.controller = to_string(opt.controller);
    r_.trucks = L_;
    r_.seed = opt.seed;
    r_.target_speed = v_t_;
    r_.desired_gap = sp.controller.gains.k_min_gap + sp.controller.gains.lambda1 * v_t_;
    if (opt.record) r_.series.assign(static_cast<std::size_t>(L_), {});
    last_cmd_.resize(static_cast<std::size_t>(L_));
    last_mode_.assign(static_cast<std::size_t>(L_), 0);
    last_target_.assign(static_cast<std::size_t>(L_), 0.0);
  }

  RunResult run() {
    const auto wall0 = std::chrono::steady_clock::now();
    const int steps = static_cast<int>(std::lround(sc_.duration_s / dt_));
    solve_us_.reserve(static_cast<std::size_t>(steps) * static_cast<std::size_t>(L_));
    for (int k = 0; k < steps; ++k) {
      const std::int64_t t_ns = k * period_ns_;
      const double v_now = opt_.speed >= 0.0 ? v_t_ : target_speed_at(sc_, seconds(t_ns));
      window_target_ = v_now;
      for (int i = 0; i < L_; ++i) {
        if (!stalled(i, seconds(t_ns))) step_truck(i, t_ns, v_now);
      }
      if (lidars_.empty()) {
        world_.advance(dt_);
      } else {
        // Physics step by physics step (the same steps advance(dt_) takes), each LiDAR
        // casting the firings of that step against the world as it is then.
        const int sub = std::max(1, static_cast<int>(std::lround(dt_ / world_.params().dt)));
        for (int s = 0; s < sub; ++s) {
          const double t0 = world_.time();
          world_.advance(world_.params().dt);
          sense(t0, world_.time());
        }
      }
      link_.deliver(world_.time());
      measure(seconds(t_ns) + dt_, sp_.controller.gains.k_min_gap + sp_.controller.gains.lambda1 * v_now);
    }
    finish(steps);
    r_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return std::move(r_);
  }

 private:
  World make_world() {
    control::build_path(sc_.path, *mission_);
    std::vector<world::TruckParams> tp(static_cast<std::size_t>(L_));
    for (auto& t : tp) {
      t.wheelbase = sp_.controller.vehicle.wheelbase_m;
      t.steer_max = sp_.controller.vehicle.steer_max;
      t.command_timeout_s = sp_.vehicle_command_timeout_s;
    }
    for (const SpeedCap& c : sc_.speed_caps) {
      if (c.truck <= L_) tp[static_cast<std::size_t>(c.truck - 1)].speed_cap = c.max_speed;
    }
    world::WorldParams wp;
    wp.seed = opt_.seed;
    wp.walls = sc_.walls;
    wp.columns = sc_.columns;
    wp.ground = sc_.ground;
    return World(wp, tp, start_poses(sc_, *mission_, L_, opt_.seed));
  }

  void make_trucks() {
    stack::StackParams stp;
    stp.controller = sp_.controller;
    trucks_.reserve(static_cast<std::size_t>(L_));
    for (int i = 0; i < L_; ++i) {
      const bool knows_path = i == 0 || sc_.path_known_to_followers;
      stack::TruckParams tr = sp_.truck;
      if (sc_.neighbour_timeout_s) tr.neighbour_timeout_s = *sc_.neighbour_timeout_s;  // link.timeout_s
      tr.index = i + 1;
      tr.convoy_size = L_;
      trucks_.emplace_back(tr, sp_.controller, make_stack(sp_, stp, opt_.controller, knows_path ? mission_.get() : nullptr));
    }
  }

  void make_lidars() {
    const auto& veh = sp_.controller.vehicle;
    perception::PipelineParams pp;  // perception's defaults are config/truck.yaml's
    pp.neighbour_shape.wheelbase_m = veh.wheelbase_m;
    world::LidarSimParams lp;
    world::set_mount(lp, pp.mount);
    lp.dropout = kLidarDropout;
    for (int i = 0; i < L_; ++i) {
      lp.seed = opt_.seed * 1000 + static_cast<std::uint64_t>(i);
      lidars_.push_back(std::make_unique<TruckLidar>(lp, pp, world_.params().dt));
      lidars_.back()->last_yaw = world_.truth(i).yaw;  // the gyro's first step starts from here
    }
    boxes_.reserve(static_cast<std::size_t>(L_));
  }

  // Every truck's LiDAR over one physics step [t0, t1): ray cast, assembled into
  // revolutions, and each finished revolution through perception. The verdicts reach the
  // truck at its next period, as the perception task's seqlock hands them to control.
  void sense(double t0, double t1) {
    for (int i = 0; i < L_; ++i) {
      boxes_.clear();
      for (int j = 0; j < L_; ++j) {
        if (j != i) boxes_.push_back(world_.footprint(j));
      }
      TruckLidar& l = *lidars_[static_cast<std::size_t>(i)];
      l.gyro_z = (world_.truth(i).yaw - l.last_yaw) / (t1 - t0);
      l.last_yaw = world_.truth(i).yaw;
      const std::size_t n = l.caster.cast(t0, t1, world_.truth(i), sc_.walls, sc_.columns, boxes_, l.firings);
      if (!l.builder.add(std::span<const world::LidarFiring>(l.firings.data(), n))) continue;
      const hal::LidarScan& scan = l.builder.scan();
      // The yaw rate from the gyro, as convoyd's perception task takes it (the IMU): the
      // kinematic v tan(steer) / wheelbase overstates it where the tyres slip.
      const perception::EgoMotion ego =
          perception::ego_at_scan(l.odom.t, l.odom.px, l.odom.py, l.odom.yaw, l.odom.v, l.gyro_z, scan.t);
      perception::NeighbourTracks tracks{};
      const double max_age = trucks_[static_cast<std::size_t>(i)].params().neighbour_timeout_s;
      tracks[perception::index(perception::Side::kLead)] = stack::neighbour_track(l.lead, scan.t, max_age);
      tracks[perception::index(perception::Side::kFollow)] = stack::neighbour_track(l.follow, scan.t, max_age);
      const perception::PipelineResult pr = l.pipeline.process(scan, ego, tracks, l.masked, *l.grid);
      ++r_.perception.scans;
      for (int s = 0; s < perception::kSides; ++s) {
        const auto side = static_cast<perception::Side>(s);
        const bool was = l.untrusted[s];
        l.untrusted[s] = l.pipeline.untrusted(side);
        if (l.untrusted[s] && !was) ++r_.perception.untrusted_events;
        r_.perception.points_masked += pr.mask.removed(side);
        r_.perception.disagreements += pr.verdict[s].state == perception::Agreement::kDisagrees;
        r_.perception.agreements += pr.verdict[s].state == perception::Agreement::kAgrees;
      }
      r_.perception.points += scan.cloud.size();
    }
  }

  // A stalled truck (fault `stall`) neither steps nor commands nor publishes this period:
  // a SIGSTOPped convoyd. Its vehicle drives on until the world's command timeout.
  bool stalled(int i, double t) const {
    for (const Fault& f : sc_.faults) {
      if (f.kind == Fault::Kind::kStall && f.truck == i + 1 && f.active(t)) return true;
    }
    return false;
  }

  // Fault `brake`: the vehicle is told speed 0, whatever the truck commands.
  bool braked(int i, double t) const {
    for (const Fault& f : sc_.faults) {
      if (f.kind == Fault::Kind::kBrake && f.truck == i + 1 && f.active(t)) return true;
    }
    return false;
  }

  // The faults that change what truck i is given or how it solves this period.
  void inject(int i, double t, HostSample& hs) {
    for (const Fault& f : sc_.faults) {
      if (f.truck != i + 1) continue;
      if (f.kind == Fault::Kind::kOdometryJump && f.active(t)) {
        hs.odom.px += f.dx;
        hs.odom.py += f.dy;
      }
      if (f.kind == Fault::Kind::kSolverDivergence) {
        // One period at a time, so the window ends when it ends, whether or not the truck
        // solved in each of its periods.
        (void)trucks_[static_cast<std::size_t>(i)].inject_solver_divergence(f.active(t) ? 1 : 0);
      }
    }
  }

  // Truck i's period: what the world and the link give it, its step, its command and its
  // message. The order of the world's random draws (odometry, then losses) is fixed.
  void step_truck(int i, std::int64_t t_ns, double v_now) {
    const auto u = static_cast<std::size_t>(i);
    HostSample hs;
    hs.t_ns = t_ns;
    hs.odom = world_.odometry(i);
    hs.motor = world_.motor(i);
    if (i > 0) hs.lead = heard(link_, i, i - 1);
    if (i + 1 < L_) hs.follow = heard(link_, i, i + 1);
    // The mission's v_t goes to the first truck only, as convoyd's control task gives it;
    // followers take theirs from their lead's messages (stack::Truck).
    hs.mission_target_speed = i == 0 ? v_now : 0.0;
    inject(i, seconds(t_ns), hs);
    if (!lidars_.empty()) {
      TruckLidar& l = *lidars_[u];
      hs.lead_untrusted = l.untrusted[perception::index(perception::Side::kLead)];
      hs.follow_untrusted = l.untrusted[perception::index(perception::Side::kFollow)];
      l.lead = hs.lead;
      l.follow = hs.follow;
      l.odom = hs.odom;
    }
    stack::TruckInputs in = truck_inputs(hs);
    // The grid of the truck's last processed scan, as convoyd's control task takes it from
    // the perception task's triple buffer.
    if (!lidars_.empty() && lidars_[u]->grid->valid()) in.grid = lidars_[u]->grid->view();
    const auto t0 = std::chrono::steady_clock::now();
    const stack::TruckOutputs out = trucks_[u].step(in);
    const auto t1 = std::chrono::steady_clock::now();
    solve_us_.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (opt_.record_inputs_of == i + 1) {
      r_.inputs.push_back(hs);
      r_.commands.push_back(out.cmd);
    }
    r_.fallbacks += out.stack.mode == stack::Mode::kFallback;
    if (out.mode == stack::RunMode::kPlanner) r_.planner_s += dt_;
    if (out.mode_changed && out.mode == stack::RunMode::kPlanner) ++r_.planner_switches;
    r_.planner_stops += out.stack.planner.active && !out.stack.planner.path_found;
    iterations_sum_ += out.stack.iterations;
    hal::ActuatorCommand cmd = out.cmd;
    if (!std::isfinite(cmd.speed) || !std::isfinite(cmd.steer)) ++nonfinite_at_world_;
    if (i == 0 && seconds(t_ns) < sc_.leader_hold_s) cmd.speed = 0.0;  // held in place (stuck)
    if (braked(i, seconds(t_ns))) cmd.speed = 0.0;
    world_.command(i, {cmd.speed, cmd.steer});
    last_cmd_[u] = cmd;
    last_mode_[u] = static_cast<int>(out.mode);
    last_target_[u] = out.target_speed;
    if (out.own_valid) link_.publish(i, out.own, world_.time(), world_.rng());
  }

  double dist(int a, int b) const {
    const auto &x = world_.truth(a), &y = world_.truth(b);
    return std::hypot(x.px - y.px, x.py - y.py);
  }

  void record(int i, double t, double gap, double e1, double e2) {
    const auto u = static_cast<std::size_t>(i);
    const auto& s = world_.truth(i);
    r_.series[u].push_back({t, s.px, s.py, s.yaw, s.v, s.steer, last_cmd_[u].speed, last_cmd_[u].steer, gap, e1, e2,
                            last_mode_[u]});
  }

  // The paper's metrics (section 6) on ground truth, Euclidean distances between rear axles.
  void measure(double t, double d_desired) {
    double worst_gap_err = 0.0;
    for (int i = 1; i < L_; ++i) {
      const double gap = dist(i - 1, i);
      const double e2 = std::abs(gap - d_desired);
      em2_sum_ += e2;
      ++em2_n_;
      worst_gap_err = std::max(worst_gap_err, e2);
      double e1 = control::kNaN;
      if (L_ >= 3) {
        e1 = (i < L_ - 1) ? std::abs(dist(i - 1, i + 1) / 2.0 - gap)
                          : std::abs(dist(L_ - 3, L_ - 1) / 2.0 - dist(L_ - 2, L_ - 1));
        em1_sum_ += e1;
        ++em1_n_;
      }
      if (opt_.record) record(i, t, gap, e1, e2);
    }
    if (opt_.record) record(0, t, control::kNaN, control::kNaN, control::kNaN);
    if (worst_gap_err >= sp_.settle_band_m) last_unsettled_ = t;
    if (t >= 0.5 * sc_.duration_s) window(t);
    for (int i = 0; i < L_; ++i) {
      speed_sum_ += world_.truth(i).v;
      ++speed_n_;
    }
  }

  // The second half, for the string gains. A truck's gap error is measured against the
  // gap its own policy wants: the desired gap at the target speed it was given this
  // period (the leader's v_t, passed down the convoy and so a little later at each truck).
  void window(double t) {
    const auto& g = sp_.controller.gains;
    strings_.period(t, window_target_);
    for (int i = 0; i < L_; ++i) {
      const double gap_error =
          i > 0 ? dist(i - 1, i) - (g.k_min_gap + g.lambda1 * last_target_[static_cast<std::size_t>(i)]) : 0.0;
      strings_.truck(i, world_.truth(i).v, gap_error);
    }
  }

  void finish(int steps) {
    RunResult& r = r_;
    strings_.finish(r);
    r.sim_seconds = steps * dt_;
    r.em1_mean = em1_n_ ? em1_sum_ / static_cast<double>(em1_n_) : 0.0;
    r.em2_mean = em2_n_ ? em2_sum_ / static_cast<double>(em2_n_) : 0.0;
    r.min_gap_m = L_ > 1 ? world_.min_gap() : 0.0;
    r.collisions = static_cast<int>(world_.collisions().size());
    for (const auto& c : world_.collisions()) {
      r.collision_log.push_back("t=" + std::to_string(c.t) + " truck " + std::to_string(c.truck) + " with " + c.with);
    }
    r.settle_time_s = (L_ < 2 || last_unsettled_ < r.sim_seconds - 1e-9) ? last_unsettled_ : -1.0;
    r.mean_speed = speed_n_ ? speed_sum_ / static_cast<double>(speed_n_) : 0.0;
    r.iterations_mean = solve_us_.empty() ? 0.0 : iterations_sum_ / static_cast<double>(solve_us_.size());
    r.solve_us_p50 = percentile(solve_us_, 0.50);
    r.solve_us_p99 = percentile(solve_us_, 0.99);
    for (const auto& tr : trucks_) r.final_modes.push_back(tr.mode());
    r.nonfinite_commands = nonfinite_at_world_;
    for (const auto& tr : trucks_) r.nonfinite_commands += tr.counters().nonfinite_commands;
    r.link = link_.counters();
  }

  const Scenario& sc_;
  const SimParams& sp_;
  const RunOptions& opt_;
  const int L_;
  const double v_t_, dt_;
  const std::int64_t period_ns_;
  std::unique_ptr<control::Path> mission_;
  World world_;
  world::RadioLink<stack::NeighbourState> link_;
  std::vector<stack::Truck> trucks_;
  std::vector<std::unique_ptr<TruckLidar>> lidars_;  // scenarios with `lidar: true`
  std::vector<world::Box> boxes_;                   // the other trucks, for one LiDAR
  RunResult r_;
  std::vector<double> solve_us_;
  std::vector<hal::ActuatorCommand> last_cmd_;
  std::vector<int> last_mode_;
  std::vector<double> last_target_;  // each truck's v_t of its last period
  double em1_sum_ = 0, em2_sum_ = 0, speed_sum_ = 0;
  long em1_n_ = 0, em2_n_ = 0, speed_n_ = 0;
  double last_unsettled_ = 0.0;
  StringWindow strings_;        // the second half, for RunResult::string_gains
  double window_target_ = 0.0;  // the leader's commanded target speed this period
  double iterations_sum_ = 0.0;
  std::uint64_t nonfinite_at_world_ = 0;
};

}  // namespace

RunResult run(const Scenario& sc, const SimParams& sp, const RunOptions& opt) { return Run(sc, sp, opt).run(); }

}  // namespace convoy::sim
