// Digests of the parameters two daemons must agree on: the plant states its vehicle's and
// servo's in every vehicle_state_t, the controller compares them with its own and
// publishes its three in its status. A digest is 63 bits of FNV-1a over the parameters'
// canonical YAML (yaml_io::Write without comments: the values, not their documentation),
// never 0, which on the wire means "not stated". It detects a mismatch; it is no
// security (signing is).
#pragma once

#include <cstdint>
#include <string>

#include "tturt/controller.hpp"
#include "tturt/vehicle.hpp"

namespace tturt::node {

/// 63-bit FNV-1a of `text`, in [1, 2^63 - 1].
std::int64_t Digest(const std::string& text);
/// The vehicle: mass, damping, geometry, restoring, thruster rating (its whole file).
std::int64_t VehicleDigest(const VehicleParams& vehicle);
/// The servo as the controller models it: its full-tilt duration T_tilt, s.
std::int64_t ServoDigest(double tilt_duration);
/// The controller's parameters: law, gains, terms, policy, limits of the output stage.
std::int64_t ControllerDigest(const ControllerParams& params);

}  // namespace tturt::node
