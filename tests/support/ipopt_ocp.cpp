#include "ipopt_ocp.hpp"

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpIpoptData.hpp>
#include <coin/IpTNLP.hpp>
#include <unsupported/Eigen/AutoDiff>

namespace convoy::testing {
namespace {

using control::BicycleKinematics;
using control::Control;
using control::kNu;
using control::kNx;
using control::State;
using Ipopt::Index;
using Ipopt::Number;

constexpr int kNz = kNx + kNu;  // one stage block (x_k, u_k)

class OcpNlp : public Ipopt::TNLP {
 public:
  explicit OcpNlp(const OcpData& d) : d_(d), N_(d.horizon()) {}

  IpoptOcpResult result;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = kNz * N_ + kNx;
    m = kNx * (N_ + 1);
    nnz_jac_g = kNx + N_ * kNx * (1 + kNz);
    nnz_h_lag = N_ * (kNz * (kNz + 1) / 2) + kNx * (kNx + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -1e19;
      x_u[i] = 1e19;
    }
    for (int k = 0; k < N_; ++k) {
      for (int j = 0; j < kNu; ++j) {
        x_l[kNz * k + kNx + j] = d_.u_min(j);
        x_u[kNz * k + kNx + j] = d_.u_max(j);
      }
    }
    for (Index i = 0; i < m; ++i) g_l[i] = g_u[i] = 0.0;
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* z, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (!init_x) return true;
    State x = d_.x0;
    for (int k = 0; k < N_; ++k) {
      const Control u = d_.u_guess[k].cwiseMax(d_.u_min).cwiseMin(d_.u_max);
      for (int i = 0; i < kNx; ++i) z[kNz * k + i] = x(i);
      for (int j = 0; j < kNu; ++j) z[kNz * k + kNx + j] = u(j);
      x = d_.model.step(x, u);
    }
    for (int i = 0; i < kNx; ++i) z[kNz * N_ + i] = x(i);
    return true;
  }

  State xk(const Number* z, int k) const { return Eigen::Map<const State>(z + kNz * k); }
  Control uk(const Number* z, int k) const { return Eigen::Map<const Control>(z + kNz * k + kNx); }

  bool eval_f(Index, const Number* z, bool, Number& obj) override {
    double J = 0.0;
    for (int k = 0; k < N_; ++k) {
      const Control u = uk(z, k);
      J += d_.state_cost[k].value(xk(z, k)) + u.dot(d_.R * u);
    }
    obj = J + d_.state_cost[N_].value(xk(z, N_));
    return true;
  }

