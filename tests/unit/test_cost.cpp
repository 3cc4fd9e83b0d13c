// Appendix A: the collapsed cost equals the sum of the three quadratic terms.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "convoy/control/quadratic_cost.hpp"
#include "convoy/control/types.hpp"

using namespace convoy::control;

namespace {

StateMatrix random_spd(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  StateMatrix M;
  for (int i = 0; i < kNx * kNx; ++i) M.data()[i] = n(rng);
  return M * M.transpose() + 0.1 * StateMatrix::Identity();
}

State random_state(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 10);
  return State(n(rng), n(rng), n(rng), n(rng));
}

double term(const StateMatrix& Q, const State& x, const State& r) { return (x - r).dot(Q * (x - r)); }

}  // namespace

TEST(CollapsedCost, EqualsTheSumOfTheThreeTerms) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 500; ++trial) {
    const StateMatrix Q = random_spd(rng), Ql = random_spd(rng), Qf = random_spd(rng);
    const State xt = random_state(rng), xl = random_state(rng), xf = random_state(rng);
    QuadraticStateCost<kNx> c;
    c.add_term(Q, xt);
    c.add_term(Ql, xl);
    c.add_term(Qf, xf);
    ASSERT_TRUE((c.Q - (Q + Ql + Qf)).isZero(1e-12));
    for (int j = 0; j < 5; ++j) {
      const State x = random_state(rng);
      const double sum = term(Q, x, xt) + term(Ql, x, xl) + term(Qf, x, xf);
      ASSERT_NEAR(c.value(x), sum, 1e-9 * std::max(1.0, std::abs(sum)));
      // The completed square of Appendix A, with the remainder y' Q_T^-1 y.
      const State xs = c.Q.ldlt().solve(c.y);
      const double square = (x - xs).dot(c.Q * (x - xs)) - c.y.dot(xs) + c.z;
      ASSERT_NEAR(square, sum, 1e-7 * std::max(1.0, std::abs(sum)));
    }
  }
}

TEST(CollapsedCost, PaperRemainderNeedsTheInverse) {
  // The paper prints the remainder as -y' Q_T y. With Q_T != I that differs from the sum,
  // which is why the code uses -y' Q_T^-1 y (or the expanded form).
  QuadraticStateCost<kNx> c;
  c.add_term(2.0 * StateMatrix::Identity(), State(1, 2, 3, 4));
  const State x(0.5, -1, 2, 0);
  const State xs = c.Q.inverse() * c.y;
  const double printed = (x - xs).dot(c.Q * (x - xs)) - c.y.dot(c.Q * c.y) + c.z;
  EXPECT_GT(std::abs(printed - c.value(x)), 1.0);
}

TEST(CollapsedCost, DroppedTermsContributeNothing) {
  QuadraticStateCost<kNx> c;
  const StateMatrix Q = StateMatrix::Identity();
  c.add_term(Q, State(1, 1, 0, 2));
  const State x(3, -1, 0.2, 1);
  EXPECT_DOUBLE_EQ(c.value(x), term(Q, x, State(1, 1, 0, 2)));
  c.set_zero();
  EXPECT_DOUBLE_EQ(c.value(x), 0.0);
}
