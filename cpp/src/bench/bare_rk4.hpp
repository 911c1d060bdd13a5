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

}  // namespace tturt