  bool eval_grad_f(Index, const Number* z, bool, Number* g) override {
    for (int k = 0; k <= N_; ++k) {
      const auto& c = d_.state_cost[k];
      const State gx = 2.0 * (c.Q * xk(z, k) - c.y);
      for (int i = 0; i < kNx; ++i) g[kNz * k + i] = gx(i);
      if (k < N_) {
        const Control gu = 2.0 * d_.R * uk(z, k);
        for (int j = 0; j < kNu; ++j) g[kNz * k + kNx + j] = gu(j);
      }
    }
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    const State c0 = xk(z, 0) - d_.x0;
    for (int i = 0; i < kNx; ++i) g[i] = c0(i);
    for (int k = 0; k < N_; ++k) {
      const State c = xk(z, k + 1) - d_.model.step(xk(z, k), uk(z, k));
      for (int i = 0; i < kNx; ++i) g[kNx * (k + 1) + i] = c(i);
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    Index e = 0;
    if (values == nullptr) {
      for (int i = 0; i < kNx; ++i, ++e) {
        iRow[e] = i;
        jCol[e] = i;
      }
      for (int k = 0; k < N_; ++k) {
        for (int i = 0; i < kNx; ++i) {
          const int row = kNx * (k + 1) + i;
          iRow[e] = row;
          jCol[e] = kNz * (k + 1) + i;
          ++e;
          for (int j = 0; j < kNz; ++j, ++e) {
            iRow[e] = row;
            jCol[e] = kNz * k + j;
          }
        }
      }
      return true;
    }
    for (int i = 0; i < kNx; ++i) values[e++] = 1.0;
    control::StateMatrix A;
    control::InputMatrix B;
    for (int k = 0; k < N_; ++k) {
      d_.model.linearize(xk(z, k), uk(z, k), A, B);
      for (int i = 0; i < kNx; ++i) {
        values[e++] = 1.0;
        for (int j = 0; j < kNx; ++j) values[e++] = -A(i, j);
        for (int j = 0; j < kNu; ++j) values[e++] = -B(i, j);
      }
    }
    return true;
  }

  bool eval_h(Index, const Number* z, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    Index e = 0;
    if (values == nullptr) {
      for (int k = 0; k < N_; ++k) {
        for (int r = 0; r < kNz; ++r) {
          for (int c = 0; c <= r; ++c, ++e) {
            iRow[e] = kNz * k + r;
            jCol[e] = kNz * k + c;
          }
        }
      }
      for (int r = 0; r < kNx; ++r) {
        for (int c = 0; c <= r; ++c, ++e) {
          iRow[e] = kNz * N_ + r;
          jCol[e] = kNz * N_ + c;
        }
      }
      return true;
    }
    using Der = Eigen::Matrix<double, kNz, 1>;
    using AD = Eigen::AutoDiffScalar<Der>;
    using K = BicycleKinematics<AD>;
    const double L = d_.model.params().wheelbase_m;
    const double dt = d_.model.dt();
    for (int k = 0; k < N_; ++k) {
      Eigen::Matrix<double, kNz, kNz> H = Eigen::Matrix<double, kNz, kNz>::Zero();
      // Cost part.
      H.topLeftCorner<kNx, kNx>() = 2.0 * obj_factor * d_.state_cost[k].Q;
      H.bottomRightCorner<kNu, kNu>() = 2.0 * obj_factor * d_.R;
      // Constraint part: g_{k+1} = x_{k+1} - f(x_k, u_k), so -sum_i lambda_i Hess f_i.
      K::Vx xa;
      K::Vu ua;
      const State x = xk(z, k);
      const Control u = uk(z, k);
      for (int i = 0; i < kNx; ++i) xa(i) = AD(x(i), kNz, i);
      for (int j = 0; j < kNu; ++j) ua(j) = AD(u(j), kNz, kNx + j);
      K::Mxx A;
      K::Mxu B;
      K::step_linearized(xa, ua, dt, L, A, B);
      for (int i = 0; i < kNx; ++i) {
        const double li = lambda[kNx * (k + 1) + i];
        for (int c = 0; c < kNz; ++c) {
          const Der& dJ = (c < kNx) ? A(i, c).derivatives() : B(i, c - kNx).derivatives();
          H.col(c) -= li * dJ;
        }
      }
      for (int r = 0; r < kNz; ++r) {
        for (int c = 0; c <= r; ++c) values[e++] = 0.5 * (H(r, c) + H(c, r));
      }
    }
    const auto QN = 2.0 * obj_factor * d_.state_cost[N_].Q;
    for (int r = 0; r < kNx; ++r) {
      for (int c = 0; c <= r; ++c) values[e++] = QN(r, c);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* z, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj_value,
                         const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities*) override {
    result.solved = (status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT);
    result.status = std::to_string(static_cast<int>(status));
    result.cost = obj_value;
    result.iterations = ip_data ? ip_data->iter_count() : 0;
    result.U.resize(N_);
    result.X.resize(N_ + 1);
    for (int k = 0; k < N_; ++k) result.U[k] = uk(z, k);
    for (int k = 0; k <= N_; ++k) result.X[k] = xk(z, k);
  }

 private:
  const OcpData& d_;
  int N_;
};

}  // namespace

struct IpoptOcpSolver::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
};

IpoptOcpSolver::IpoptOcpSolver(const IpoptOcpOptions& o) : impl_(new Impl) {
  impl_->app = IpoptApplicationFactory();
  auto& opt = *impl_->app->Options();
  opt.SetIntegerValue("print_level", 0);
  opt.SetStringValue("sb", "yes");
  opt.SetNumericValue("tol", o.tolerance);
  opt.SetIntegerValue("max_iter", o.max_iterations);
  opt.SetStringValue("hessian_approximation", o.exact_hessian ? "exact" : "limited-memory");
  impl_->app->Initialize();
}

IpoptOcpSolver::~IpoptOcpSolver() { delete impl_; }

IpoptOcpResult IpoptOcpSolver::solve(const OcpData& data) {
  Ipopt::SmartPtr<OcpNlp> nlp = new OcpNlp(data);
  const Ipopt::ApplicationReturnStatus st = impl_->app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  IpoptOcpResult r = nlp->result;
  if (r.status.empty()) r.status = "app status " + std::to_string(static_cast<int>(st));
  return r;
}

}  // namespace convoy::testing
