#include "tturt/allocator.hpp"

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
  const Vector6 tau_body = Jacobian(eta).transpose() * tau_eta;
  if (alpha == ConfigurationAngle(Configuration::kHorizontal)) return pinv_[0] * tau_body;
  if (alpha == ConfigurationAngle(Configuration::kVertical)) return pinv_[1] * tau_body;
  return PseudoInverse(alpha, kWeakSingularValue) * tau_body;
}

}  // namespace tturt
