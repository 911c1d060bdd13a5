// tturt-controller configuration: its one description (Serialize), validation, and the
// YAML file read and written through that description (yaml_io.hpp).
#include "tturt/node/config.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tturt/scenario.hpp"
#include "validate.hpp"

namespace tturt::node {
namespace {

std::string Num(double v) { return detail::Num(v); }

// The core names policy options as Python's argument does, "policy_options.<key>"; in
// files they are keys of the policy mapping: "controller.policy.<key>".
std::string FileFieldNames(std::string message) {
  static const std::string kCore = "controller.policy_options.";
  if (message.rfind(kCore, 0) == 0) message.replace(0, kCore.size(), "controller.policy.");
  return message;
}

std::string TomlHint(const std::string& source) {
  return source + ": a TOML configuration (before tturt 0.2); the configuration is YAML now: convert it with "
                  "`tturt config migrate " + source + " > config.yaml`";
}

}  // namespace

void Channels::Serialize(Archive* a) {
  a->Visit({"state", "", "vehicle state in (vehicle_state_t)"}, &state);
  a->Visit({"setpoint", "", "set point in (setpoint_t)"}, &setpoint);
  a->Visit({"thrust", "", "thrust commands out (thrust_command_t)"}, &thrust);
  a->Visit({"status", "", "controller status out (controller_status_t)"}, &status);
  a->Visit({"rollouts", "", "the predictive policy's rollouts out (rollouts_t), with debug.publish_rollouts"},
           &rollouts);
}

void Limits::Serialize(Archive* a) {
  a->Visit({"state_timeout", "s", "an older state means zero thrust from the next tick (at most 2)"}, &state_timeout);
  a->Visit({"state_clock_shared", "",
            "the state's utime is this computer's monotonic clock: the measurement's age decides staleness "
            "(FAULT_STATE_DELAYED), states stamped ahead of now are refused; false: the arrival time decides"},
           &state_clock_shared);
  a->Visit({"max_state_lead", "s", "with a shared clock: a state stamped further ahead of now is refused"},
           &max_state_lead);
  a->Visit({"jump_position", "m",
            "a state further from the fresh state in force than twice its speed over the time between them, "
            "plus this, is refused"},
           &jump_position);
  a->Visit({"jump_angle", "rad", "the same for the angles (twice the body rate, plus this)"}, &jump_angle);
  a->Visit({"workspace_min", "m, m, m", "set points outside the box [x, y, z] (earth frame, NED) are rejected"},
           &workspace_min);
  a->Visit({"workspace_max", "m, m, m", "upper corner of the box, each > workspace_min"}, &workspace_max);
  a->Visit({"max_setpoint_tilt", "rad", "largest |roll|, |pitch| of a set point, in (0, 85 deg]"},
           &max_setpoint_tilt);
  a->Visit({"max_state_distance", "m", "largest |x|, |y|, |z| of an accepted state"}, &max_state_distance);
  a->Visit({"max_state_tilt", "rad",
            "largest |pitch| the switching controller takes, 10 to 85 deg (the Euler singularity is at 90); "
            "beyond, up to 90 deg, pitch alone is controlled back to 5 deg inside it; any roll and yaw"},
           &max_state_tilt);
  a->Visit({"max_state_speed", "m/s", "largest |u|, |v|, |w| of an accepted state"}, &max_state_speed);
  a->Visit({"max_state_rate", "rad/s", "largest |p|, |q|, |r| of an accepted state"}, &max_state_rate);
  a->Visit({"command_validity_ticks", "",
            "control ticks each thrust command is valid for: the thrusters stop this soon after the last one"},
           &command_validity_ticks);
  a->Visit({"second_controller_hold", "s",
            "after a thrust command from another controller on the thrust channel, no thrust for this long"},
           &second_controller_hold);
  a->Visit({"setpoint_speed", "m/s",
            "how fast the tracked set point may move towards the one received (at most 2; .inf: at once)"},
           &setpoint_speed);
  a->Visit({"setpoint_turn_rate", "rad/s", "the same for each angle (at most pi; .inf: at once)"}, &setpoint_turn_rate);
}

void ControllerNodeConfig::Serialize(Archive* a) {
  a->Visit({"vehicle", "", "the controller's model of the vehicle: a mapping, or a file (vehicles/tturt.yaml)"},
           &model);
  a->Visit({"controller", "", "the switching controller (or a preset's name; or preset: NAME and keys over it)"},
           &controller);
  a->Group({"loop", "", "the fixed-rate control loop"}, [&] {
    a->Visit({"rate", "Hz", "control loop rate, 1 to 2000; the control period is 1 / rate"}, &rate);
    a->Visit({"status_rate", "Hz", "status messages, <= rate; 0: 10 Hz or the rate if lower"}, &status_rate);
    a->Visit({"realtime", "", "try SCHED_FIFO scheduling at `priority` and mlockall"}, &realtime);
    a->Visit({"priority", "", "SCHED_FIFO priority, 1 to 99"}, &priority);
    a->Visit({"spin_us", "us",
              "sleep until this long before each deadline, then spin to it: less wake-up jitter for a core's "
              "time (0: sleep to the deadline); with tick_on_state, spin from this long before the next state "
              "is due"},
             &spin_us);
    a->Visit({"tick_on_state", "",
              "tick as soon as each new state is accepted (latency: the compute time), not at the clock's deadlines; "
              "the clock ticks when no state has come for 1.5 periods. The states must come at the loop rate"},
             &tick_on_state);
    a->Visit({"cpu", "", "pin the loop's thread to this core (-1: no pinning; LCM's thread is never pinned)"}, &cpu);
  });
  a->Group({"lcm", "", "LCM transport"}, [&] {
    a->Visit({"url", "", "LCM provider URL (udpm://group:port?ttl=N; ttl=0 stays on this host)"}, &lcm_url);
  });
  a->Visit({"channels", "", "LCM channel names (non-empty, no whitespace)"}, &channels);
  a->Visit({"limits", "", "what the controller accepts"}, &limits);
  a->Visit({"signing", "", "signed messages (HMAC-SHA256, after MAVLink 2): off without a key file"}, &signing);
  a->Group({"debug", "", "what the controller publishes for a viewer (tturt view --live)"}, [&] {
    a->Visit({"publish_rollouts", "",
              "publish each predictive evaluation's two rollouts and their costs on channels.rollouts (the "
              "predictive policy only); off, none are recorded"},
             &publish_rollouts);
  });
}

ControllerParams DefaultNodeControllerParams() {
  ControllerParams params;
  params.policy.kind = SwitchingPolicy::kPredictive;
  params.max_thrust = VehicleParams::TturtThrusters().max_thrust;
  return params;
}

double DefaultSpreadTicks(double rate) { return std::max(1.0, std::round(rate / 100.0)); }

double MinimumSpreadTicks(const ControllerParams& params, double rate) {
  const double per_tick = std::max(1.0, std::floor(kMaxRolloutTicksPerSecond / rate));
  return std::ceil(static_cast<double>(RolloutTicksPerEvaluation(params)) / per_tick);
}

void ControllerNodeConfig::Validate() {
  using detail::Fail;
  try {
    if (!(rate >= 1.0 && rate <= 2000.0)) Fail("loop.rate", "must be in [1, 2000] Hz, got " + Num(rate));
    if (!(status_rate >= 0.0 && status_rate <= rate))  // 0: the default, see EffectiveStatusRate
      Fail("loop.status_rate",
           "must be >= 0 and <= loop.rate (" + Num(rate) + " Hz), got " + Num(status_rate));
    if (!(spin_us >= 0.0 && spin_us <= 5000.0))
      Fail("loop.spin_us", "must be in [0, 5000] us, got " + Num(spin_us));
    if (cpu < -1 || cpu > 1023) Fail("loop.cpu", "must be -1 (none) or a core number, got " + std::to_string(cpu));
    if (priority < 1 || priority > 99)
      Fail("loop.priority", "must be in [1, 99], got " + std::to_string(priority));
    if (lcm_url.empty()) Fail("lcm.url", "must not be empty");
    if (std::any_of(lcm_url.begin(), lcm_url.end(), [](unsigned char c) { return std::isspace(c) || c < 0x20; }))
      Fail("lcm.url", "must not contain whitespace or control characters");
    using Channel = std::pair<const char*, const std::string&>;
    for (const auto& [name, value] :
         {Channel{"channels.state", channels.state}, {"channels.setpoint", channels.setpoint},
          {"channels.thrust", channels.thrust}, {"channels.status", channels.status},
          {"channels.rollouts", channels.rollouts}}) {
      names::CheckChannel(name, value);
    }
    signing.Validate();
    if (publish_rollouts && controller.policy.kind != SwitchingPolicy::kPredictive)
      Fail("debug.publish_rollouts", "only the predictive policy has rollouts; this controller's policy is " +
                                         std::string(PolicyInfoOf(controller.policy.kind).name));
    if (publish_rollouts && controller.continuous_tilt)
      Fail("debug.publish_rollouts", "continuous tilt's servo planner has no rollouts to publish (its seven "
                                     "candidates are not the rollouts_t message's two branches)");
    // Plausible ranges, for the units a file gets wrong (ms for s, deg for rad, mN for N):
    // a value beyond one would be dangerous on a vehicle, so it is refused with a hint.
    if (!(limits.state_timeout > 0.0 && limits.state_timeout <= kMaxStateTimeout))
      Fail("limits.state_timeout", "must be in (0, " + Num(kMaxStateTimeout) +
                                       "] s (seconds: 100 ms is 0.1), got " + Num(limits.state_timeout));
    detail::RequireNonNegative("limits.max_state_lead", limits.max_state_lead);
    detail::RequireNonNegative("limits.jump_position", limits.jump_position);
    detail::RequireNonNegative("limits.jump_angle", limits.jump_angle);
    if (limits.command_validity_ticks < 1 || limits.command_validity_ticks > 1000)
      Fail("limits.command_validity_ticks", "must be 1 to 1000, got " + std::to_string(limits.command_validity_ticks));
    detail::RequireNonNegative("limits.second_controller_hold", limits.second_controller_hold);
    if (!(limits.setpoint_speed > 0.0 && (limits.setpoint_speed <= kMaxSetpointSpeed || std::isinf(limits.setpoint_speed))))
      Fail("limits.setpoint_speed", "must be in (0, " + Num(kMaxSetpointSpeed) + "] m/s, or .inf for no limit, got " +
                                        Num(limits.setpoint_speed));
    if (!(limits.setpoint_turn_rate > 0.0 &&
          (limits.setpoint_turn_rate <= kMaxSetpointTurnRate || std::isinf(limits.setpoint_turn_rate))))
      Fail("limits.setpoint_turn_rate", "must be in (0, " + Num(kMaxSetpointTurnRate) +
                                            "] rad/s (radians: 30 deg/s is 0.5236), or .inf for no limit, got " +
                                            Num(limits.setpoint_turn_rate));
    for (int k = 0; k < 3; ++k) {
      const std::string axis = std::string("[") + "xyz"[k] + "]";
      detail::RequireFinite("limits.workspace_min" + axis, limits.workspace_min(k));
      detail::RequireFinite("limits.workspace_max" + axis, limits.workspace_max(k));
      if (!(limits.workspace_min(k) < limits.workspace_max(k)))
        Fail("limits.workspace_max" + axis, "must be > limits.workspace_min" + axis + " (" +
                                                Num(limits.workspace_min(k)) + "), got " +
                                                Num(limits.workspace_max(k)));
    }
    if (!(limits.max_setpoint_tilt > 0.0 && limits.max_setpoint_tilt <= kMaxPitch))
      Fail("limits.max_setpoint_tilt", "must be in (0, 85 deg] = (0, " + Num(kMaxPitch) + "] rad, got " +
                                           Num(limits.max_setpoint_tilt));
    detail::RequirePositive("limits.max_state_distance", limits.max_state_distance);
    if (!(limits.max_state_tilt >= 10.0 * kDegree && limits.max_state_tilt <= kMaxPitch))  // Euler singularity
      Fail("limits.max_state_tilt", "must be in [10, 85 deg] = [" + Num(10.0 * kDegree) + ", " + Num(kMaxPitch) +
                                        "] rad, got " + Num(limits.max_state_tilt));
    detail::RequirePositive("limits.max_state_speed", limits.max_state_speed);
    detail::RequirePositive("limits.max_state_rate", limits.max_state_rate);
    if (!(controller.max_thrust > 0.0 && std::isfinite(controller.max_thrust)))
      Fail("controller.max_thrust", "must be finite and > 0 on a vehicle, got " + Num(controller.max_thrust));
    const double rated = model.thrusters.max_thrust;
    if (std::isfinite(rated) && controller.max_thrust > kMaxThrustOverRating * rated)
      Fail("controller.max_thrust", "must be at most " + Num(kMaxThrustOverRating) + " x the vehicle's rating (" +
                                        Num(rated) + " N, vehicle.thrusters.max_thrust): newtons, got " +
                                        Num(controller.max_thrust));
    if (!(controller.max_tilt_error > 0.0 && controller.max_tilt_error <= 45.0 * kDegree))
      Fail("controller.max_tilt_error", "must be in (0, 45 deg] = (0, " + Num(45.0 * kDegree) + "] rad, got " +
                                            Num(controller.max_tilt_error));
    // Checked here too so that these fields carry their table in the message.
    if (!(controller.tilt_duration == 0.0 ||
          (controller.tilt_duration >= kMinNodeTiltDuration && controller.tilt_duration <= kMaxTiltDuration)))
      Fail("controller.tilt_duration", "must be 0 (an instant servo, simulated) or in [" + Num(kMinNodeTiltDuration) +
                                           ", " + Num(kMaxTiltDuration) +
                                           "] s (seconds: 600 ms is 0.6; no servo tilts 90 deg faster), got " +
                                           Num(controller.tilt_duration));
    detail::RequirePositive("controller.position_reference", controller.position_reference);
    detail::RequirePositive("controller.angle_reference", controller.angle_reference);
    try {
      model.Validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("vehicle.") + e.what());
    }
    controller.control_period = 1.0 / rate;
    PolicyParams& policy = controller.policy;
    if (spread_ticks_from_rate) policy.spread_ticks = DefaultSpreadTicks(rate);
    if (policy.kind == SwitchingPolicy::kPredictive && policy.horizon > 0.0 && policy.rollout_step > 0.0) {
      // Never a late tick: the rollouts of one control tick must fit the budget.
      const double least = MinimumSpreadTicks(controller, rate);
      if (spread_ticks_from_rate) {
        policy.spread_ticks = std::max(policy.spread_ticks, least);
      } else if (policy.spread_ticks < least) {
        Fail("controller.policy.spread_ticks",
             "one predictive evaluation is " + std::to_string(RolloutTicksPerEvaluation(controller)) +
                 " rollout ticks; over " + Num(policy.spread_ticks) + " control tick(s) at " + Num(rate) +
                 " Hz that is more than the " + Num(std::max(1.0, std::floor(kMaxRolloutTicksPerSecond / rate))) +
                 " per tick that keep every tick on time: set it >= " + Num(least) +
                 " (or leave it unset), or shorten the tilt or horizon");
      }
    }
    try {
      (void)Allocator(model.width, model.length, controller.failed_thrusters);  // at least two working
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("controller.") + e.what());
    }
    try {
      controller.Validate(model);  // the gains and eq. 18: "gains.kd[2]: ...", the policy's options
    } catch (const std::invalid_argument& e) {
      throw ConfigError(FileFieldNames(std::string("controller.") + e.what()));
    }
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

ControllerNodeConfig ParseControllerConfig(const std::string& text, const std::string& source,
                                           std::optional<SwitchingPolicy> switching_policy,
                                           const std::string& base_dir, const ReadOptions& options) {
  if (yaml_io::LooksLikeToml(text)) throw ConfigError(TomlHint(source));
  ControllerNodeConfig config;
  const ReadReport report =
      yaml_io::Read(text, source, [&](Archive* a) { config.Serialize(a); }, options, base_dir);
  config.spread_ticks_from_rate = !report.Has("controller.policy.spread_ticks");
  // The output stage's limit is the vehicle's rating unless the file sets one (TTURT's 60 N
  // would overdrive a vehicle rated lower).
  if (!report.Has("controller.max_thrust") && std::isfinite(config.model.thrusters.max_thrust))
    config.controller.max_thrust = config.model.thrusters.max_thrust;
  // A key file named in a file is found beside it, like a vehicle file.
  if (config.signing.enabled() && std::filesystem::path(config.signing.key_file).is_relative())
    config.signing.key_file =
        std::filesystem::absolute(std::filesystem::path(base_dir) / config.signing.key_file).lexically_normal().string();
  // An override keeps the file's option values. An option the file changes from its default
  // that the new policy does not have is an error (a setting that would be lost); options
  // left at their defaults (the template writes them all) are not.
  if (switching_policy && *switching_policy != config.controller.policy.kind) {
    config.controller.policy.kind = *switching_policy;
    const PolicyInfo& info = PolicyInfoOf(*switching_policy);
    const PolicyParams defaults;
    static const std::string kPrefix = "controller.policy.";
    for (const auto& [path, where] : report.where) {
      if (path.rfind(kPrefix, 0) != 0 || path == kPrefix + "name") continue;
      const std::string key = path.substr(kPrefix.size());
      bool known = false;
      for (const PolicyOption& o : info.options) known = known || key == o.name;
      if (known) continue;
      for (const PolicyInfo& other : SwitchingPolicies())
        for (const PolicyOption& o : other.options)
          if (key == o.name && config.controller.policy.*o.field != defaults.*o.field)
            throw ConfigError(where + ": " + path + ": is not an option of policy '" + info.name +
                              "' (the switching policy was overridden)");
    }
  }
  try {
    config.Validate();
  } catch (const std::invalid_argument& e) {
    throw yaml_io::Located(e, report, source);
  }
  return config;
}

namespace {

// The top-level keys of a YAML text, read from the lines that start with one (enough to
// tell a scenario from a daemon's configuration; the strict reader checks the rest).
std::vector<std::string> TopLevelKeys(const std::string& text) {
  std::vector<std::string> keys;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    const std::size_t colon = line.find(':');
    if (!line.empty() && std::isalpha(static_cast<unsigned char>(line[0])) && colon != std::string::npos)
      keys.push_back(line.substr(0, colon));
  }
  return keys;
}

// The top-level keys of a description (its fields' first path segments).
std::set<std::string> DescribedKeys(const yaml_io::Visitor& visit) {
  std::set<std::string> keys;
  for (const FieldDoc& field : yaml_io::Describe(visit)) keys.insert(field.path.substr(0, field.path.find('.')));
  return keys;
}

// A scenario holds a key only scenarios have (eta0, plant, ...) and none only the daemon's
// file has (loop, limits, ...); vehicle and controller are both's. The keys are the two
// descriptions' own.
bool IsScenario(const std::string& text) {
  static const std::set<std::string> kScenario = DescribedKeys([](Archive* a) { Scenario().Serialize(a); });
  static const std::set<std::string> kDaemon =
      DescribedKeys([](Archive* a) { ControllerNodeConfig().Serialize(a); });
  bool scenario = false, daemon = false;
  for (const std::string& key : TopLevelKeys(text)) {
    scenario = scenario || (kScenario.count(key) && !kDaemon.count(key));
    daemon = daemon || (kDaemon.count(key) && !kScenario.count(key));
  }
  return scenario && !daemon;
}

// A scenario's vehicle and controller, as the daemon runs them (tturt sil gives the daemon
// the same): its control period as the loop's rate, ideal thrusters limited to the
// vehicle's rating.
ControllerNodeConfig FromScenario(const std::string& text, const std::string& source,
                                  std::optional<SwitchingPolicy> switching_policy, const std::string& base_dir,
                                  const ReadOptions& options) {
  Scenario scenario;
  const ReadReport report = yaml_io::Read(text, source, [&](Archive* a) { scenario.Serialize(a); }, options, base_dir);
  try {
    scenario.Validate();
  } catch (const std::invalid_argument& e) {
    throw yaml_io::Located(e, report, source);
  }
  ControllerNodeConfig config;
  config.model = scenario.vehicle;
  config.controller = scenario.controller;
  if (!std::isfinite(config.controller.max_thrust)) config.controller.max_thrust = scenario.vehicle.thrusters.max_thrust;
  config.rate = 1.0 / scenario.controller.control_period;
  config.spread_ticks_from_rate = !report.Has("controller.policy.spread_ticks");
  if (switching_policy) config.controller.policy.kind = *switching_policy;
  try {
    config.Validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + " (a scenario, as the daemon runs it): " + e.what());
  }
  return config;
}

}  // namespace

ControllerNodeConfig LoadControllerConfig(const std::string& path, std::optional<SwitchingPolicy> switching_policy,
                                          const ReadOptions& options) {
  if (std::filesystem::path(path).extension() == ".toml") throw ConfigError(TomlHint(path));
  const std::string text = yaml_io::ReadText(path);
  const std::string dir = std::filesystem::path(path).parent_path().string();
  if (IsScenario(text)) return FromScenario(text, path, switching_policy, dir.empty() ? "." : dir, options);
  return ParseControllerConfig(text, path, switching_policy, dir.empty() ? "." : dir, options);
}

std::string FormatControllerConfig(const ControllerNodeConfig& config) {
  std::string out = DumpYaml(config,
                             "tturt-controller configuration (YAML, tturt-controller --config FILE). Every\n"
                             "key is optional: a missing one keeps the built-in default. Units are SI, angles\n"
                             "in radians. docs/parameters.md describes every key.");
  if (config.spread_ticks_from_rate) {  // written as a comment: it follows loop.rate while not set
    const std::string key = "    spread_ticks: ";
    const auto at = out.find(key);
    if (at != std::string::npos) {
      out.insert(at + 4, "# (follows loop.rate while not set) ");
    }
  }
  return out;
}

}  // namespace tturt::node
