#pragma once
// Fixed dimensions and small value types shared by the whole controller.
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

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace convoy::control
