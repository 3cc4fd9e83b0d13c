// Solver benchmark: one convoy optimal control problem solved by our iLQR (warm and
// cold started) and by IPOPT (exact Hessian), for N = 20, 40, 80.
//
// The problem is the middle truck of three on a curved path at 6 m/s with its lead and
// follower slightly off their gaps, built exactly as the controller builds it (paper
// references, collapsed cost, everything from config/controller.yaml). "Warm" is
// the second period of a run: the previous period's solution shifted by one step. IPOPT
// is handed that same warm guess. Counters: cost = final cost, iters = iterations.
//
//   build/default/tests/bench/bench_solver --benchmark_counters_tabular=true
#include <algorithm>
#include <memory>

#include <benchmark/benchmark.h>

#include "convoy/config/controller_config.hpp"
#include "convoy/control/convoy_references.hpp"
#include "convoy/control/ilqr.hpp"
#if CONVOY_HAVE_IPOPT
#include "ipopt_ocp.hpp"
#endif

using namespace convoy::control;

namespace {

// Everything as shipped: gains, limits, period and solver options from
// config/controller.yaml (the horizon is the benchmark's argument), except the iteration
// cap: the trucks run one iteration per period (real-time iteration), the benchmark
// solves to convergence (cap 10) so that cold starts and IPOPT compare like for like.
const ControllerParams& shipped() {
  static const ControllerParams p = [] {
    ControllerParams c = convoy::config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
    c.solver.max_iterations = std::max(c.solver.max_iterations, 10);
    return c;
  }();
  return p;
}

template <int N>
struct Fixture {
  std::unique_ptr<Path> path = std::make_unique<Path>();
  std::unique_ptr<Ilqr<BicycleModel, N>> solver;
  std::array<Control, N> warm{};
  ConvoyGains gains = shipped().gains;

  explicit Fixture(const IlqrOptions& options) {
    for (int i = 0; i < 1600; ++i) {
      const double s = 0.25 * i;
      (void)path->append({s, 6.0 * std::sin(s / 12.0)});
    }
    const BicycleModel model(shipped().vehicle, shipped().dt);
    solver = std::make_unique<Ilqr<BicycleModel, N>>(model, options);
    auto refs = std::make_unique<ConvoyReferences<N>>();
    auto on_path = [&](double s, double v, double lateral) {
      const Vec2 p = path->point_at(s);
      const double h = path->heading_at(s);
      return State(p.x() - lateral * std::sin(h), p.y() + lateral * std::cos(h), h, v);
    };
    ConvoyInputs in;
    in.target_speed = 6.0;
    in.ego = on_path(60.0, 5.5, 0.3);
    in.lead = NeighbourState{on_path(65.5, 6.2, -0.1), 0.05, kNaN};
    in.follow = NeighbourState{on_path(54.0, 6.0, 0.2), -0.02, kNaN};
    // Period 0, cold, solved to convergence.
    load(in, *refs);
    IlqrOptions tight = options;
    tight.max_iterations = 100;
    solver->set_options(tight);
    (void)solver->solve();
    solver->set_options(options);
    // Period 1: everyone has moved one step; warm start = shifted solution.
    in.ego = solver->states()[1];
    in.lead->x = model.step(in.lead->x, Control(0.0, in.lead->steer));
    in.follow->x = model.step(in.follow->x, Control(0.0, in.follow->steer));
    solver->shift_warm_start();
    warm = solver->controls();
    load(in, *refs);
  }

  void load(const ConvoyInputs& in, ConvoyReferences<N>& refs) {
    (void)build_references(*path, in, gains, solver->model(), refs);
    auto& p = solver->problem();
    p.x0 = in.ego;
    p.R = gains.r.asDiagonal();
    p.u_min = solver->model().control_min();
    p.u_max = solver->model().control_max();
    collapse_costs(refs, gains, p.state_cost);
  }
};

// Solves the period-1 problem from `guess` (restored before every solve).
template <int N>
void ilqr_solve_from(benchmark::State& state, bool warm) {
  Fixture<N> f(shipped().solver);
  std::array<Control, N> guess = f.warm;
  if (!warm) guess.fill(Control::Zero());
  SolveResult r;
  for (auto _ : state) {
    f.solver->set_controls(guess);
    r = f.solver->solve();
    benchmark::DoNotOptimize(r);
  }
  state.counters["cost"] = r.cost;
  state.counters["iters"] = r.iterations;
  if (warm) {
    state.counters["fwd"] = r.forward_passes;
    state.counters["bwd"] = r.backward_passes;
  }
  if (!usable(r.status)) state.SkipWithError(to_string(r.status));
}

template <int N>
void BM_IlqrSolveWarm(benchmark::State& state) {
  ilqr_solve_from<N>(state, true);
}

template <int N>
void BM_IlqrSolveCold(benchmark::State& state) {
  ilqr_solve_from<N>(state, false);
}

#if CONVOY_HAVE_IPOPT  // not in the aarch64 cross build (tests/CMakeLists.txt)
template <int N>
void BM_IpoptSolve(benchmark::State& state) {
  Fixture<N> f(shipped().solver);
  const convoy::testing::OcpData data = convoy::testing::ocp_from_ilqr<N>(*f.solver, f.warm);
  convoy::testing::IpoptOcpSolver ipopt;  // exact Hessian, tol 1e-8
  convoy::testing::IpoptOcpResult r;
  for (auto _ : state) {
    r = ipopt.solve(data);
    benchmark::DoNotOptimize(r);
  }
  state.counters["cost"] = r.cost;
  state.counters["iters"] = r.iterations;
  if (!r.solved) state.SkipWithError(("IPOPT status " + r.status).c_str());
}
#endif

}  // namespace

// Registered by name with the horizon as the argument, so results read BM_X/N.
BENCHMARK(BM_IlqrSolveWarm<20>)->Name("BM_IlqrSolveWarm/20")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IlqrSolveWarm<40>)->Name("BM_IlqrSolveWarm/40")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IlqrSolveWarm<80>)->Name("BM_IlqrSolveWarm/80")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IlqrSolveCold<20>)->Name("BM_IlqrSolveCold/20")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IlqrSolveCold<40>)->Name("BM_IlqrSolveCold/40")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IlqrSolveCold<80>)->Name("BM_IlqrSolveCold/80")->Unit(benchmark::kMicrosecond);
#if CONVOY_HAVE_IPOPT
BENCHMARK(BM_IpoptSolve<20>)->Name("BM_IpoptSolve/20")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptSolve<40>)->Name("BM_IpoptSolve/40")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptSolve<80>)->Name("BM_IpoptSolve/80")->Unit(benchmark::kMicrosecond);
#endif

BENCHMARK_MAIN();
