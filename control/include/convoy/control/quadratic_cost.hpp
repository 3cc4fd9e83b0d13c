#pragma once
// Collapsed quadratic state cost of the paper's Appendix A.
//
// A sum of quadratic forms  sum_j (x - x_j)' Q_j (x - x_j)  equals
//   x' Q_T x - 2 y_T' x + Z_T,   Q_T = sum Q_j,  y_T = sum Q_j x_j,  Z_T = sum x_j' Q_j x_j,
// and, where Q_T is invertible, the completed square
//   (x - Q_T^-1 y_T)' Q_T (x - Q_T^-1 y_T) - y_T' Q_T^-1 y_T + Z_T.
// Note: the paper prints the remainder as "- y_T' Q_T y_T"; expanding the square shows
// it must be Q_T^-1 (tests/unit/test_cost.cpp checks this numerically). The solver uses
// the expanded form, which needs no inverse and stays valid when Q_T is only
// semi-definite (e.g. no weight on yaw).
#include <Eigen/Core>

namespace convoy::control {

template <int NX>
struct QuadraticStateCost {
  using Vector = Eigen::Matrix<double, NX, 1>;
  using Matrix = Eigen::Matrix<double, NX, NX>;

  Matrix Q = Matrix::Zero();  // Q_T
  Vector y = Vector::Zero();  // y_T
  double z = 0.0;             // Z_T

  void set_zero() {
    Q.setZero();
    y.setZero();
    z = 0.0;
  }
  // Adds the term (x - x_ref)' W (x - x_ref).
  void add_term(const Matrix& W, const Vector& x_ref) {
    Q.noalias() += W;
    y.noalias() += W * x_ref;
    z += x_ref.dot(W * x_ref);
  }
  [[nodiscard]] double value(const Vector& x) const { return x.dot(Q * x) - 2.0 * y.dot(x) + z; }
  // Gradient 2(Q x - y) and Hessian 2Q are formed where needed by the solver.
};

}  // namespace convoy::control
