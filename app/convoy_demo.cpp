// convoy-demo: a short closed-loop run of L trucks on a figure-eight (two 20 m circles)
// in the controller's own model. Each truck runs its own ConvoyController against the
// states of its neighbours i-1 and i+1, as on the trucks. Prints gaps, speeds and the
// per-solve time. The lock-step simulator with a richer world replaces this later.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <vector>

#include <CLI/CLI.hpp>

#include "convoy/config/config_dir.hpp"
#include "convoy/config/controller_config.hpp"
#include "convoy/control/convoy_controller.hpp"

namespace {

using namespace convoy::control;

// Figure eight through the origin, heading +y there: a clockwise circle around (r, 0),
// then a counter-clockwise one around (-r, 0); repeated `loops` times.
void make_figure_eight(Path& path, double r, int loops, double spacing) {
  path.clear();
  const int n = static_cast<int>(std::ceil(2.0 * std::numbers::pi * r / spacing));
  for (int l = 0; l < loops; ++l) {
    for (int i = 0; i < n; ++i) {  // right circle, clockwise from angle pi
      const double a = std::numbers::pi - 2.0 * std::numbers::pi * i / n;
      (void)path.append({r + r * std::cos(a), r * std::sin(a)});
    }
    for (int i = 0; i < n; ++i) {  // left circle, counter-clockwise from angle 0
      const double a = 2.0 * std::numbers::pi * i / n;
      (void)path.append({-r + r * std::cos(a), r * std::sin(a)});
    }
  }
  (void)path.append({0.0, 0.0});
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(std::clamp(q * static_cast<double>(v.size() - 1), 0.0,
                                                       static_cast<double>(v.size() - 1)));
  return v[idx];
}

template <int N>
int run(const ControllerParams& params, int trucks, double seconds, double speed) {
  auto path = std::make_unique<Path>();
  make_figure_eight(*path, 20.0, 4, 0.25);

  const BicycleModel plant(params.vehicle, params.dt);
  std::vector<std::unique_ptr<ConvoyController<N>>> ctl;
  std::vector<State> x(trucks);
  std::vector<Control> u(trucks, Control::Zero());
  std::vector<double> s_hint(trucks, kNaN);
  const double start_gap = 7.0;  // scattered start: wider than d_ref, speeds zero
  for (int i = 0; i < trucks; ++i) {
    ctl.push_back(std::make_unique<ConvoyController<N>>(params));
    const double s = 60.0 - start_gap * i;
    const Vec2 p = path->point_at(s);
    x[i] = State(p.x(), p.y(), path->heading_at(s), 0.0);
  }

  std::vector<double> solve_us;
  solve_us.reserve(static_cast<std::size_t>(seconds / params.dt) * trucks + 16);
  int failures = 0;
  double min_gap = kInf, gap_err_sum = 0.0;
  long gap_samples = 0;
  const int steps = static_cast<int>(std::lround(seconds / params.dt));
  const int print_every = static_cast<int>(std::lround(1.0 / params.dt));
  const double d_ref_nominal =
      desired_gap(params.gains, speed, speed, speed);  // steady state: equal speeds

  std::printf("convoy-demo: %d trucks, figure eight r=20 m, target %.1f m/s, horizon %d x %.3f s\n",
              trucks, speed, N, params.dt);
  std::printf("%6s", "t[s]");
  for (int i = 1; i < trucks; ++i) std::printf("  gap%d-%d[m]", i, i + 1);
  std::printf("  v_min[m/s] v_max[m/s]\n");

  std::vector<Control> next_u(trucks);
  for (int step = 0; step <= steps; ++step) {
    if (step % print_every == 0) {
      std::printf("%6.1f", step * params.dt);
      double vmin = kInf, vmax = -kInf;
      for (int i = 0; i < trucks; ++i) {
        if (i > 0) std::printf("  %10.2f", (x[i - 1].head<2>() - x[i].head<2>()).norm());
        vmin = std::min(vmin, x[i](kV));
        vmax = std::max(vmax, x[i](kV));
      }
      std::printf("  %10.2f %10.2f\n", vmin, vmax);
    }
    if (step == steps) break;
    for (int i = 0; i < trucks; ++i) {
      ConvoyInputs in;
      in.ego = x[i];
      in.ego_s_hint = s_hint[i];
      in.target_speed = speed;
      if (i > 0) in.lead = NeighbourState{x[i - 1], u[i - 1](kSteer), s_hint[i - 1]};
      if (i + 1 < trucks) in.follow = NeighbourState{x[i + 1], u[i + 1](kSteer), s_hint[i + 1]};
      const auto t0 = std::chrono::steady_clock::now();
      const ControllerOutput out = ctl[i]->solve(*path, in);
      const auto t1 = std::chrono::steady_clock::now();
      solve_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (!out.u_from_solver) ++failures;
      next_u[i] = out.u;
      s_hint[i] = out.ego_s;
    }
    for (int i = 0; i < trucks; ++i) {
      u[i] = next_u[i];
      x[i] = plant.step(x[i], u[i]);
      if (i > 0 && step * params.dt > 10.0) {  // after the start transient
        const double gap = (x[i - 1].head<2>() - x[i].head<2>()).norm();
        min_gap = std::min(min_gap, gap);
        gap_err_sum += std::abs(gap - d_ref_nominal);
        ++gap_samples;
      }
    }
  }
  std::printf("\nsolve time per truck and period: p50 %.1f us, p99 %.1f us, max %.1f us (%zu solves)\n",
              percentile(solve_us, 0.5), percentile(solve_us, 0.99), percentile(solve_us, 1.0),
              solve_us.size());
  std::printf("after 10 s: min gap %.2f m, mean |gap - d_ref| %.2f m (d_ref %.2f m), fallbacks %d\n",
              min_gap, gap_samples ? gap_err_sum / static_cast<double>(gap_samples) : kNaN,
              d_ref_nominal, failures);
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"convoy-demo: closed-loop convoy in the controller's own model"};
  std::string config = convoy::config::default_config_dir() + "/controller.yaml";
  int trucks = 3;
  double seconds = 30.0;
  double speed = 6.0;
  app.add_option("--config", config, "controller YAML")->check(CLI::ExistingFile);
  app.add_option("--trucks", trucks, "number of trucks")->check(CLI::Range(1, 100));
  app.add_option("--seconds", seconds, "simulated duration [s]")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--speed", speed, "target speed [m/s]")->check(CLI::Range(0.0, 10.0));
  CLI11_PARSE(app, argc, argv);

  ControllerParams params;
  try {
    params = convoy::config::load_controller_config(config);
  } catch (const convoy::config::ConfigError& e) {
    std::fprintf(stderr, "convoy-demo: %s\n", e.what());
    return 2;
  }
  switch (params.horizon) {
    case 20: return run<20>(params, trucks, seconds, speed);
    case 40: return run<40>(params, trucks, seconds, speed);
    case 80: return run<80>(params, trucks, seconds, speed);
    default: std::fprintf(stderr, "convoy-demo: unsupported horizon %d\n", params.horizon); return 2;
  }
}
