// Configuration of the tturt-controller daemon: defaults, a TOML file, validation.
// No LCM and no I/O beyond reading the file: the daemon and the tests share it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "tturt/controller.hpp"
#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt::node {

/// A bad configuration: the message names the file, the line where known, and the field
/// ("gains.kd[z]", "loop.rate", ...). Derived from std::invalid_argument so that the
/// bindings turn it into a Python ValueError.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Channels {
  std::string state = "TTURT_STATE";
  std::string setpoint = "TTURT_SETPOINT";
  std::string thrust = "TTURT_THRUST";
  std::string status = "TTURT_STATUS";
};

/// Limits on what the controller accepts and commands (section [limits]).
struct Limits {
  double max_thrust = 60.0;     ///< N per thruster; commands are scaled to keep direction
  double state_timeout = 0.1;   ///< s: an older state means zero thrust from the next tick
  /// Set points outside this box (earth frame, m) are rejected.
  Vector3 workspace_min = Vector3(-10.0, -10.0, 0.0);  // z = 0: the surface (NED)
  Vector3 workspace_max = Vector3(10.0, 10.0, 50.0);
  double max_setpoint_tilt = 60.0 * kDegree;  ///< rad: |roll|, |pitch| of a set point
  /// States outside these bounds are rejected (a navigation fault, not a pose to fight).
  double max_state_distance = 1000.0;         ///< m, |x|, |y|, |z|
  double max_state_tilt = kMaxPitch;     ///< rad, |roll| and |pitch| (Euler singularity)
  double max_state_speed = 10.0;              ///< m/s, |u|, |v|, |w|
  double max_state_rate = 10.0;               ///< rad/s, |p|, |q|, |r|
  /// Thrust only while the measured tilt angle is this close to the configuration's,
  /// rad: a servo that has not arrived (or a restart with the thrusters elsewhere)
  /// must not turn thrust into the wrong directions.
  double max_tilt_error = 5.0 * kDegree;
};

/// The daemon's controller defaults: the core's ControllerParams with the predictive
/// switching policy (the best measured: it converges with tilts of up to 3.5 s where the
/// paper's rule fails from 1.5 s). The core itself keeps the paper's rule by default.
ControllerParams DefaultNodeControllerParams();

/// spread_ticks of the predictive policy when the file does not set it: one evaluation
/// spread over about 10 ms whatever the loop rate, max(1, round(rate / 100)).
double DefaultSpreadTicks(double rate);

/// The predictive policy must never make a tick late: the rollout ticks it runs in one
/// control tick (an evaluation's 2 x ceil((T_tilt + horizon) / rollout_step), divided by
/// spread_ticks) are at most this many per second of control period. A rollout tick (one
/// law + allocation + RK4 step) costs about 0.4 us here, 1-2.6 us with cold caches or a
/// busy host: 250,000/s keeps the rollouts within 25 % of each period at 1 us each.
constexpr double kMaxRolloutTicksPerSecond = 250000.0;

/// The least spread_ticks that keeps the predictive rollouts within
/// kMaxRolloutTicksPerSecond at `rate`.
double MinimumSpreadTicks(const ControllerParams& params, double rate);

struct ControllerNodeConfig {
  /// law, switching function, gains, tilt duration, switching policy and its options,
  /// tilt control, failed thrusters ([controller] and [policy]). control_period is
  /// 1 / rate; max_thrust and max_tilt_error are copied from [limits] by Validate.
  ControllerParams controller = DefaultNodeControllerParams();
  /// True while [policy] spread_ticks is not set: Validate then sets
  /// controller.policy.spread_ticks = max(DefaultSpreadTicks(rate), MinimumSpreadTicks())
  /// (the second only with very long tilts or horizons), so a --rate or --tilt-duration
  /// override keeps an evaluation spread over about 10 ms, and never makes a tick late.
  /// A spread_ticks set below MinimumSpreadTicks is an error.
  bool spread_ticks_from_rate = true;
  /// The controller's model of the vehicle (mass for the stability check, W and L for B).
  /// The paper's TTURT; not in the file (a different vehicle is a code change, not a setting).
  VehicleParams model;
  double rate = 100.0;          ///< Hz, control loop rate ([loop] rate), 1 to 2000
  /// Hz, status messages ([loop] status_rate), <= rate; 0: 10 Hz, or the rate if lower.
  double status_rate = 0.0;
  bool realtime = true;         ///< try SCHED_FIFO + mlockall ([loop] realtime)
  int priority = 50;            ///< SCHED_FIFO priority 1..99 ([loop] priority)
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";  ///< [lcm] url
  Channels channels;            ///< [channels]
  Limits limits;                ///< [limits]

  /// Checks every field and the controller's params (Q condition included); sets
  /// controller.control_period = 1 / rate (so calling it again after changing the rate
  /// is right). Throws ConfigError naming the field.
  void Validate();

  /// The status rate in force: status_rate, or min(10 Hz, rate) when it is 0.
  double EffectiveStatusRate() const { return status_rate > 0.0 ? status_rate : std::min(10.0, rate); }
};

/// Parses the TOML subset this project uses (tables, bare `key = value` with numbers,
/// booleans, double-quoted strings with only the \" and \\ escapes, and arrays of
/// numbers; `#` comments; no dotted keys) over the defaults. Unknown
/// tables or keys, wrong types and duplicate keys are errors. `source` names the text
/// in messages (a file name). The [policy] table holds options of the switching policy
/// ([controller] switching_policy, or `switching_policy` when given: a command-line
/// override), checked against the registry (policy.hpp) once the whole text is read, so
/// the two tables may come in either order. Validates the result. Throws ConfigError.
ControllerNodeConfig ParseControllerConfig(const std::string& text, const std::string& source = "<config>",
                                           std::optional<SwitchingPolicy> switching_policy = std::nullopt);

/// Reads and parses a file. Throws ConfigError (also when it cannot be read).
ControllerNodeConfig LoadControllerConfig(const std::string& path,
                                          std::optional<SwitchingPolicy> switching_policy = std::nullopt);

/// The configuration as TOML, every field written (a template for users; parses back
/// to an equal configuration). [policy] lists the chosen policy's options with the
/// registry's docs; spread_ticks is written commented out while it follows the rate.
std::string FormatControllerConfig(const ControllerNodeConfig& config);

}  // namespace tturt::node
