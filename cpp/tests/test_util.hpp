// Helpers shared by the C++ tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <string>

#include "tturt/types.hpp"

namespace tturt::test {

/// max |a - b| <= tol, printing both matrices when not.
template <class A, class B>
::testing::AssertionResult AllNear(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return ::testing::AssertionFailure() << "shapes differ";
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol) return ::testing::AssertionSuccess();
  std::ostringstream out;
  out << "max |a - b| = " << err << " > " << tol << "\na =\n" << a << "\nb =\n" << b;
  return ::testing::AssertionFailure() << out.str();
}

/// The paper's simulation scenario: start and set point (m, rad).
inline Vector6 PaperStart() {
  return (Vector6() << 0.3, -0.3, 0.0, 30.0 * kDegree, -30.0 * kDegree, 30.0 * kDegree).finished();
}
inline Vector6 PaperSetpoint() { return (Vector6() << 0.0, 0.0, 0.3, 0.0, 0.0, 0.0).finished(); }

inline Vector6 V6(double a, double b, double c, double d, double e, double f) {
  return (Vector6() << a, b, c, d, e, f).finished();
}

}  // namespace tturt::test
