// Box-QP against exhaustive search over the faces of the box (2-D, exact optimum).
#include <random>

#include <Eigen/Dense>

#include <gtest/gtest.h>

#include "convoy/control/box_qp.hpp"

using namespace convoy::control;
using V2 = Eigen::Vector2d;
using M2 = Eigen::Matrix2d;

namespace {

double f(const M2& H, const V2& g, const V2& x) { return 0.5 * x.dot(H * x) + g.dot(x); }

// Brute force: interior optimum, the optimum on each of the four edges, the corners.
V2 brute(const M2& H, const V2& g, const V2& lo, const V2& hi) {
  V2 best = lo;
  auto consider = [&](const V2& x) {
    if ((x.array() >= lo.array() - 1e-12).all() && (x.array() <= hi.array() + 1e-12).all() &&
        f(H, g, x) < f(H, g, best))
      best = x;
  };
  consider(H.ldlt().solve(-g));
  for (int fixed = 0; fixed < 2; ++fixed) {
    const int free = 1 - fixed;
    for (double b : {lo(fixed), hi(fixed)}) {
      V2 x;
      x(fixed) = b;
      x(free) = std::clamp(-(g(free) + H(free, fixed) * b) / H(free, free), lo(free), hi(free));
      consider(x);
    }
  }
  for (double a : {lo(0), hi(0)})
    for (double b : {lo(1), hi(1)}) consider(V2(a, b));
  return best;
}

}  // namespace

TEST(BoxQp, MatchesExhaustiveSearch) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  int clamped_cases = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    M2 L;
    L << n(rng), n(rng), n(rng), n(rng);
    const M2 H = L * L.transpose() + 0.05 * M2::Identity();
    const V2 g(3 * n(rng), 3 * n(rng));
    const V2 lo(-std::abs(n(rng)), -std::abs(n(rng)));
    const V2 hi(std::abs(n(rng)), std::abs(n(rng)));
    BoxQpResult<2> r;
    BoxQp<2>::solve(H, g, lo, hi, V2::Zero(), r);
    ASSERT_TRUE(r.ok);
    ASSERT_TRUE((r.x.array() >= lo.array()).all() && (r.x.array() <= hi.array()).all());
    const V2 xb = brute(H, g, lo, hi);
    ASSERT_NEAR(f(H, g, r.x), f(H, g, xb), 1e-9 * (1 + std::abs(f(H, g, xb)))) << trial;
    clamped_cases += r.clamped.any();
  }
  EXPECT_GT(clamped_cases, 500);  // the sample does exercise the constraints
}

TEST(BoxQp, ReportsIndefiniteHessian) {
  M2 H;
  H << 1, 0, 0, -1;
  BoxQpResult<2> r;
  BoxQp<2>::solve(H, V2(0.1, 0.1), V2(-1, -1), V2(1, 1), V2::Zero(), r);
  EXPECT_FALSE(r.ok);
}
