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

// B(alpha)'s four thrust patterns, orthonormal columns: all four thrusters alike; 1 and 3
// against 2 and 4; 1 and 4 against 2 and 3; 1 and 2 against 3 and 4.
const Eigen::Matrix4d& Patterns() {
  static const Eigen::Matrix4d kPatterns = (Eigen::Matrix4d() << 1, 1, 1, 1,  //
                                            1, -1, 1, -1,                      //
                                            1, -1, -1, 1,                      //
                                            1, 1, -1, -1)
                                               .finished()
                                               .transpose() *
                                           0.5;
  return kPatterns;
}
}  // namespace

Allocator::Allocator(double width, double length, const ThrusterSet& failed)
    : width_(width),
      length_(length),
      failed_(failed),
      any_failed_(std::find(failed.begin(), failed.end(), true) != failed.end()) {
  detail::RequirePositive("width", width);
  detail::RequirePositive("length", length);
  int working = 0;
  for (bool f : failed_) working += !f;
  if (working < 2)
    detail::Fail("failed_thrusters", "leaves " + std::to_string(working) +
                                         " working thruster(s): at least two are needed to control any DOF");
  // The configurations' by the SVD, computed once: the paper's tables were measured with
  // these, and stay to the bit.
  for (Configuration c : {Configuration::kHorizontal, Configuration::kVertical})
    pinv_[static_cast<int>(c)] = PseudoInverse(ConfigurationAngle(c), kRoundOff);
}

Allocator::PatternSplit Allocator::SplitPatterns(double alpha) const {
  PatternSplit split;
  split.wrench = ThrustMatrix(alpha, width_, length_) * Patterns();
  split.norm = split.wrench.colwise().norm().transpose();
  const double cut = kWeakSingularValue * split.norm.maxCoeff();
  for (int k = 0; k < 4; ++k) split.kept[static_cast<std::size_t>(k)] = split.norm(k) > cut;
  return split;
}

Matrix46 Allocator::PatternPseudoInverse(double alpha) const {
  // B = W P^T with P the orthonormal patterns and W's columns orthogonal, so B^+ = P W^+
  // and W^+'s rows are w_k^T / |w_k|^2: the |w_k| are B's singular values, those at or
  // below the cut dropped as the SVD drops them. Agrees with the SVD's to 1e-13 relative
  // (tested); a 3 s continuous-tilt run spent 70 % of its time in the SVD (JacobiSVD and
  // its QR), every tick of a move.
  const PatternSplit split = SplitPatterns(alpha);
  Matrix46 rows = Matrix46::Zero();
  for (int k = 0; k < 4; ++k)
    if (split.kept[static_cast<std::size_t>(k)])
      rows.row(k) = split.wrench.col(k).transpose() / (split.norm(k) * split.norm(k));
  return Patterns() * rows;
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
  // With a failed thruster B's columns are no longer the patterns': the SVD.
  return any_failed_ ? PseudoInverse(alpha, kWeakSingularValue) : PatternPseudoInverse(alpha);
}

Vector4 Allocator::Allocate(double alpha, const Vector6& eta, const Vector6& tau_eta) const {
  return AllocateWithJacobian(alpha, Jacobian(eta), tau_eta);
}

Vector4 Allocator::AllocateWithJacobian(double alpha, const Matrix6& jacobian, const Vector6& tau_eta) const {
  const Vector6 tau_body = jacobian.transpose() * tau_eta;
  if (alpha == ConfigurationAngle(Configuration::kHorizontal)) return pinv_[0] * tau_body;
  if (alpha == ConfigurationAngle(Configuration::kVertical)) return pinv_[1] * tau_body;
  return PseudoInverse(alpha) * tau_body;
}

Vector4 Allocator::AllocateUnharmful(double alpha, const Vector6& eta, const Vector6& tau_eta) const {
  const bool configuration = alpha == ConfigurationAngle(Configuration::kHorizontal) ||
                             alpha == ConfigurationAngle(Configuration::kVertical);
  if (configuration || any_failed_) return Allocate(alpha, eta, tau_eta);
  const Eigen::Matrix4d& patterns = Patterns();
  const Vector6 w = Jacobian(eta).transpose() * tau_eta;
  const PatternSplit split = SplitPatterns(alpha);  // weak patterns dropped as B^+ drops them
  Vector4 f = Vector4::Zero();
  for (int j = 0; j < 4; ++j) {
    if (!split.kept[static_cast<std::size_t>(j)]) continue;
    const Vector6 g = split.wrench.col(j);
    const double norm = split.norm(j);
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 6; ++i) {
      if (std::abs(g(i)) <= kRoundOff * norm) continue;  // the pattern does not reach DOF i
      // What g(i) m may be: between 0 and w_i.
      const double a = std::min(0.0, w(i)) / g(i), b = std::max(0.0, w(i)) / g(i);
      lo = std::max(lo, std::min(a, b));
      hi = std::min(hi, std::max(a, b));
    }
    // 0 is always allowed (doing nothing harms nothing), so lo <= 0 <= hi.
    f += std::clamp(g.dot(w) / (norm * norm), lo, hi) * patterns.col(j);
  }
  return f;
}

}  // namespace tturt
