#pragma once
// Fixed dimensions and small value types shared by the whole controller.
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace convoy::control {

inline constexpr int kNx = 4;  // state (px [m], py [m], yaw [rad], v [m/s]), world frame
inline constexpr int kNu = 2;  // control (accel [m/s^2], steer [rad])

// State indices.
inline constexpr int kPx = 0;
inline constexpr int kPy = 1;
inline constexpr int kYaw = 2;
inline constexpr int kV = 3;
// Control indices.
inline constexpr int kAccel = 0;
inline constexpr int kSteer = 1;

using State = Eigen::Matrix<double, kNx, 1>;
using Control = Eigen::Matrix<double, kNu, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNx, kNu>;
using ControlMatrix = Eigen::Matrix<double, kNu, kNu>;
using Vec2 = Eigen::Vector2d;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// True when every coefficient is finite. One sum instead of Eigen's allFinite(), which
// compiles to (x - x == x - x) over the whole matrix: NaN and +-Inf both make the sum
// non-finite. (A sum that overflows from finite values near 1e308 also reads as not
// finite, which is the right answer for controller data too.)
template <class Derived>
[[nodiscard]] inline bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  return std::isfinite(m.sum());
}

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace convoy::control
