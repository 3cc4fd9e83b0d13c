#include "convoy/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "convoy/hal/mock/world.hpp"
#include "convoy/stack/any_stack.hpp"

namespace convoy::sim {

const char* to_string(ControllerKind k) { return k == ControllerKind::kConvoy ? "convoy" : "base"; }

namespace {

using hal::mock::World;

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

stack::NeighbourReport report(const hal::mock::NeighbourMsg& m) {
  return {m.t_sample, m.px, m.py, m.yaw, m.v, m.steer};
}

}  // namespace

std::vector<hal::mock::TruckTruth> start_poses(const Scenario& sc, const control::Path& mission, int L,
                                              std::uint64_t seed) {
  // The first truck at start_s + (L-1) gap, the others one gap behind each other,
  // scattered along and across the path by up to start_scatter.
  std::mt19937_64 start_rng(seed * 0x9E3779B97F4A7C15ull + 17);
  std::uniform_real_distribution<double> scatter(-1.0, 1.0);
  std::vector<hal::mock::TruckTruth> init(static_cast<std::size_t>(L));
  for (int i = 0; i < L; ++i) {
    const double s = sc.start_s + (L - 1 - i) * sc.start_gap + (i > 0 ? sc.start_scatter * scatter(start_rng) : 0.0);
    const double lat = i > 0 ? 0.5 * sc.start_scatter * scatter(start_rng) : 0.0;
    const control::Vec2 p = mission.point_at(s);
    const double h = mission.heading_at(s);
    init[i] = {p.x() - lat * std::sin(h), p.y() + lat * std::cos(h), h, 0.0, 0.0};
  }
  return init;
}

RunResult run(const Scenario& sc, const SimParams& sp, const RunOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const int L = opt.trucks > 0 ? opt.trucks : sc.trucks;
  const double v_t = opt.speed >= 0.0 ? opt.speed : sc.target_speed;
  const double dt = sp.controller.dt;

  auto mission = std::make_unique<control::Path>();
  build_path(sc.path, *mission);

  std::vector<hal::mock::TruckTruth> init = start_poses(sc, *mission, L, opt.seed);
  std::vector<hal::mock::TruckParams> tp(static_cast<std::size_t>(L));
  for (int i = 0; i < L; ++i) {
    tp[i].wheelbase = sp.controller.vehicle.wheelbase_m;
    tp[i].steer_max = sp.controller.vehicle.steer_max;
  }
  for (const SpeedCap& c : sc.speed_caps) {
    if (c.truck <= L) tp[c.truck - 1].speed_cap = c.max_speed;
  }
  hal::mock::WorldParams wp;
  wp.seed = opt.seed;
  wp.walls = sc.walls;
  wp.columns = sc.columns;
  wp.ground = sc.ground;
  wp.link = sc.link;
  World world(wp, tp, init);

  stack::StackParams stp;
  stp.controller = sp.controller;
  std::vector<std::unique_ptr<stack::AnyStack>> stacks;
  for (int i = 0; i < L; ++i) {
    const bool knows_path = i == 0 || sc.path_known_to_followers;
    stacks.push_back(make_stack(sp, stp, opt.controller, knows_path ? mission.get() : nullptr));
  }

  RunResult r;
  r.scenario = sc.name;
  r.controller = to_string(opt.controller);
  r.trucks = L;
  r.seed = opt.seed;
  r.target_speed = v_t;
  r.desired_gap = sp.controller.gains.k_min_gap + sp.controller.gains.lambda1 * v_t;
  if (opt.record) r.series.assign(static_cast<std::size_t>(L), {});

  const int steps = static_cast<int>(std::lround(sc.duration_s / dt));
  std::vector<double> solve_us;
  solve_us.reserve(static_cast<std::size_t>(steps) * L);
  std::vector<std::uint32_t> seq(static_cast<std::size_t>(L), 0);
  std::vector<hal::ActuatorCommand> last_cmd(static_cast<std::size_t>(L));
  double em1_sum = 0, em2_sum = 0, speed_sum = 0;
  long em1_n = 0, em2_n = 0, speed_n = 0;
  double last_unsettled = 0.0;
  double iterations_sum = 0.0;

  auto dist = [&](int a, int b) {
    const auto &x = world.truth(a), &y = world.truth(b);
    return std::hypot(x.px - y.px, x.py - y.py);
  };

  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const double v_now = opt.speed >= 0.0 ? v_t : target_speed_at(sc, t);
    const double d_desired = sp.controller.gains.k_min_gap + sp.controller.gains.lambda1 * v_now;
    for (int i = 0; i < L; ++i) {
      stack::StackInputs in;
      in.ego = world.odometry(i);
      if (i > 0) {
        if (auto m = world.latest(i, i - 1)) in.lead = report(*m);
      }
      if (i + 1 < L) {
        if (auto m = world.latest(i, i + 1)) in.follow = report(*m);
      }
      in.target_speed = v_now;
      const auto t0 = std::chrono::steady_clock::now();
      const stack::StackOutputs out = stacks[i]->step(in, t);
      const auto t1 = std::chrono::steady_clock::now();
      solve_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      r.fallbacks += out.mode == stack::Mode::kFallback;
      iterations_sum += out.iterations;
      hal::ActuatorCommand cmd = out.cmd;
      if (i == 0 && t < sc.leader_hold_s) cmd.speed = 0.0;  // held in place (stuck)
      world.command(i, cmd);
      last_cmd[i] = cmd;
      const hal::MotorStatus ms = world.motor(i);
      hal::mock::NeighbourMsg msg;
      msg.sender = i;
      msg.seq = ++seq[i];
      msg.t_sample = in.ego.t;
      msg.px = in.ego.px;
      msg.py = in.ego.py;
      msg.yaw = in.ego.yaw;
      msg.v = in.ego.v;
      msg.steer = ms.steer;
      world.publish(msg);
    }
    world.advance(dt);

    // Metrics on ground truth (paper section 6), Euclidean distances between rear axles.
    double worst_gap_err = 0.0;
    for (int i = 1; i < L; ++i) {
      const double gap = dist(i - 1, i);
      const double e2 = std::abs(gap - d_desired);
      em2_sum += e2;
      ++em2_n;
      worst_gap_err = std::max(worst_gap_err, e2);
      double e1 = control::kNaN;
      if (L >= 3) {
        e1 = (i < L - 1) ? std::abs(dist(i - 1, i + 1) / 2.0 - gap)
                         : std::abs(dist(L - 3, L - 1) / 2.0 - dist(L - 2, L - 1));
        em1_sum += e1;
        ++em1_n;
      }
      if (opt.record) {
        const auto& s = world.truth(i);
        r.series[i].push_back({t + dt, s.px, s.py, s.yaw, s.v, s.steer, last_cmd[i].speed, last_cmd[i].steer, gap, e1, e2, 0});
      }
    }
    if (opt.record) {
      const auto& s = world.truth(0);
      r.series[0].push_back({t + dt, s.px, s.py, s.yaw, s.v, s.steer, last_cmd[0].speed, last_cmd[0].steer, control::kNaN, control::kNaN, control::kNaN, 0});
    }
    if (worst_gap_err >= sp.settle_band_m) last_unsettled = t + dt;
    for (int i = 0; i < L; ++i) {
      speed_sum += world.truth(i).v;
      ++speed_n;
    }
  }

  r.sim_seconds = steps * dt;
  r.em1_mean = em1_n ? em1_sum / static_cast<double>(em1_n) : 0.0;
  r.em2_mean = em2_n ? em2_sum / static_cast<double>(em2_n) : 0.0;
  r.min_gap_m = L > 1 ? world.min_gap() : 0.0;
  r.collisions = static_cast<int>(world.collisions().size());
  for (const auto& c : world.collisions()) {
    r.collision_log.push_back("t=" + std::to_string(c.t) + " truck " + std::to_string(c.truck) + " with " + c.with);
  }
  r.settle_time_s = (L < 2 || last_unsettled < r.sim_seconds - 1e-9) ? last_unsettled : -1.0;
  r.mean_speed = speed_n ? speed_sum / static_cast<double>(speed_n) : 0.0;
  r.iterations_mean = solve_us.empty() ? 0.0 : iterations_sum / static_cast<double>(solve_us.size());
  r.solve_us_p50 = percentile(solve_us, 0.50);
  r.solve_us_p99 = percentile(solve_us, 0.99);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace convoy::sim
