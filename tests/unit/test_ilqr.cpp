// iLQR: LQR equivalence on a linear model, box limits, agreement with IPOPT, statuses.
#include <memory>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "convoy/control/bicycle_model.hpp"
#include "convoy/control/ilqr.hpp"
#if CONVOY_HAVE_IPOPT
#include "ipopt_ocp.hpp"
#endif

using namespace convoy::control;

namespace {

// x+ = A x + B u: a planar double integrator with a little damping.
struct LinearModel {
  static constexpr int NX = 4;
  static constexpr int NU = 2;
  StateMatrix A;
  InputMatrix B;
  LinearModel() {
    const double dt = 0.1;
    A << 1, 0, dt, 0,  //
        0, 1, 0, dt,   //
        0, 0, 0.98, 0, //
        0, 0, 0, 0.98;
    B << 0.5 * dt * dt, 0, 0, 0.5 * dt * dt, dt, 0, 0, dt;
  }
  [[nodiscard]] State step(const State& x, const Control& u) const { return A * x + B * u; }
  State linearize(const State& x, const Control& u, StateMatrix& Ax, InputMatrix& Bu) const {
    Ax = A;
    Bu = B;
    return step(x, u);
  }
};

template <class Solver>
void set_tracking_problem(Solver& s, const State& x0, double turn_radius, double v, int k0 = 0) {
  // Track a circle of the given radius at speed v from x0 (nonlinear: needs iterations).
  auto& p = s.problem();
  p.x0 = x0;
  const double dt = s.model().dt();
  for (int k = 0; k <= Solver::kHorizon; ++k) {
    const double a = v * dt * (k + k0) / turn_radius;
    const State ref(turn_radius * std::sin(a), turn_radius * (1 - std::cos(a)), a, v);
    const StateMatrix Q = State(10, 10, 1, 1).asDiagonal();
    p.state_cost[k].set_zero();
    p.state_cost[k].add_term(Q, ref);
  }
  p.R = Control(0.1, 0.5).asDiagonal();
  p.u_min = s.model().control_min();
  p.u_max = s.model().control_max();
}

}  // namespace

TEST(Ilqr, LinearQuadraticConvergesInOneIterationToRiccati) {
  constexpr int N = 30;
  LinearModel m;
  IlqrOptions o;
  o.mu_init = 0.0;
  o.mu_min = 0.0;
  auto s = std::make_unique<Ilqr<LinearModel, N>>(m, o);
  auto& p = s->problem();
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  StateMatrix M;
  for (int i = 0; i < 16; ++i) M.data()[i] = n(rng);
  const StateMatrix Q = M * M.transpose() + StateMatrix::Identity();
  const StateMatrix Qf = 3.0 * Q;
  const ControlMatrix R = Control(0.5, 0.2).asDiagonal();
  p.x0 = State(3, -2, 1, 0.5);
  for (int k = 0; k < N; ++k) p.state_cost[k].add_term(Q, State::Zero());
  p.state_cost[N].add_term(Qf, State::Zero());
  p.R = R;
  p.u_min = Control::Constant(-1e6);
  p.u_max = Control::Constant(1e6);

  const SolveResult r = s->solve();
  EXPECT_EQ(r.status, SolveStatus::kConverged);
  EXPECT_EQ(r.iterations, 1);

  // Finite-horizon discrete Riccati recursion.
  std::array<Eigen::Matrix<double, 2, 4>, N> K;
  StateMatrix P = Qf;
  for (int k = N - 1; k >= 0; --k) {
    K[k] = (R + m.B.transpose() * P * m.B).ldlt().solve(m.B.transpose() * P * m.A);
    P = Q + m.A.transpose() * P * (m.A - m.B * K[k]);
    P = 0.5 * (P + P.transpose()).eval();
  }
  State x = p.x0;
  for (int k = 0; k < N; ++k) {
    const Control u = -K[k] * x;
    ASSERT_LT((s->controls()[k] - u).norm(), 1e-8) << "k=" << k;
    x = m.step(x, u);
  }
  EXPECT_NEAR(r.cost, p.x0.dot(P * p.x0), 1e-8 * r.cost);  // optimal cost x0' P0 x0
}

