// The RK4 bicycle model's analytic Jacobians against central finite differences.
#include <random>

#include <gtest/gtest.h>

#include "convoy/control/bicycle_model.hpp"

using namespace convoy::control;

namespace {

void finite_difference(const BicycleModel& m, const State& x, const Control& u, StateMatrix& A,
                       InputMatrix& B) {
  const double h = 1e-6;
  for (int j = 0; j < kNx; ++j) {
    State xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    A.col(j) = (m.step(xp, u) - m.step(xm, u)) / (2 * h);
  }
  for (int j = 0; j < kNu; ++j) {
    Control up = u, um = u;
    up(j) += h;
    um(j) -= h;
    B.col(j) = (m.step(x, up) - m.step(x, um)) / (2 * h);
  }
}

}  // namespace

TEST(BicycleModel, JacobiansMatchCentralFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-50, 50), yaw(-3.1, 3.1), v(-1, 9), a(-6, 4),
      steer(-0.45, 0.45);
  for (double dt : {0.01, 0.02, 0.1}) {
    const BicycleModel m(VehicleParams{}, dt);
    for (int trial = 0; trial < 200; ++trial) {
      const State x(pos(rng), pos(rng), yaw(rng), v(rng));
      const Control u(a(rng), steer(rng));
      StateMatrix A, Afd;
      InputMatrix B, Bfd;
      const State next = m.linearize(x, u, A, B);
      finite_difference(m, x, u, Afd, Bfd);
      ASSERT_LT((next - m.step(x, u)).norm(), 1e-12);
      ASSERT_LT((A - Afd).cwiseAbs().maxCoeff(), 1e-6) << "dt=" << dt << "\nA=\n" << A << "\nfd=\n" << Afd;
      ASSERT_LT((B - Bfd).cwiseAbs().maxCoeff(), 1e-6) << "dt=" << dt << "\nB=\n" << B << "\nfd=\n" << Bfd;
    }
  }
}

TEST(BicycleModel, StepIsTheTextbookRk4OfTheContinuousModel) {
  using K = BicycleKinematics<double>;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> pos(-50, 50), yaw(-7, 7), v(-1, 9), a(-6, 4), steer(-0.45, 0.45);
  const double L = 0.33;
  for (double h : {0.01, 0.02, 0.2}) {
    for (int trial = 0; trial < 500; ++trial) {
      const State x(pos(rng), pos(rng), yaw(rng), v(rng));
      const Control u(a(rng), steer(rng));
      const State k1 = K::f(x, u, L);
      const State k2 = K::f(x + 0.5 * h * k1, u, L);
      const State k3 = K::f(x + 0.5 * h * k2, u, L);
      const State k4 = K::f(x + h * k3, u, L);
      const State rk4 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      ASSERT_LT((K::step(x, u, h, L) - rk4).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(BicycleModel, ConstantSteeringDrivesTheKinematicCircle) {
  // v tan(delta)/L is the yaw rate: one full turn takes 2 pi L / (v tan delta).
  VehicleParams p;
  const double dt = 0.01, v = 4.0, delta = 0.3;
  const BicycleModel m(p, dt);
  const double radius = p.wheelbase_m / std::tan(delta);
  const int steps = static_cast<int>(std::lround(2 * M_PI * radius / v / dt));
  State x(0, 0, 0, v);
  for (int k = 0; k < steps; ++k) {
    x = m.step(x, Control(0.0, delta));
    ASSERT_NEAR((x.head<2>() - Vec2(0, radius)).norm(), radius, 1e-6);
  }
  EXPECT_LT(x.head<2>().norm(), v * dt);  // back at the start within one step
}
