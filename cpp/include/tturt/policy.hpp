// Switching policies: when to leave the configuration in force for the other one.
//
// Every policy sees, at each control tick outside a tilt, the dimensionless errors
// d_i = |e_i| / ref_i, their rates and how long the vehicle has been in its
// configuration. With H = max(d_x, d_y, d_yaw) and V = max(d_z, d_roll, d_pitch):
//   paper       the paper's rule: horizontal if H >= V, else vertical (no deadband);
//   hysteresis  leave only when the other half's error exceeds (1 + margin) x this one's;
//   dwell       the paper's rule, but stay at least dwell_factor x T_tilt after arriving;
//   rate-gate   the paper's rule, but never leave while a DOF of this half would coast
//               more than `gate` references during one tilt: max |e_dot_i| T_tilt / ref_i;
//   predictive  the rate gate proposes, the controller's own model disposes: when the
//               rate gate would leave, roll the model forward over T_tilt + `horizon` s
//               along "switch now" and "stay `stay` s, then the rate gate", and leave
//               only if switching now gives the lower summed error norm (at most one
//               evaluation every `period` s).
// All but `paper` stay while the other half's largest error is below `deadband`
// (no chatter at rest). The predictive policy's rollouts live in controller.cpp.
// The danger override (every policy but the paper's, off at danger = 0): leave the
// horizontal configuration whatever the rule, gate or prediction says when roll or pitch
// runs away, its error projected over one tilt, |e| + max(d|e|/dt, 0) T_tilt, beyond
// `danger` references. The vehicle is never held while its attitude runs away; a large
// error that does not grow (a far set point) is the rule's business.
#pragma once

#include <string>
#include <vector>

#include "tturt/types.hpp"

namespace tturt {

enum class SwitchingPolicy : std::int8_t { kPaper = 0, kHysteresis = 1, kDwell = 2, kRateGate = 3, kPredictive = 4 };

/// Every policy's options (each policy reads its own; the registry says which).
struct PolicyParams {
  SwitchingPolicy kind = SwitchingPolicy::kPaper;
  double deadband = 0.4;      ///< references: stay while the other half is below this
  double margin = 0.5;        ///< hysteresis: leave when other > (1 + margin) * this half
  double dwell_factor = 1.0;  ///< dwell: stay >= dwell_factor * T_tilt after arriving
  double gate = 0.1;          ///< rate gate (also inside the predictive rollouts), references
  double horizon = 3.0;       ///< predictive: s of rollout after one tilt (T_tilt + horizon)
  double period = 0.1;        ///< predictive: s between evaluations
  double stay = 0.5;          ///< predictive: s the "stay" branch holds before the rule
  double rollout_step = 0.01; ///< predictive: s, control period and RK4 step of the rollouts
  double spread_ticks = 1.0;  ///< predictive: control ticks one evaluation is spread over (whole)
  double danger = 0.0;        ///< every policy: the danger override's threshold, references (0: off)

  /// Throws std::invalid_argument naming the first bad option of the chosen policy.
  void Validate() const;
};

/// One documented option of a policy: its name, the field it sets, unit and meaning.
struct PolicyOption {
  enum Bound : std::int8_t { kNonNegative, kPositive, kWhole };  ///< kWhole: 1, 2, 3, ...
  const char* name;
  double PolicyParams::*field;
  Bound bound;
  const char* unit;
  const char* doc;
};

/// The registry entry of a policy: the name every tool uses, its meaning and options.
struct PolicyInfo {
  const char* name;
  SwitchingPolicy kind;
  const char* doc;
  std::vector<PolicyOption> options;
};

/// Every policy, in registry order; the config, the CLI and Python read these names.
const std::vector<PolicyInfo>& SwitchingPolicies();
const PolicyInfo& PolicyInfoOf(SwitchingPolicy kind);
/// The policy of `name`; throws std::invalid_argument listing the names.
SwitchingPolicy PolicyByName(const std::string& name);
/// Sets option `key` of params.kind to value; throws std::invalid_argument when the
/// option does not belong to that policy or the value is out of range.
void SetPolicyOption(PolicyParams& params, const std::string& key, double value);

/// What a rule sees at a control tick outside a tilt.
struct SwitchingContext {
  Configuration configuration;  ///< in force
  Vector6 dimless;              ///< |e_i| / ref_i
  Vector6 dimless_rate;         ///< |e_dot_i| / ref_i, 1/s
  Vector6 dimless_growth;       ///< d|e_i|/dt / ref_i = sign(e_i) e_dot_i / ref_i, 1/s (> 0: growing)
  double tilt_duration;         ///< s, the controller's T_tilt
  std::int64_t ticks_in_configuration;  ///< control ticks since the last tilt ended
  double control_period;        ///< s
};

/// Largest dimensionless error of the half that `configuration` controls.
double HalfError(const Vector6& dimless, Configuration configuration);
/// The other configuration.
constexpr Configuration Other(Configuration c) {
  return c == Configuration::kHorizontal ? Configuration::kVertical : Configuration::kHorizontal;
}
/// The paper's rule: horizontal if max(d_x, d_y, d_psi) >= max(d_z, d_phi, d_theta).
Configuration PaperRule(const Vector6& dimless);

/// True when the rule of params.kind leaves the configuration in force at this tick.
/// For kPredictive this is the rate gate's proposal (the rollouts decide).
bool RuleWantsSwitch(const PolicyParams& params, const SwitchingContext& context);

/// The danger override: true when params.danger > 0, the vertical half is idle and a
/// growing roll or pitch error, projected over one tilt, exceeds danger.
bool InDanger(const PolicyParams& params, const SwitchingContext& context);

}  // namespace tturt