TEST(Ilqr, BoxLimitsAreNeverExceeded) {
  constexpr int N = 40;
  VehicleParams vp;
  vp.steer_max = 0.2;
  vp.accel_max = 1.0;
  vp.accel_min = -1.5;
  auto s = std::make_unique<Ilqr<BicycleModel, N>>(BicycleModel(vp, 0.05));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> radius(2.0, 8.0), speed(3.0, 8.0), v0(0.0, 8.0);
  int saturated = 0;
  for (int trial = 0; trial < 50; ++trial) {
    s->reset();
    set_tracking_problem(*s, State(0, 0, 0, v0(rng)), radius(rng), speed(rng));
    const SolveResult r = s->solve();
    ASSERT_TRUE(usable(r.status)) << to_string(r.status);
    for (const Control& u : s->controls()) {
      ASSERT_TRUE(u.allFinite());
      ASSERT_GE(u(kAccel), vp.accel_min);
      ASSERT_LE(u(kAccel), vp.accel_max);
      ASSERT_GE(u(kSteer), -vp.steer_max);
      ASSERT_LE(u(kSteer), vp.steer_max);
      saturated += (u(kSteer) == vp.steer_max || u(kSteer) == -vp.steer_max ||
                    u(kAccel) == vp.accel_max || u(kAccel) == vp.accel_min);
    }
  }
  EXPECT_GT(saturated, 100);  // the limits are active, so the test can fail
}

#if CONVOY_HAVE_IPOPT  // not in the aarch64 cross build (tests/CMakeLists.txt)
TEST(Ilqr, ConstrainedSolutionMatchesIpopt) {
  constexpr int N = 20;
  VehicleParams vp;
  vp.steer_max = 0.12;  // active: the reference turns tighter than the truck can
  IlqrOptions o;
  o.max_iterations = 100;
  o.cost_tolerance = 1e-12;
  o.step_tolerance = 1e-9;
  auto s = std::make_unique<Ilqr<BicycleModel, N>>(BicycleModel(vp, 0.05), o);
  set_tracking_problem(*s, State(0, 0, 0, 4.0), 1.5, 4.0);
  std::array<Control, N> guess;
  guess.fill(Control::Zero());
  s->set_controls(guess);
  const SolveResult r = s->solve();
  ASSERT_EQ(r.status, SolveStatus::kConverged);

  convoy::testing::IpoptOcpSolver ipopt;
  const auto ref = ipopt.solve(convoy::testing::ocp_from_ilqr<N>(*s, guess));
  ASSERT_TRUE(ref.solved) << ref.status;
  EXPECT_NEAR(r.cost, ref.cost, 1e-6 * std::abs(ref.cost));
  int active = 0;
  for (int k = 0; k < N; ++k) {
    EXPECT_LT((s->controls()[k] - ref.U[k]).cwiseAbs().maxCoeff(), 1e-4) << "k=" << k;
    active += std::abs(ref.U[k](kSteer)) > vp.steer_max - 1e-6;
  }
  EXPECT_GT(active, 3);
}
#endif

TEST(Ilqr, StatusesAndWarmStart) {
  constexpr int N = 40;
  IlqrOptions o;
  o.max_iterations = 1;
  auto s = std::make_unique<Ilqr<BicycleModel, N>>(BicycleModel(VehicleParams{}, 0.05), o);
  set_tracking_problem(*s, State(0, 0.5, 0, 2.0), 6.0, 5.0);
  EXPECT_EQ(s->solve().status, SolveStatus::kIterationLimit);

  o.max_iterations = 50;
  s->set_options(o);
  s->reset();
  const SolveResult cold = s->solve();
  ASSERT_EQ(cold.status, SolveStatus::kConverged);
  // Next period: the truck has moved by one step; the shifted solution is a good guess.
  const State x1 = s->states()[1];
  s->shift_warm_start();
  set_tracking_problem(*s, x1, 6.0, 5.0, 1);
  const SolveResult warm = s->solve();
  ASSERT_EQ(warm.status, SolveStatus::kConverged);
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_LT(warm.initial_cost, cold.initial_cost);
}
