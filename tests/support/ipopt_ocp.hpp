#pragma once
// The iLQR's optimal control problem handed to IPOPT (interior point, through its C++
// TNLP interface) as a reference optimiser for tests and benchmarks.
//
// Direct multiple shooting: variables z = (x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N),
// constraints x_0 = x0 and x_{k+1} = f_RK4(x_k, u_k), bounds u_min <= u_k <= u_max, and
// the same collapsed quadratic cost. Exact first derivatives come from the model's
// analytic Jacobians; the exact Hessian of the Lagrangian from forward-mode
// differentiation (Eigen AutoDiff) of those same Jacobians.
#include <string>
#include <vector>

#include "convoy/control/bicycle_model.hpp"
#include "convoy/control/ilqr.hpp"

namespace convoy::testing {

struct OcpData {
  control::BicycleModel model;
  control::State x0 = control::State::Zero();
  std::vector<control::QuadraticStateCost<control::kNx>> state_cost;  // N + 1
  control::ControlMatrix R = control::ControlMatrix::Identity();
  control::Control u_min = control::Control::Constant(-1.0);
  control::Control u_max = control::Control::Constant(1.0);
  std::vector<control::Control> u_guess;  // N; the states are the guess's rollout
  [[nodiscard]] int horizon() const { return static_cast<int>(u_guess.size()); }
};

struct IpoptOcpResult {
  bool solved = false;
  std::string status;
  double cost = 0.0;
  int iterations = 0;
  std::vector<control::Control> U;
  std::vector<control::State> X;
};

struct IpoptOcpOptions {
  bool exact_hessian = true;  // false: limited-memory BFGS
  double tolerance = 1e-8;
  int max_iterations = 500;
};

class IpoptOcpSolver {
 public:
  explicit IpoptOcpSolver(const IpoptOcpOptions& options = {});
  ~IpoptOcpSolver();
  IpoptOcpSolver(const IpoptOcpSolver&) = delete;
  IpoptOcpSolver& operator=(const IpoptOcpSolver&) = delete;

  IpoptOcpResult solve(const OcpData& data);

 private:
  struct Impl;
  Impl* impl_;
};

// The problem currently loaded in an iLQR solver, with an explicit initial guess.
template <int N>
OcpData ocp_from_ilqr(const control::Ilqr<control::BicycleModel, N>& solver,
                      const std::array<control::Control, N>& guess) {
  OcpData d;
  const auto& p = solver.problem();
  d.model = solver.model();
  d.x0 = p.x0;
  d.state_cost.assign(p.state_cost.begin(), p.state_cost.end());
  d.R = p.R;
  d.u_min = p.u_min;
  d.u_max = p.u_max;
  d.u_guess.assign(guess.begin(), guess.end());
  return d;
}

}  // namespace convoy::testing
