#include "tturt/policy.hpp"

#include <algorithm>
#include <cmath>

#include "validate.hpp"

namespace tturt {

namespace {

using Bound = PolicyOption::Bound;
const PolicyOption kDeadband{"deadband", &PolicyParams::deadband, Bound::kNonNegative, "references",
                             "stay while the other half's largest dimensionless error is below this"};
const PolicyOption kDanger{"danger", &PolicyParams::danger, Bound::kNonNegative, "references",
                           "leave horizontal, whatever else says, when a growing roll or pitch error projected "
                           "over one tilt exceeds this (0: off)"};
const PolicyOption kGate{"gate", &PolicyParams::gate, Bound::kPositive, "references",
                         "do not leave while a DOF of this half would coast more than this during one tilt"};

}  // namespace

const std::vector<PolicyInfo>& SwitchingPolicies() {
  static const std::vector<PolicyInfo> kPolicies = {
      {"paper", SwitchingPolicy::kPaper, "the paper's rule: the half with the larger dimensionless error", {}},
      {"hysteresis", SwitchingPolicy::kHysteresis,
       "leave when the other half's error exceeds (1 + margin) times this half's",
       {kDeadband, {"margin", &PolicyParams::margin, Bound::kNonNegative, "", "relative margin the other half must exceed"}, kDanger}},
      {"dwell", SwitchingPolicy::kDwell, "the paper's rule after a minimum stay in each configuration",
       {kDeadband, {"dwell_factor", &PolicyParams::dwell_factor, Bound::kNonNegative, "x T_tilt", "minimum stay after arriving"}, kDanger}},
      {"rate-gate", SwitchingPolicy::kRateGate,
       "the paper's rule, but never leave while a DOF of this half would coast more than `gate` during a tilt",
       {kDeadband, kGate, kDanger}},
      {"predictive", SwitchingPolicy::kPredictive,
       "when the rate gate would leave, roll the controller's model forward along 'switch now' and 'stay, then "
       "the rate gate', and leave only if switching now is better (with continuous tilt on tilts of 2.5 s and "
       "longer: the servo planner, which uses horizon, period and rollout_step, not deadband, gate, stay, "
       "spread_ticks or danger)",
       {kDeadband, kGate,
        {"horizon", &PolicyParams::horizon, Bound::kPositive, "s", "rollout length after one tilt (T_tilt + horizon)"},
        {"period", &PolicyParams::period, Bound::kPositive, "s", "time between evaluations"},
        {"stay", &PolicyParams::stay, Bound::kPositive, "s", "how long the 'stay' branch holds before the rate gate decides"},
        {"rollout_step", &PolicyParams::rollout_step, Bound::kPositive, "s", "control period and RK4 step inside the rollouts"},
        {"spread_ticks", &PolicyParams::spread_ticks, Bound::kWhole, "ticks",
         "control ticks one evaluation is spread over (1: all in one tick)"},
        kDanger}},
  };
  return kPolicies;
}

const PolicyInfo& PolicyInfoOf(SwitchingPolicy kind) {
  for (const PolicyInfo& info : SwitchingPolicies())
    if (info.kind == kind) return info;
  detail::Fail("switching_policy", "unknown policy");
}

SwitchingPolicy PolicyByName(const std::string& name) {
  std::string names;
  for (const PolicyInfo& info : SwitchingPolicies()) {
    if (name == info.name) return info.kind;
    names += (names.empty() ? "" : ", ") + std::string(info.name);
  }
  detail::Fail("switching_policy", "unknown policy '" + name + "'; choose one of " + names);
}

namespace {

void CheckOption(const PolicyInfo& info, const PolicyOption& option, double value) {
  const std::string field = std::string("policy_options.") + option.name;
  const std::string of = std::string(" for policy '") + info.name + "', got " + detail::Num(value);
  detail::RequireFinite(field, value);
  switch (option.bound) {
    case Bound::kNonNegative:
      if (!(value >= 0.0)) detail::Fail(field, "must be >= 0" + of);
      break;
    case Bound::kPositive:
      if (!(value > 0.0)) detail::Fail(field, "must be > 0" + of);
      break;
    case Bound::kWhole:
      if (!(value >= 1.0 && value <= 1e6) || value != std::floor(value))
        detail::Fail(field, "must be a whole number from 1 to 1e6" + of);
      break;
  }
}

}  // namespace

void SetPolicyOption(PolicyParams& params, const std::string& key, double value) {
  const PolicyInfo& info = PolicyInfoOf(params.kind);
  std::string names;
  for (const PolicyOption& option : info.options) {
    if (key == option.name) {
      CheckOption(info, option, value);
      params.*option.field = value;
      return;
    }
    names += (names.empty() ? "" : ", ") + std::string(option.name);
  }
  detail::Fail("policy_options." + key, std::string("is not an option of policy '") + info.name + "'" +
                                            (names.empty() ? " (it has none)" : "; its options: " + names));
}

void PolicyParams::Validate() const {
  const PolicyInfo& info = PolicyInfoOf(kind);
  for (const PolicyOption& option : info.options) CheckOption(info, option, this->*option.field);
  if (kind == SwitchingPolicy::kPredictive && period < rollout_step)
    detail::Fail("policy_options.period", "must be >= rollout_step (" + detail::Num(rollout_step) + " s), got " +
                                              detail::Num(period));
}

double HalfError(const Vector6& d, Configuration configuration) {
  return configuration == Configuration::kHorizontal ? std::max({d(kX), d(kY), d(kYaw)})
                                                     : std::max({d(kZ), d(kRoll), d(kPitch)});
}

Configuration PaperRule(const Vector6& d) {
  return HalfError(d, Configuration::kHorizontal) >= HalfError(d, Configuration::kVertical)
             ? Configuration::kHorizontal
             : Configuration::kVertical;
}

bool RuleWantsSwitch(const PolicyParams& p, const SwitchingContext& c) {
  const bool paper = PaperRule(c.dimless) != c.configuration;
  if (p.kind == SwitchingPolicy::kPaper) return paper;
  const double other = HalfError(c.dimless, Other(c.configuration));
  if (other < p.deadband) return false;
  switch (p.kind) {
    case SwitchingPolicy::kHysteresis:
      return other > (1.0 + p.margin) * HalfError(c.dimless, c.configuration);
    case SwitchingPolicy::kDwell: {
      const double stayed = static_cast<double>(c.ticks_in_configuration) * c.control_period;
      return paper && stayed >= p.dwell_factor * c.tilt_duration - 1e-9 * c.control_period;
    }
    case SwitchingPolicy::kRateGate:
    case SwitchingPolicy::kPredictive:
      // How far this half would coast, in references, over one tilt with thrust off.
      return paper && HalfError(c.dimless_rate, c.configuration) * c.tilt_duration <= p.gate;
    case SwitchingPolicy::kPaper:
      break;
  }
  return paper;
}

bool InDanger(const PolicyParams& p, const SwitchingContext& c) {
  if (!(p.danger > 0.0) || c.configuration != Configuration::kHorizontal) return false;
  // Attitude only: roll and pitch capsize, the other DOFs only drift. Only growing errors:
  // counting every DOF's error as it is cost 9-10 % of still water's random starts, which
  // begin up to 7.5 references off in yaw, and held pitch running away at 14-20 deg/s in a
  // current until 60 deg. Projected over one tilt, since a tilt is how long leaving takes.
  double runaway = 0.0;
  for (int i : {kRoll, kPitch})
    if (c.dimless_growth(i) > 0.0) runaway = std::max(runaway, c.dimless(i) + c.dimless_growth(i) * c.tilt_duration);
  return runaway > p.danger;
}

}  // namespace tturt
