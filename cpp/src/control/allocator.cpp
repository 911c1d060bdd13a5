#include "tturt/allocator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SVD>

#include "tturt/vehicle.hpp"
#include "validate.hpp"

namespace tturt {

namespace {
// Exact rank of B in a configuration: only round-off is dropped.
constexpr double kRoundOff = 1e-10;
}  // namespace

Allocator::Allocator(double width, double length, const ThrusterSet& failed)
    : width_(width), length_(length), failed_(failed) {
  detail::RequirePositive("width", width);
  detail::RequirePositive("length", length);
  int working = 0;
  for (bool f : failed_) working += !f;
  if (working < 2)
    detail::Fail("failed_thrusters", "leaves " + std::to_string(working) +
                                         " working thruster(s): at least two are needed to control any DOF");
  for (Configuration c : {Configuration::kHorizontal, Configuration::kVertical})
    pinv_[static_cast<int>(c)] = PseudoInverse(ConfigurationAngle(c), kRoundOff);
}

Matrix46 Allocator::PseudoInverse(double alpha, double relative_tolerance) const {
  Matrix64 b = ThrustMatrix(alpha, width_, length_);
  for (int j = 0; j < 4; ++j)
    if (failed_[static_cast<std::size_t>(j)]) b.col(j).setZero();
  Eigen::JacobiSVD<Matrix64> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double tol = relative_tolerance * svd.singularValues()(0);
  Vector4 inv = Vector4::Zero();
  for (int i = 0; i < 4; ++i)
    if (svd.singularValues()(i) > tol) inv(i) = 1.0 / svd.singularValues()(i);
  return svd.matrixV() * inv.asDiagonal() * svd.matrixU().leftCols<4>().transpose();
}

Matrix46 Allocator::PseudoInverse(double alpha) const {
  if (alpha == ConfigurationAngle(Configuration::kHorizontal)) return pinv_[0];
  if (alpha == ConfigurationAngle(Configuration::kVertical)) return pinv_[1];
  return PseudoInverse(alpha, kWeakSingularValue);
}

Vector4 Allocator::Allocate(double alpha, const Vector6& eta, const Vector6& tau_eta) const {
  return AllocateWithJacobian(alpha, Jacobian(eta), tau_eta);
}

Vector4 Allocator::AllocateWithJacobian(double alpha, const Matrix6& jacobian, const Vector6& tau_eta) const {
  const Vector6 tau_body = jacobian.transpose() * tau_eta;
  if (alpha == ConfigurationAngle(Configuration::kHorizontal)) return pinv_[0] * tau_body;
  if (alpha == ConfigurationAngle(Configuration::kVertical)) return pinv_[1] * tau_body;
  return PseudoInverse(alpha, kWeakSingularValue) * tau_body;
}

Vector4 Allocator::AllocateUnharmful(double alpha, const Vector6& eta, const Vector6& tau_eta) const {
  const bool configuration = alpha == ConfigurationAngle(Configuration::kHorizontal) ||
                             alpha == ConfigurationAngle(Configuration::kVertical);
  if (configuration || std::find(failed_.begin(), failed_.end(), true) != failed_.end())
    return Allocate(alpha, eta, tau_eta);
  static const Eigen::Matrix4d kPatterns = (Eigen::Matrix4d() << 1, 1, 1, 1,  //
                                            1, -1, 1, -1,                      //
                                            1, -1, -1, 1,                      //
                                            1, 1, -1, -1)
                                               .finished()
                                               .transpose() *
                                           0.5;  // orthonormal columns
  const Vector6 w = Jacobian(eta).transpose() * tau_eta;
  const Matrix64 effects = ThrustMatrix(alpha, width_, length_) * kPatterns;  // column j: pattern j's wrench
  const double largest = effects.colwise().norm().maxCoeff();
  Vector4 f = Vector4::Zero();
  for (int j = 0; j < 4; ++j) {
    const Vector6 g = effects.col(j);
    const double norm = g.norm();  // pattern j's singular value (the wrenches are orthogonal)
    if (!(norm > kWeakSingularValue * largest)) continue;
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 6; ++i) {
      if (std::abs(g(i)) <= kRoundOff * norm) continue;  // the pattern does not reach DOF i
      // What g(i) m may be: between 0 and w_i.
      const double a = std::min(0.0, w(i)) / g(i), b = std::max(0.0, w(i)) / g(i);
      lo = std::max(lo, std::min(a, b));
      hi = std::min(hi, std::max(a, b));
    }
    // 0 is always allowed (doing nothing harms nothing), so lo <= 0 <= hi.
    f += std::clamp(g.dot(w) / (norm * norm), lo, hi) * kPatterns.col(j);
  }
  return f;
}

}  // namespace tturt
