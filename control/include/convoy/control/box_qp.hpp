#pragma once
// Small box-constrained QP  min 0.5 x'Hx + g'x  s.t. lower <= x <= upper, by projected
// Newton (Tassa, Mansard, Todorov, "Control-limited differential dynamic programming",
// ICRA 2014, Algorithm 3). Fixed size, no allocation. Besides the solution it returns
// which coordinates are clamped and a Cholesky factor of H on the free subspace, which
// the control-limited backward pass needs to form feedback gains for free controls only.
#include <cmath>

#include <Eigen/Core>

namespace convoy::control {

// Cholesky factor of a small SPD matrix with fully unrolled loops. For NU = 2 Eigen's
// LLT solve goes through its general triangular-solve kernels, which cost more than the
// arithmetic here.
template <int n>
class SmallCholesky {
 public:
  using Matrix = Eigen::Matrix<double, n, n>;

  // Returns false when the matrix is not (numerically) positive definite.
  bool compute(const Matrix& A) {
    ok_ = true;
    for (int j = 0; j < n; ++j) {
      double d = A(j, j);
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
      if (!(d > 0.0)) {
        ok_ = false;
        return false;
      }
      L_(j, j) = std::sqrt(d);
      for (int i = j + 1; i < n; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k) v -= L_(i, k) * L_(j, k);
        L_(i, j) = v / L_(j, j);
      }
    }
    return true;
  }
  [[nodiscard]] bool ok() const { return ok_; }

  // Solves A X = B in place for any number of right-hand sides.
  template <int m>
  void solve_in_place(Eigen::Matrix<double, n, m>& B) const {
    for (int c = 0; c < m; ++c) {
      for (int i = 0; i < n; ++i) {  // L y = b
        double v = B(i, c);
        for (int k = 0; k < i; ++k) v -= L_(i, k) * B(k, c);
        B(i, c) = v / L_(i, i);
      }
      for (int i = n - 1; i >= 0; --i) {  // L' x = y
        double v = B(i, c);
        for (int k = i + 1; k < n; ++k) v -= L_(k, i) * B(k, c);
        B(i, c) = v / L_(i, i);
      }
    }
  }

 private:
  Matrix L_ = Matrix::Identity();
  bool ok_ = false;
};

template <int NU>
struct BoxQpResult {
  using Vector = Eigen::Matrix<double, NU, 1>;
  using Matrix = Eigen::Matrix<double, NU, NU>;
  Vector x = Vector::Zero();
  Eigen::Matrix<bool, NU, 1> clamped = Eigen::Matrix<bool, NU, 1>::Constant(false);
  // Cholesky of H with clamped rows/columns replaced by identity rows/columns: solving
  // with it gives H_ff^-1 on the free coordinates and 0 on the clamped ones when the
  // right-hand side is zeroed there.
  SmallCholesky<NU> free_factor;
  bool ok = false;  // false when H is not positive definite on the free subspace
  int iterations = 0;
};

template <int NU>
class BoxQp {
 public:
  using Vector = Eigen::Matrix<double, NU, 1>;
  using Matrix = Eigen::Matrix<double, NU, NU>;
  using Mask = Eigen::Matrix<bool, NU, 1>;

  static constexpr int kMaxIterations = 50;
  static constexpr double kMinGradient = 1e-10;
  static constexpr double kMinRelativeImprovement = 1e-12;
  static constexpr double kStepDecrease = 0.6;
  static constexpr double kMinStep = 1e-22;
  static constexpr double kArmijo = 0.1;

  static void solve(const Matrix& H, const Vector& g, const Vector& lower, const Vector& upper,
                    const Vector& x0, BoxQpResult<NU>& r) {
    r.ok = false;
    r.iterations = 0;
    // Fast path: the unconstrained minimiser lies inside the box (the usual case away
    // from the limits). It is then the solution, with nothing clamped.
    if (r.free_factor.compute(H)) {
      Vector xu = -g;
      r.free_factor.solve_in_place(xu);
      if ((xu.array() >= lower.array()).all() && (xu.array() <= upper.array()).all()) {
        r.x = xu;
        r.clamped.setConstant(false);
        r.ok = true;
        return;
      }
    }
    Vector x = x0.cwiseMax(lower).cwiseMin(upper);
    double value = 0.5 * x.dot(H * x) + g.dot(x);
    Mask old_clamped = Mask::Constant(false);
    bool factorized = false;

    for (int iter = 0; iter < kMaxIterations; ++iter) {
      r.iterations = iter + 1;
      const Vector grad = g + H * x;
      Mask clamped;
      for (int i = 0; i < NU; ++i) {
        clamped(i) = (x(i) <= lower(i) && grad(i) > 0.0) || (x(i) >= upper(i) && grad(i) < 0.0);
      }
      if (clamped.all()) {
        r.x = x;
        r.clamped = clamped;
        factor_free(H, clamped, r);
        r.ok = true;  // nothing free to factorize: H restricted to {} is trivially PD
        return;
      }
      if (!factorized || clamped != old_clamped) {
        if (!factor_free(H, clamped, r)) return;
        factorized = true;
      }
      old_clamped = clamped;

      Vector grad_free = grad;
      for (int i = 0; i < NU; ++i) {
        if (clamped(i)) grad_free(i) = 0.0;
      }
      if (grad_free.norm() < kMinGradient) break;

      // Newton step on the free subspace: -H_ff^-1 (g + H x)_f.
      Vector dir = -grad_free;
      r.free_factor.solve_in_place(dir);
      for (int i = 0; i < NU; ++i) {
        if (clamped(i)) dir(i) = 0.0;
      }
      const double sdotg = dir.dot(grad);
      if (sdotg >= 0.0) break;  // not a descent direction: numerically at the optimum

      double step = 1.0;
      Vector xc = (x + step * dir).cwiseMax(lower).cwiseMin(upper);
      double vc = 0.5 * xc.dot(H * xc) + g.dot(xc);
      while ((vc - value) / (step * sdotg) < kArmijo) {
        step *= kStepDecrease;
        if (step < kMinStep) break;
        xc = (x + step * dir).cwiseMax(lower).cwiseMin(upper);
        vc = 0.5 * xc.dot(H * xc) + g.dot(xc);
      }
      if (step < kMinStep) break;
      const double improvement = value - vc;
      x = xc;
      value = vc;
      if (improvement < kMinRelativeImprovement * std::abs(value)) break;
    }
    // Final active set at the returned point.
    const Vector grad = g + H * x;
    Mask clamped;
    for (int i = 0; i < NU; ++i) {
      clamped(i) = (x(i) <= lower(i) && grad(i) > 0.0) || (x(i) >= upper(i) && grad(i) < 0.0);
    }
    r.x = x;
    r.clamped = clamped;
    r.ok = factor_free(H, clamped, r);
  }

 private:
  static bool factor_free(const Matrix& H, const Mask& clamped, BoxQpResult<NU>& r) {
    Matrix Hf = H;
    for (int i = 0; i < NU; ++i) {
      if (clamped(i)) {
        Hf.row(i).setZero();
        Hf.col(i).setZero();
        Hf(i, i) = 1.0;
      }
    }
    return r.free_factor.compute(Hf);
  }
};

}  // namespace convoy::control
