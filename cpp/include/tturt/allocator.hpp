// Thrust allocation: f = B_w(alpha)^+ J(eta)^T tau_eta, where B_w is B(alpha) with the
// columns of failed thrusters zeroed, so the working thrusters produce the least-squares
// closest wrench and a failed one is never commanded.
#pragma once

#include <array>

#include "tturt/types.hpp"

namespace tturt {

/// Working or failed, thrusters 1..4.
using ThrusterSet = std::array<bool, 4>;

class Allocator {
 public:
  /// Singular values below this share of the largest are dropped at angles between the
  /// configurations: B has rank 4 there, but its weak directions (the vertical ones near
  /// alpha = 0, say) would ask for huge thrusts to make a small wrench.
  /// 0.2 keeps rank 4 from about 24 to 72 deg; measured on the closed loop (README).
  static constexpr double kWeakSingularValue = 0.2;

  /// width, length: m (B(alpha), eq. 5); failed: thrusters the allocation must not use.
  /// Throws std::invalid_argument when fewer than two thrusters work: a single one
  /// pushes every DOF of a configuration at once and can hold none of them alone.
  Allocator(double width, double length, const ThrusterSet& failed = {});

  /// f for tau_eta (earth frame) at the tilt angle alpha (rad). The two configurations'
  /// pseudo-inverses are cached (exact rank); other angles drop weak singular values.
  Vector4 Allocate(double alpha, const Vector6& eta, const Vector6& tau_eta) const;

  /// B_w(alpha)^+ of the working thrusters (a failed thruster's row is zero).
  Matrix46 PseudoInverse(double alpha) const;

  const ThrusterSet& failed() const { return failed_; }

 private:
  Matrix46 PseudoInverse(double alpha, double relative_tolerance) const;

  double width_, length_;
  ThrusterSet failed_;
  Matrix46 pinv_[2];  // of each configuration, computed once
};

}  // namespace tturt
