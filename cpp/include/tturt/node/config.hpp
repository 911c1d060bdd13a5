// Configuration of the tturt-controller daemon: defaults, a YAML file (yaml_io.hpp),
// validation. No LCM and no I/O beyond reading files: the daemon and the tests share it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "tturt/controller.hpp"
#include "tturt/names.hpp"
#include "tturt/node/signing.hpp"
#include "tturt/yaml_io.hpp"
#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt::node {

/// A bad configuration: the message names the file, the line where known, and the field
/// ("controller.gains.kd[2]", "loop.rate", ...). A ParamError, so a std::invalid_argument
/// that the bindings turn into a Python ValueError.
using ConfigError = ParamError;

struct Channels {
  std::string state = names::kStateChannel;
  std::string setpoint = names::kSetpointChannel;
  std::string thrust = names::kThrustChannel;
  std::string status = names::kStatusChannel;
  std::string rollouts = names::kRolloutsChannel;

  void Serialize(Archive* a);
};

/// Limits on what the controller accepts (section limits). What it commands is limited
/// by the controller's output stage (controller.max_thrust, controller.max_tilt_error).
struct Limits {
  double state_timeout = 0.1;   ///< s: an older state means zero thrust from the next tick
  /// The state's utime is this computer's monotonic clock (tturt-sim, a navigation filter
  /// on this computer): the measurement's age decides staleness, and a state stamped more
  /// than max_state_lead ahead of now is refused. False: the arrival time decides (a
  /// sender whose clock differs).
  bool state_clock_shared = true;
  double max_state_lead = 0.05;  ///< s
  /// A state whose pose moved further from the fresh state in force than its velocity
  /// allows over the time between them (twice the larger speed, plus these) is refused.
  double jump_position = 0.05;         ///< m
  double jump_angle = 5.0 * kDegree;   ///< rad
  /// Set points outside this box (earth frame, m) are rejected.
  Vector3 workspace_min = Vector3(-10.0, -10.0, 0.0);  // z = 0: the surface (NED)
  Vector3 workspace_max = Vector3(10.0, 10.0, 50.0);
  double max_setpoint_tilt = 60.0 * kDegree;  ///< rad: |roll|, |pitch| of a set point
  /// States outside these bounds are rejected (a navigation fault, not a pose to fight).
  double max_state_distance = 1000.0;         ///< m, |x|, |y|, |z|
  /// rad, |pitch| the switching controller takes (10 to 85 deg: the ZYX Euler singularity
  /// is at 90); beyond, up to 90 deg, the pitch recovery. Any roll and yaw.
  double max_state_tilt = kMaxPitch;
  double max_state_speed = 10.0;              ///< m/s, |u|, |v|, |w|
  double max_state_rate = 10.0;               ///< rad/s, |p|, |q|, |r|
  /// Control ticks each thrust command is valid for (thrust_command_t.valid_us): the
  /// thrusters stop this soon after the last command.
  std::int32_t command_validity_ticks = 3;
  /// s: after a thrust command from another controller, no thrust for this long.
  double second_controller_hold = 1.0;
  /// How fast the set point the controller tracks may move towards the one received: a
  /// forged or mistyped set point cannot yank the vehicle. .inf: no limit.
  double setpoint_speed = 0.5;               ///< m/s
  double setpoint_turn_rate = 30.0 * kDegree;  ///< rad/s, each angle

  void Serialize(Archive* a);
};

/// Plausible ranges of the daemon's settings: a value beyond one is a unit mistaken (ms for
/// s, deg for rad) or a typo, and dangerous on a vehicle, so Validate refuses it.
constexpr double kMaxStateTimeout = 2.0;          ///< s, limits.state_timeout
constexpr double kMaxSetpointSpeed = 2.0;         ///< m/s, limits.setpoint_speed (.inf allowed: no limit)
constexpr double kMaxSetpointTurnRate = kPi;      ///< rad/s, limits.setpoint_turn_rate (.inf allowed)
constexpr double kMaxThrustOverRating = 10.0;     ///< controller.max_thrust / vehicle.thrusters.max_thrust
constexpr double kMinNodeTiltDuration = 0.05;     ///< s, controller.tilt_duration (or 0: instant, simulated)

