#pragma once
// Kinematic bicycle model about the rear axle, discretised with classic RK4 over one
// control period. The Jacobians A = d x+/d x and B = d x+/d u are those of the RK4 map
// itself (chain rule through the four stages), so they are exact for the discrete model
// the solver optimises, not an Euler approximation of it.
//
// Continuous model (paper section 4, state (px, py, yaw, v), control (a, delta)):
//   px' = v cos(yaw),  py' = v sin(yaw),  yaw' = v tan(delta) / wheelbase,  v' = a
#include <cmath>

#include <Eigen/Core>

#include "convoy/control/types.hpp"

namespace convoy::control {

struct VehicleParams {
  double wheelbase_m = 0.33;     // Traxxas 1/10 scale
  double accel_min = -6.0;       // [m/s^2], braking limit (negative)
  double accel_max = 4.0;        // [m/s^2]
  double steer_max = 0.45;       // [rad], symmetric |delta| <= steer_max
};

// Continuous dynamics and its Jacobians, generic in the scalar so that the same code
// gives double precision for the controller and forward-mode derivatives for tests and
// the IPOPT reference solver (exact Hessians).
template <class S>
struct BicycleKinematics {
  using Vx = Eigen::Matrix<S, kNx, 1>;
  using Vu = Eigen::Matrix<S, kNu, 1>;
  using Mxx = Eigen::Matrix<S, kNx, kNx>;
  using Mxu = Eigen::Matrix<S, kNx, kNu>;

  static Vx f(const Vx& x, const Vu& u, double wheelbase) {
    using std::cos;
    using std::sin;
    using std::tan;
    Vx d;
    d(kPx) = x(kV) * cos(x(kYaw));
    d(kPy) = x(kV) * sin(x(kYaw));
    d(kYaw) = x(kV) * tan(u(kSteer)) / wheelbase;
    d(kV) = u(kAccel);
    return d;
  }

  static void jacobians(const Vx& x, const Vu& u, double wheelbase, Mxx& fx, Mxu& fu) {
    using std::cos;
    using std::sin;
    using std::tan;
    const S c = cos(x(kYaw));
    const S s = sin(x(kYaw));
    const S t = tan(u(kSteer));
    const S cd = cos(u(kSteer));
    fx.setZero();
    fx(kPx, kYaw) = -x(kV) * s;
    fx(kPx, kV) = c;
    fx(kPy, kYaw) = x(kV) * c;
    fx(kPy, kV) = s;
    fx(kYaw, kV) = t / wheelbase;
    fu.setZero();
    fu(kYaw, kSteer) = x(kV) / (wheelbase * cd * cd);
    fu(kV, kAccel) = S(1.0);
  }

  // One RK4 step of length dt.
  static Vx step(const Vx& x, const Vu& u, double dt, double wheelbase) {
    const Vx k1 = f(x, u, wheelbase);
    const Vx k2 = f(x + (0.5 * dt) * k1, u, wheelbase);
    const Vx k3 = f(x + (0.5 * dt) * k2, u, wheelbase);
    const Vx k4 = f(x + dt * k3, u, wheelbase);
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }

  // RK4 step and its exact Jacobians.
  static Vx step_linearized(const Vx& x, const Vu& u, double dt, double wheelbase, Mxx& A,
                            Mxu& B) {
    Mxx fx;
    Mxu fu;
    const Vx k1 = f(x, u, wheelbase);
    jacobians(x, u, wheelbase, fx, fu);
    const Mxx k1x = fx;
    const Mxu k1u = fu;

    const Vx x2 = x + (0.5 * dt) * k1;
    const Vx k2 = f(x2, u, wheelbase);
    jacobians(x2, u, wheelbase, fx, fu);
    const Mxx k2x = fx * (Mxx::Identity() + (0.5 * dt) * k1x);
    const Mxu k2u = fx * ((0.5 * dt) * k1u) + fu;

    const Vx x3 = x + (0.5 * dt) * k2;
    const Vx k3 = f(x3, u, wheelbase);
    jacobians(x3, u, wheelbase, fx, fu);
    const Mxx k3x = fx * (Mxx::Identity() + (0.5 * dt) * k2x);
    const Mxu k3u = fx * ((0.5 * dt) * k2u) + fu;

    const Vx x4 = x + dt * k3;
    const Vx k4 = f(x4, u, wheelbase);
    jacobians(x4, u, wheelbase, fx, fu);
    const Mxx k4x = fx * (Mxx::Identity() + dt * k3x);
    const Mxu k4u = fx * (dt * k3u) + fu;

    A = Mxx::Identity() + (dt / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    B = (dt / 6.0) * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
};

// The model as the iLQR solver sees it: fixed dimensions, a step and a linearisation.
class BicycleModel {
 public:
  static constexpr int NX = kNx;
  static constexpr int NU = kNu;

  BicycleModel() = default;
  BicycleModel(const VehicleParams& params, double dt) : params_(params), dt_(dt) {}

  [[nodiscard]] State step(const State& x, const Control& u) const {
    return BicycleKinematics<double>::step(x, u, dt_, params_.wheelbase_m);
  }
  State linearize(const State& x, const Control& u, StateMatrix& A, InputMatrix& B) const {
    return BicycleKinematics<double>::step_linearized(x, u, dt_, params_.wheelbase_m, A, B);
  }

  [[nodiscard]] Control control_min() const { return {params_.accel_min, -params_.steer_max}; }
  [[nodiscard]] Control control_max() const { return {params_.accel_max, params_.steer_max}; }
  [[nodiscard]] const VehicleParams& params() const { return params_; }
  [[nodiscard]] double dt() const { return dt_; }

 private:
  VehicleParams params_{};
  double dt_ = 0.02;
};

}  // namespace convoy::control
