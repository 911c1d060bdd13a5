// Thruster model: command limiting, first-order lag, failures.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "tturt/serialize.hpp"
#include "tturt/types.hpp"

namespace tturt {

/// What a thruster can do: a vehicle file's `thrusters` (its hardware) and the plant's
/// (a run's). The defaults are ideal thrusters.
struct ThrusterRating {
  /// f_max, per-thruster thrust limit, N. Infinity (default) = ideal thrusters.
  double max_thrust = std::numeric_limits<double>::infinity();
  /// tau_thr, first-order thrust lag time constant, s. 0 (default) = no lag.
  double time_constant = 0.0;
  /// N: a command below this in magnitude gives no thrust (a propeller that does not
  /// turn, or turns uselessly, at low command). 0 (default) = none.
  double deadband = 0.0;

  void Validate() const;
  void Serialize(Archive* a);
};

/// The plant's thrusters: a rating and the failures of this run.
struct ThrusterParams : ThrusterRating {
  /// Failed thrusters produce no thrust whatever they are commanded.
  std::array<bool, 4> failed{{false, false, false, false}};

  void Validate() const;
  void Serialize(Archive* a);
};

/// Scales the whole vector so that max |f_i| <= f_max: keeps the direction of the
/// commanded wrench (clipping each thruster on its own would not).
Vector4 SaturateThrust(const Vector4& f, double max_thrust);

/// The command each thruster follows: zero where |f_i| < deadband (N), f_i elsewhere.
Vector4 ApplyDeadband(const Vector4& f, double deadband);

/// df/dt of the actual thrust: (f_cmd - f) / tau_thr. Requires time_constant > 0.
Vector4 ThrustRate(const ThrusterParams& params, const Vector4& command, const Vector4& actual);

/// The thrust the thrusters really produce: failed ones give zero.
Vector4 ApplyFailures(const ThrusterParams& params, const Vector4& thrust);

/// The one rule of a list of thruster indices (failed thrusters, in files and in Python):
/// why `index` cannot be added to `flags`, the indices so far (whole numbers 0..3, each
/// once); empty if it can. `shown`: the index as written, for the message.
std::string ThrusterIndexProblem(double index, const std::array<bool, 4>& flags, const std::string& shown);

/// Indices as four flags, by that rule; std::invalid_argument "name: why" otherwise.
std::array<bool, 4> ThrusterFlags(const std::string& name, const std::vector<double>& indices);

}  // namespace tturt