/// The daemon's controller defaults: the core's ControllerParams with the predictive
/// switching policy (the best measured: it converges with tilts of up to 3.5 s where the
/// paper's rule fails from 1.5 s) and the thrust limit of TTURT's thrusters (VehicleParams::thrusters, 60 N). The core itself keeps the
/// paper's rule and ideal thrusters by default.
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
  /// The controller (section controller, its policy and gains included); control_period
  /// is 1 / rate, set by Validate.
  ControllerParams controller = DefaultNodeControllerParams();
  /// True while controller.policy.spread_ticks is not set: Validate then sets
  /// controller.policy.spread_ticks = max(DefaultSpreadTicks(rate), MinimumSpreadTicks())
  /// (the second only with very long tilts or horizons), so a --rate or --tilt-duration
  /// override keeps an evaluation spread over about 10 ms, and never makes a tick late.
  /// A spread_ticks set below MinimumSpreadTicks is an error.
  bool spread_ticks_from_rate = true;
  /// The controller's model of the vehicle (section vehicle: a mapping, or a file such
  /// as the shipped vehicles/tturt.yaml): mass for the stability check, W and L for B,
  /// the whole model for the predictive rollouts. Default: the paper's TTURT.
  VehicleParams model;
  double rate = 100.0;          ///< Hz, control loop rate (loop.rate), 1 to 2000
  /// Hz, status messages (loop.status_rate), <= rate; 0: 10 Hz, or the rate if lower.
  double status_rate = 0.0;
  bool realtime = true;         ///< try SCHED_FIFO + mlockall (loop.realtime)
  int priority = 50;            ///< SCHED_FIFO priority 1..99 (loop.priority)
  /// us: sleep until this long before each deadline, then spin to it (0: sleep to the
  /// deadline). Trades a core's time for less wake-up jitter (loop.spin_us).
  double spin_us = 0.0;
  /// Tick as soon as each new state is accepted (state-to-thrust latency: the compute
  /// time) instead of at the clock's deadlines; the clock ticks anyway once no state has
  /// come for 1.5 periods, so staleness still zeroes the thrust on time. The navigation
  /// must publish at loop.rate: ticks are counted as control periods (loop.tick_on_state).
  bool tick_on_state = false;
  /// The core the loop's thread is pinned to (-1: none; LCM's thread is never pinned).
  int cpu = -1;
  std::string lcm_url = names::kVehicleUrl;  ///< lcm.url
  Channels channels;            ///< channels
  Limits limits;                ///< limits
  SigningConfig signing;        ///< signing: signed messages (off without a key file)
  /// Publish each predictive evaluation's rollouts on channels.rollouts (rollouts_t), for
  /// a viewer (debug.publish_rollouts). Off, the controller records none of them.
  bool publish_rollouts = false;

  /// Checks every field and the controller's params (Q condition included); sets
  /// controller.control_period = 1 / rate (so calling it again after changing the rate
  /// is right). Throws ConfigError naming the field.
  void Validate();

  /// The one description of the file: vehicle, controller, loop, lcm, channels, limits, signing, debug.
  void Serialize(Archive* a);

  /// The status rate in force: status_rate, or min(10 Hz, rate) when it is 0.
  double EffectiveStatusRate() const { return status_rate > 0.0 ? status_rate : std::min(10.0, rate); }
};

/// Parses YAML text over the defaults (config.yaml in the repository is the annotated
/// template; docs/parameters.md the reference). Unknown keys, wrong types, duplicate keys
/// and degrees for radians are errors; `vehicle: FILE` reads the vehicle from FILE,
/// relative to `base_dir`, `vehicle: NAME` a shipped one from options.search_dirs. `switching_policy`, when given, overrides controller.policy.name
/// (a command-line override; the file's options must then be options of that policy).
/// Validates the result. Throws ConfigError naming source, line and field; a TOML text
/// (the format before 0.2) gets a one-line hint to convert it.
ControllerNodeConfig ParseControllerConfig(const std::string& text, const std::string& source = "<config>",
                                           std::optional<SwitchingPolicy> switching_policy = std::nullopt,
                                           const std::string& base_dir = ".", const ReadOptions& options = {});

/// Reads and parses a file: the daemon's configuration, or a scenario file (top-level
/// eta0, plant, simulation, ... and none of loop, lcm, channels, limits, signing), whose
/// vehicle and controller it takes as `tturt sil` gives them to the daemon (its control
/// period as loop.rate, ideal thrusters limited to the vehicle's rating; the rest the
/// daemon's defaults). Throws ConfigError (also when it cannot be read).
ControllerNodeConfig LoadControllerConfig(const std::string& path,
                                          std::optional<SwitchingPolicy> switching_policy = std::nullopt,
                                          const ReadOptions& options = {});

/// The configuration as YAML, every field written with its unit and meaning (a template
/// for users; parses back to an equal configuration). While spread_ticks follows the
/// rate it is written as a comment.
std::string FormatControllerConfig(const ControllerNodeConfig& config);

}  // namespace tturt::node
