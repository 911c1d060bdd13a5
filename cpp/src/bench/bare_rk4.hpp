// The benchmark's scalar limit: not part of the core (the vehicle build does not ship it),
// linked into the Python module and the C++ tests only.
#pragma once

#include <cstdint>

#include "tturt/types.hpp"

namespace tturt {

/// Pose and velocity of the bare loop below.
struct BareState {
  Vector6 eta = Vector6::Zero();  ///< m, rad
  Vector6 nu = Vector6::Zero();   ///< m/s, rad/s
};

/// The benchmark's scalar limit (bare_rk4.cpp): `steps` RK4 steps of length h (s) of
/// the default vehicle's rigid body and hydrodynamics (diagonal M, Fossen's C(nu),
/// quadratic D, J(eta)) under the constant body force/moment tau_body (N, N m), written
/// as plain scalar code: no servo, thrusters, disturbance, controller or record. The
/// same model as a Plant of default PlantParams whose B f equals tau_body.
BareState BareRk4(const BareState& start, const Vector6& tau_body, double h, std::int64_t steps);

/// The real-water terms of the scalar limit below: what a realistic run adds to the
/// plant's step, each as plainly as it can be written.
struct BareTerms {
  Matrix64 b = Matrix64::Zero();    ///< B of the servo at rest
  Vector4 f_cmd = Vector4::Zero();  ///< the held thrust command, N
  double time_constant = 0.15;      ///< s, the thrusters' first-order lag (> 0): the thrust is a state
  Vector3 current_ned = Vector3::Zero();  ///< m/s, a constant current
  Vector3 cg_offset = Vector3::Zero();    ///< m, r_g (restoring moments with weight = buoyancy)
  double weight = 0.0;                    ///< N, m g
  /// Steps between two draws of twelve normal deviates (the sensor noise of one control
  /// tick, by the generator and distribution of the core's NoiseSource); 0: none.
  std::int64_t noise_every = 0;
  std::uint64_t seed = 0;
};

/// The scalar limit of a real-water run (bare_rk4.cpp): BareRk4's body with the thrust
/// lag (x = [eta, nu, thrust], 16 states), the current (C and D of the relative velocity,
/// the current's rate in the body frame), the restoring moments of the CG offset, and the
/// noise draws of `terms`. The same model as a Plant with those terms at rest; `thrust`:
/// the thrust at the start, the thrust at the end on return.
BareState BareRk4Real(const BareState& start, Vector4& thrust, const BareTerms& terms, double h, std::int64_t steps);

}  // namespace tturt
