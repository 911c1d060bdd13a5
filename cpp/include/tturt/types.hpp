// Fixed-size Eigen types and the two thruster configurations shared by every part.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace tturt {

using Vector3 = Eigen::Matrix<double, 3, 1>;
using Vector4 = Eigen::Matrix<double, 4, 1>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix<double, 3, 3>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix64 = Eigen::Matrix<double, 6, 4>;  ///< thrust vectoring B(alpha)
using Matrix46 = Eigen::Matrix<double, 4, 6>;  ///< its pseudoinverse B^+

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;

/// |theta| beyond which the ZYX Euler model is not used (T(eta) is singular at 90 deg).
constexpr double kMaxPitch = 85.0 * kDegree;

/// Longest tilting duration accepted, s: slower is not a tilting thruster any more.
constexpr double kMaxTiltDuration = 60.0;

/// The largest position (m) and angle (deg) a pose typed on a command line may hold: more
/// is a typo, or radians for degrees (CheckTypedPose, scenario.hpp).
constexpr double kMaxTypedPosition = 1000.0;
constexpr double kMaxTypedAngleDeg = 360.0;

/// Thruster configuration: all four thrusters are tilted together.
/// Horizontal (alpha = 0) controls x, y, yaw; vertical (alpha = 90 deg) z, roll, pitch.
enum class Configuration : std::int8_t { kHorizontal = 0, kVertical = 1 };

/// Tilt angle of a configuration, rad.
constexpr double ConfigurationAngle(Configuration c) {
  return c == Configuration::kHorizontal ? 0.0 : kPi / 2.0;
}

/// Indices of the degrees of freedom in eta = [x, y, z, phi, theta, psi].
enum Dof : int { kX = 0, kY = 1, kZ = 2, kRoll = 3, kPitch = 4, kYaw = 5 };

}  // namespace tturt
