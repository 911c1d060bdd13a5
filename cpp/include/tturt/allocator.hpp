// Thrust allocation: f = B_w(alpha)^+ J(eta)^T tau_eta, where B_w is B(alpha) with the
// columns of failed thrusters zeroed, so the working thrusters produce the least-squares
// closest wrench and a failed one is never commanded.
#pragma once

#include <array>

#include "tturt/types.hpp"

namespace tturt {

/// Working or failed, thrusters 1..4.
using ThrusterSet = std::array<bool, 4>;

/// How the law's wrench is allocated while the servo moves (tilt control):
///   least-squares  B(alpha)^+, weak singular values dropped (Allocator::Allocate);
///   unharmful      the same per thrust pattern, limited so that no DOF is pushed against
///                  the law's demand or past it (Allocator::AllocateUnharmful).
enum class TiltAllocation : std::int8_t { kLeastSquares = 0, kUnharmful = 1 };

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
  /// Allocate, given J(eta) (a control tick has it already).
  Vector4 AllocateWithJacobian(double alpha, const Matrix6& jacobian, const Vector6& tau_eta) const;

  /// f for tau_eta at alpha that harms no DOF. B(alpha)'s four thrust patterns (all
  /// four thrusters alike; 1 and 3 against 2 and 4; 1 and 4 against 2 and 3; 1 and 2
  /// against 3 and 4) make orthogonal wrenches: x with z, y, roll with yaw, and pitch. Each
  /// pattern gets its least-squares thrust (weak ones dropped as Allocate drops them),
  /// limited so that it pushes no DOF i against the demand w_i = (J^T tau_eta)_i nor past
  /// it: where a pattern reaches two DOFs whose demands disagree it serves neither. In the
  /// configurations, or with a failed thruster (the patterns no longer apply), Allocate.
  Vector4 AllocateUnharmful(double alpha, const Vector6& eta, const Vector6& tau_eta) const;

  /// B_w(alpha)^+ of the working thrusters (a failed thruster's row is zero): cached in
  /// the configurations, else in closed form from the patterns (by the SVD with a failed
  /// thruster), weak singular values dropped.
  Matrix46 PseudoInverse(double alpha) const;

  const ThrusterSet& failed() const { return failed_; }

 private:
  /// B_w^+ by the SVD, singular values below relative_tolerance of the largest dropped.
  Matrix46 PseudoInverse(double alpha, double relative_tolerance) const;
  /// B^+ of all four thrusters in closed form from the thrust patterns (see the .cpp).
  Matrix46 PatternPseudoInverse(double alpha) const;
  /// B(alpha)'s split into its thrust patterns: column k of `wrench` is pattern k's wrench
  /// (B times the pattern; the columns are orthogonal), `norm` their norms (B's singular
  /// values), `kept` those above kWeakSingularValue of the largest.
  struct PatternSplit {
    Matrix64 wrench;
    Vector4 norm;
    std::array<bool, 4> kept;
  };
  PatternSplit SplitPatterns(double alpha) const;

  double width_, length_;
  ThrusterSet failed_;
  bool any_failed_;
  Matrix46 pinv_[2];  // of each configuration, computed once
};

}  // namespace tturt
