#include "tturt/controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "tturt/thrusters.hpp"
#include "validate.hpp"

namespace tturt {

namespace {

// Whole ticks in a duration, rounding up (tolerance 1e-9 on the ratio).
std::int64_t CeilTicks(double duration, double period) {
  return std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(duration / period - 1e-9)));
}

}  // namespace

void ControllerParams::Validate(const VehicleParams& model) const {
  model.Validate();
  const char* const dof[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    const std::string suffix = std::string("[") + dof[i] + "]";
    detail::RequirePositive("gains.lambda" + suffix, gains.lambda(i));
    detail::RequirePositive("gains.kp" + suffix, gains.kp(i));
    detail::RequireFinite("gains.kd" + suffix, gains.kd(i));
    detail::RequireNonNegative("gains.p" + suffix, gains.p(i));
    detail::RequirePositive("gains.a" + suffix, gains.a(i));
    // Eq. 18, upper-left block of Q with D = 0: Kd - Lambda M must be positive.
    const double margin = gains.kd(i) - gains.lambda(i) * model.mass(i);
    if (!(margin > 0.0))
      detail::Fail("gains.kd" + suffix,
                   "breaks the stability condition Kd - Lambda*M > 0 (paper eq. 18): Kd = " +
                       detail::Num(gains.kd(i)) + ", Lambda*M = " + detail::Num(gains.lambda(i) * model.mass(i)));
  }
  detail::RequireNonNegative("tilt_duration", tilt_duration);
  if (tilt_duration > kMaxTiltDuration)
    detail::Fail("tilt_duration", "must be <= " + detail::Num(kMaxTiltDuration) + " s, got " +
                                      detail::Num(tilt_duration));
  detail::RequirePositive("control_period", control_period);
  if (control_period > 1.0)  // the daemon's loop runs at 1 to 2000 Hz: a longer period is a unit mistaken
    detail::Fail("control_period", "must be at most 1 s (the daemon's slowest loop, 1 Hz; seconds: 10 ms is "
                                   "0.01), got " + detail::Num(control_period));
  if (tilt_duration / control_period > 1e9)
    detail::Fail("control_period", "too short for the tilt duration (more than 1e9 ticks per tilt)");
  detail::RequirePositive("position_reference", position_reference);
  detail::RequirePositive("angle_reference", angle_reference);
  if (std::isnan(max_thrust) || !(max_thrust > 0.0))
    detail::Fail("max_thrust", "must be > 0 (inf for no limit), got " + detail::Num(max_thrust));
  detail::RequirePositive("max_tilt_error", max_tilt_error);
  if (max_tilt_error > 45.0 * kDegree)  // the same bound wherever the controller runs
    detail::Fail("max_tilt_error", "must be in (0, 45 deg] = (0, " + detail::Num(45.0 * kDegree) + "] rad, got " +
                                       detail::Num(max_tilt_error));
  if (tilt_allocation != TiltAllocation::kLeastSquares && !tilt_control)
    detail::Fail("tilt_allocation", "has no effect without tilt_control: the thrust is off while the servo moves");
  law_terms.Validate();
  RequireCarries(LawInfoOf(law), law_terms);
  policy.Validate();
  if (policy.kind == SwitchingPolicy::kPredictive && policy.rollout_step > control_period * 1e6)
    detail::Fail("policy_options.rollout_step", "must be <= 1e6 control periods");
  // The servo planner rolls its seven candidates out within one control tick.
  const std::int64_t plan_ticks = (SwitchingController::kTiltGridSteps + 1) * (RolloutTicksPerEvaluation(*this) / 2);
  if (SwitchingController::PlansServo(*this) && plan_ticks > SwitchingController::kMaxPlanTicks)
    detail::Fail("policy_options.horizon",
                 "continuous tilt's servo planner would roll out " + std::to_string(plan_ticks) +
                     " ticks in one control tick (7 x ceil((tilt_duration + horizon) / rollout_step)); at most " +
                     std::to_string(SwitchingController::kMaxPlanTicks));
}

std::int64_t RolloutTicksPerEvaluation(const ControllerParams& params) {
  const double ratio = (params.tilt_duration + params.policy.horizon) / params.policy.rollout_step;
  if (!std::isfinite(ratio) || ratio > 1e15) return std::numeric_limits<std::int64_t>::max() / 4;
  return 2 * std::max<std::int64_t>(1, CeilTicks(params.tilt_duration + params.policy.horizon,
                                                 params.policy.rollout_step));
}

double WrapAngle(double angle) {
  // Within (-pi, pi] remainder returns the angle itself (it is exact): skip its call, which
  // cost 2-3 % of a predictive run (three angles every rollout tick).
  if (angle > -kPi && angle <= kPi) return angle;
  double w = std::remainder(angle, 2.0 * kPi);  // [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

// A rollout tick of branch b at time t, in two halves around the plant's step: `step` is
// the controller's tick (StepSwitching or StepContinuous) on the branch's state; the cost
// is the summed 2-norm of the dimensionless error, infinite once the plant leaves the
// model's domain.
template <class ControlStep>
Vector4 RolloutControl(const Plant& plant, RolloutBranch& b, double t, ControlStep step) {
  PlantState& s = b.plant;
  const ControllerOutput out = step(s, plant.TiltAngle(s, t));
  plant.CommandTilt(s, out.alpha_command, t);
  b.cost += out.dimless.norm();
  return out.thrust;
}
void RolloutChecked(RolloutBranch& b) {
  if (!Plant::Healthy(b.plant)) b.cost = std::numeric_limits<double>::infinity();
}

// One rollout tick of branch b at rollout time step h.
template <class ControlStep>
void RolloutTick(const Plant& plant, RolloutBranch& b, double h, const Vector6& wrench, ControlStep step) {
  const double t = static_cast<double>(b.tick) * h;
  plant.Step(b.plant, RolloutControl(plant, b, t, step), t, h, wrench);
  RolloutChecked(b);
}

// Rollout ticks of N distinct branches in lockstep, each until its tick reaches `ticks` or
// it leaves the domain: the ticks of RolloutTick on each branch in turn, to the bit, their
// plant steps computed together (Plant::StepTogether). `step(b, s, alpha)` is the
// controller's tick of branch b, `before(b)` runs at each of its ticks' start. Returns the
// ticks done.
template <std::size_t N, class ControlStep, class Before>
std::int64_t RolloutTogether(const Plant& plant, const std::array<RolloutBranch*, N>& branches, std::int64_t ticks,
                             double h, const Vector6& wrench, ControlStep step, Before before) {
  static_assert(N <= static_cast<std::size_t>(Plant::kMaxTogether), "the branches step on one pack");
  std::int64_t done = 0;
  for (;;) {
    PlantState* states[N];
    RolloutBranch* live[N];
    Vector4 f[N];
    double t[N];
    int m = 0;
    for (RolloutBranch* branch : branches) {
      RolloutBranch& b = *branch;
      if (b.tick >= ticks || !std::isfinite(b.cost)) continue;
      before(b);
      t[m] = static_cast<double>(b.tick) * h;
      f[m] = RolloutControl(plant, b, t[m], [&](const PlantState& s, double alpha) { return step(b, s, alpha); });
      states[m] = &b.plant;
      live[m++] = &b;
    }
    if (m == 0) return done;
    plant.StepTogether(states, f, t, m, h, wrench);
    for (int i = 0; i < m; ++i) {
      RolloutChecked(*live[i]);
      ++live[i]->tick;
    }
    done += m;
  }
}

// The predictive policy's model of the closed loop: the same law (its state copied),
// allocator and output stage with the rate gate for a rule, ticking at rollout_step,
// against a Plant of the controller's nominal vehicle pushed by the disturbance observer's
// estimate at the evaluation's start (none without an observer).
struct SwitchingController::Rollout {
  SwitchingController controller;
  Plant plant;
  std::int64_t horizon_ticks;  // per branch
  std::int64_t stay_ticks;
  std::int64_t steps_per_tick;  // rollout ticks per control tick, both branches together
  std::int64_t path_every;      // rollout ticks between recorded path points

  static ControllerParams InnerParams(const ControllerParams& p) {
    ControllerParams inner = p;
    inner.policy.kind = SwitchingPolicy::kRateGate;
    inner.control_period = p.policy.rollout_step;
    return inner;
  }
  static PlantParams ModelPlant(const ControllerParams& p, const VehicleParams& model) {
    PlantParams plant;
    plant.vehicle = model;
    plant.thrusters.failed = p.failed_thrusters;
    plant.thrusters.max_thrust = p.max_thrust;
    plant.servo.tilt_duration = p.tilt_duration;
    return plant;
  }
  Rollout(const ControllerParams& p, const VehicleParams& model)
      : controller(InnerParams(p), model),
        plant(ModelPlant(p, model)),
        horizon_ticks(RolloutTicksPerEvaluation(p) / 2),
        stay_ticks(std::llround(p.policy.stay / p.policy.rollout_step)),
        steps_per_tick((2 * horizon_ticks + static_cast<std::int64_t>(p.policy.spread_ticks) - 1) /
                       static_cast<std::int64_t>(p.policy.spread_ticks)),
        path_every(std::max<std::int64_t>(1, (horizon_ticks + kMaxPathPoints - 1) / kMaxPathPoints)) {}

  // Branch b's controller tick at its rollout tick, against the set point eta_d.
  ControllerOutput Control(RolloutBranch& b, const PlantState& s, double alpha, const Vector6& eta_d) const {
    return controller.StepSwitching(b.control, b.law, nullptr, b.tick, s.eta, s.nu, eta_d, alpha);
  }
  // `record`: the pose at every path_every-th rollout tick, then the last one, into b.path.
  void Record(RolloutBranch& b, bool record) const {
    if (record && b.tick % path_every == 0) b.path.push_back(b.plant.eta.head<3>());
  }

  // Up to `budget` rollout ticks of branch b; returns the ticks done.
  std::int64_t Advance(RolloutBranch& b, std::int64_t budget, const Vector6& eta_d, const Vector6& wrench,
                       bool record = false) const {
    const double h = controller.params().control_period;
    std::int64_t done = 0;
    for (; done < budget && b.tick < horizon_ticks && std::isfinite(b.cost); ++done, ++b.tick) {
      Record(b, record);
      RolloutTick(plant, b, h, wrench, [&](const PlantState& s, double alpha) { return Control(b, s, alpha, eta_d); });
    }
    RecordEnd(b, record);
    return done;
  }

  // Both branches to their horizon, in lockstep (RolloutTogether): Advance on each in
  // turn with a budget that covers both. Returns the ticks done.
  std::int64_t AdvanceBoth(std::array<RolloutBranch, 2>& branch, const Vector6& eta_d, const Vector6& wrench,
                           bool record) const {
    const std::int64_t done = RolloutTogether(
        plant, std::array<RolloutBranch*, 2>{&branch[0], &branch[1]}, horizon_ticks,
        controller.params().control_period, wrench,
        [&](RolloutBranch& b, const PlantState& s, double alpha) { return Control(b, s, alpha, eta_d); },
        [&](RolloutBranch& b) { Record(b, record); });
    for (RolloutBranch& b : branch) RecordEnd(b, record);
    return done;
  }

  // The end pose, once: the loop recorded ticks 0, every, ... below horizon_ticks.
  void RecordEnd(RolloutBranch& b, bool record) const {
    const auto before_end = static_cast<std::size_t>((horizon_ticks + path_every - 1) / path_every);
    if (record && b.tick == horizon_ticks && std::isfinite(b.cost) && b.path.size() == before_end)
      b.path.push_back(b.plant.eta.head<3>());
  }
};

namespace {
// Continuous tilt's grid of target angles: 0, 15, ..., 90 deg, by index, so that a target
// never drifts by rounding (and the configurations are exactly 0 and pi/2, where the
// allocator is exact).
constexpr long kGridSteps = SwitchingController::kTiltGridSteps;
constexpr double kGridStep = (kPi / 2) / kGridSteps;
double GridAngle(long k) { return k == kGridSteps ? kPi / 2 : static_cast<double>(k) * kGridStep; }
// Clamped: a target or a measured angle off the grid's range (a caller's state, a servo
// past its stop) reads no matrix beyond it.
long GridIndex(double alpha) { return std::clamp(std::lround(alpha / kGridStep), 0L, kGridSteps); }
long StepTowards(long here, long best) { return best == here ? here : here + (best > here ? 1 : -1); }
}  // namespace

// Continuous tilt's servo planner (the predictive policy with continuous tilt). Each
// candidate sends the servo, at rest, to one grid angle, after which the greedy rule takes
// over; the candidate of the angle it rests at is the greedy rule itself. The model is the
// predictive policy's: the controller's nominal plant pushed by the observer's estimate.
// A candidate goes straight to its angle; the controller moves one grid step towards the
// best and plans again when it arrives (a step takes T_tilt / 6 >= 0.42 s, the period 0.2 s).
struct SwitchingController::ServoPlanner {
  SwitchingController controller;  // continuous tilt's greedy rule, ticking at rollout_step
  Plant plant;
  std::int64_t horizon_ticks;

  static ControllerParams InnerParams(const ControllerParams& p) {
    ControllerParams inner = p;
    inner.policy.kind = SwitchingPolicy::kPaper;  // greedy: no planner inside the planner
    inner.control_period = p.policy.rollout_step;
    return inner;
  }
  ServoPlanner(const ControllerParams& p, const VehicleParams& model)
      : controller(InnerParams(p), model),
        plant(Rollout::ModelPlant(p, model)),
        horizon_ticks(RolloutTicksPerEvaluation(p) / 2) {}

  // The summed 2-norm of the dimensionless error along each candidate, the one that sends
  // the servo from alpha (at rest) to grid angle k in cost[k]; infinite if it leaves the
  // model's domain. The candidates roll out together (RolloutTogether). `ticks` counts the
  // rollout ticks run.
  void Costs(double alpha, const LawState& law, const Vector6& eta, const Vector6& nu, const Vector6& eta_d,
             const Vector6& wrench, double* cost, std::int64_t& ticks) const {
    constexpr std::size_t kCandidates = kGridSteps + 1;
    std::array<RolloutBranch, kCandidates> candidate;
    std::array<RolloutBranch*, kCandidates> all;
    for (std::size_t k = 0; k < kCandidates; ++k) {
      RolloutBranch& b = candidate[k];
      b.plant.eta = eta;
      b.plant.nu = nu;
      b.plant.servo.alpha_start = b.plant.servo.alpha_end = alpha;
      b.control.alpha_target = GridAngle(static_cast<long>(k));
      b.law = law;
      all[k] = &b;
    }
    ticks += RolloutTogether(
        plant, all, horizon_ticks, controller.params().control_period, wrench,
        [&](RolloutBranch& b, const PlantState& s, double a) {
          return controller.StepContinuous(b.control, b.law, nullptr, b.tick, s.eta, s.nu, eta_d, a);
        },
        [](RolloutBranch&) {});
    for (std::size_t k = 0; k < kCandidates; ++k) cost[k] = candidate[k].cost;
  }
};

SwitchingController::SwitchingController(const ControllerParams& params, const VehicleParams& model)
    : params_((params.Validate(model), params)),
      model_(model),
      law_(params_.Law()),
      tilt_ticks_(CeilTicks(params.tilt_duration, params.control_period)),
      allocator_(model.width, model.length, params.failed_thrusters) {
  reference_ << params_.position_reference, params_.position_reference, params_.position_reference,
      params_.angle_reference, params_.angle_reference, params_.angle_reference;
  kp_per_reference_ = params_.gains.kp.cwiseProduct(reference_);
  for (long k = 0; k <= kGridSteps; ++k) {
    grid_b_[static_cast<std::size_t>(k)] = ThrustMatrix(GridAngle(k), model_.width, model_.length);
    grid_pinv_[static_cast<std::size_t>(k)] = allocator_.PseudoInverse(GridAngle(k));
  }
  if (params_.policy.kind == SwitchingPolicy::kPredictive) {
    period_ticks_ = std::max<std::int64_t>(1, std::llround(params_.policy.period / params_.control_period));
    // The servo planner on slow servos only (kPlannedFromTilt): 30 level and 30 pitched
    // real-water training cases (seed 1000) converged, planner against greedy, in 30/27
    // against 30/29 at 1.5 s, 25/23 against 29/26 at 2 s, 19/23 against 16/20 at 2.5 s.
    if (!params_.continuous_tilt)
      rollout_ = std::make_shared<const Rollout>(params_, model_);
    else if (PlansServo(params_))
      planner_ = std::make_shared<const ServoPlanner>(params_, model_);
  }
}

Vector6 SwitchingController::Error(const Vector6& eta, const Vector6& eta_d) {
  Vector6 e = eta_d - eta;
  for (int i = 3; i < 6; ++i) e(i) = WrapAngle(e(i));
  return e;
}

Vector6 SwitchingController::Dimensionless(const Vector6& error) const {
  return error.cwiseAbs().cwiseQuotient(reference_);
}

Vector6 SwitchingController::ControlForce(Configuration configuration, const Vector6& e,
                                          const Vector6& e_dot) const {
  return tturt::ControlForce(law_, ConfigurationDofs(configuration), e, e_dot);
}

Vector4 SwitchingController::Allocate(Configuration configuration, const Vector6& eta,
                                      const Vector6& tau_eta) const {
  return allocator_.Allocate(ConfigurationAngle(configuration), eta, tau_eta);
}

void SwitchingController::StartEvaluation(PredictionState& p, const SwitchingState& state, const LawState& law,
                                          std::int64_t tick, const Vector6& eta, const Vector6& nu) const {
  const Rollout& r = *rollout_;
  // Both branches start from the measured state, servo at rest in the configuration.
  const double alpha = ConfigurationAngle(state.configuration);
  for (RolloutBranch& b : p.branch) {
    std::vector<Vector3> path = std::move(b.path);  // its capacity kept: one allocation per run
    path.clear();
    b = RolloutBranch{};
    if (p.record_paths) b.path = std::move(path);
    b.plant.eta = eta;
    b.plant.nu = nu;
    b.plant.servo.alpha_start = b.plant.servo.alpha_end = alpha;
    b.control.configuration = state.configuration;
    b.law = law;
  }
  p.wrench = params_.law_terms.observer() ? law.disturbance : Vector6::Zero();
  SwitchingState& now = p.branch[0].control;  // switch now: the tilt starts at rollout tick 0
  now.configuration = Other(state.configuration);
  now.tilting = r.controller.tilt_ticks() > 0;
  now.tilt_end_tick = r.controller.tilt_ticks();
  now.switches = 1;
  p.branch[1].control.hold_until_tick = r.stay_ticks;  // stay, then the rate gate
  p.running = true;
  p.start_tick = tick;
}

SwitchingController::RolloutPaths SwitchingController::Rollouts(const ControllerState& before, std::int64_t tick,
                                                                const Vector6& eta, const Vector6& nu,
                                                                const Vector6& eta_d) const {
  if (!rollout_)
    throw std::invalid_argument(params_.continuous_tilt
                                    ? "rollouts: continuous tilt's servo planner has no two-branch rollouts"
                                    : "rollouts: the switching policy is not predictive");
  LawState law = before.law;
  ControllerOutput scratch;
  BeginTick(scratch, law, eta, nu, eta_d);  // the tick's observer update, as Step makes it first
  PredictionState p;
  StartEvaluation(p, before, law, tick, eta, nu);
  RolloutPaths out;
  for (int k = 0; k < 2; ++k) {
    RolloutBranch& b = p.branch[static_cast<std::size_t>(k)];
    auto& path = k == 0 ? out.switch_now : out.stay;
    path.resize(rollout_->horizon_ticks + 1, 6);
    Eigen::Index rows = 0;
    path.row(rows++) = b.plant.eta.transpose();
    while (rollout_->Advance(b, 1, eta_d, p.wrench) == 1 && std::isfinite(b.cost)) path.row(rows++) = b.plant.eta.transpose();
    path.conservativeResize(rows, 6);
    (k == 0 ? out.switch_now_cost : out.stay_cost) = b.cost;
  }
  return out;
}

std::int64_t SwitchingController::PathEvery() const { return rollout_ ? rollout_->path_every : 0; }

bool SwitchingController::Predict(PredictionState& p, const SwitchingState& state, const LawState& law, bool due,
                                  std::int64_t tick, const Vector6& eta, const Vector6& nu,
                                  const Vector6& eta_d) const {
  const Rollout& r = *rollout_;
  if (!p.running) {
    if (!due || tick < p.next_tick) return false;
    StartEvaluation(p, state, law, tick, eta, nu);
  }
  if (r.steps_per_tick >= 2 * r.horizon_ticks) {  // the whole evaluation in this tick
    p.rollout_ticks += r.AdvanceBoth(p.branch, eta_d, p.wrench, p.record_paths);
  } else {
    std::int64_t budget = r.steps_per_tick;
    for (RolloutBranch& b : p.branch) budget -= r.Advance(b, budget, eta_d, p.wrench, p.record_paths);
    p.rollout_ticks += r.steps_per_tick - budget;
  }
  const auto finished = [&](const RolloutBranch& b) { return b.tick >= r.horizon_ticks || !std::isfinite(b.cost); };
  if (!finished(p.branch[0]) || !finished(p.branch[1])) return false;
  p.running = false;
  p.next_tick = p.start_tick + period_ticks_;
  ++p.evaluations;
  return p.branch[0].cost < p.branch[1].cost;
}

Vector6 SwitchingController::BeginTick(ControllerOutput& out, LawState& law, const Vector6& eta, const Vector6& nu,
                                       const Vector6& eta_d, Matrix6* jacobian) const {
  out.error = Error(eta, eta_d);
  out.dimless = Dimensionless(out.error);
  UpdateObserver(law_, model_, law, eta, nu, params_.control_period);
  return jacobian != nullptr ? -EtaDot(eta, nu, *jacobian) : -EtaDot(eta, nu);
}

Vector6 SwitchingController::LawForce(LawState& law, const DofMask& active, const DofMask& integrating,
                                      const Vector6& e, const Vector6& e_dot, const Vector6& eta) const {
  return tturt::ControlForce(law_, active, e, e_dot) +
         TermsForce(law_, model_, law, active, integrating, e, eta, params_.control_period);
}

ControllerOutput SwitchingController::StepSwitching(SwitchingState& state, LawState& law,
                                                    PredictionState* prediction, std::int64_t tick,
                                                    const Vector6& eta, const Vector6& nu, const Vector6& eta_d,
                                                    double alpha) const {
  ControllerOutput out;
  Matrix6 jacobian;
  const Vector6 e_dot = BeginTick(out, law, eta, nu, eta_d, &jacobian);
  bool switched = false;
  if (state.tilting && tick >= state.tilt_end_tick) {
    state.tilting = false;
    state.arrival_tick = tick;
  }
  if (!state.tilting && tick >= state.hold_until_tick) {
    const SwitchingContext context{state.configuration,
                                   out.dimless,
                                   e_dot.cwiseAbs().cwiseQuotient(reference_),
                                   out.error.cwiseSign().cwiseProduct(e_dot).cwiseQuotient(reference_),
                                   params_.tilt_duration,
                                   tick - state.arrival_tick,
                                   params_.control_period};
    bool leave = RuleWantsSwitch(params_.policy, context);
    if (params_.policy.kind == SwitchingPolicy::kPredictive)
      leave = prediction != nullptr && Predict(*prediction, state, law, leave, tick, eta, nu, eta_d);
    if (!leave && InDanger(params_.policy, context)) {  // whatever the gate or the prediction says
      leave = true;
      if (prediction != nullptr) prediction->running = false;
    }
    if (leave) {
      switched = true;
      state.configuration = Other(state.configuration);
      ++state.switches;
      state.tilting = tilt_ticks_ > 0;  // an instant tilt controls in this very tick
      state.tilt_end_tick = tick + tilt_ticks_;
      if (!state.tilting) state.arrival_tick = tick;
    }
  }
  out.configuration = state.configuration;
  out.tilting = state.tilting;
  out.alpha_command = ConfigurationAngle(state.configuration);
  Vector4 f = Vector4::Zero();
  if (!state.tilting) {
    const DofMask active = ConfigurationDofs(state.configuration);
    out.tau_eta = LawForce(law, active, active, out.error, e_dot, eta);
    f = allocator_.AllocateWithJacobian(out.alpha_command, jacobian, out.tau_eta);
  } else if (params_.tilt_control) {
    // The integral is frozen through the tilt (its half may change under way).
    out.tau_eta = LawForce(law, AllDofs(), DofMask::Zero(), out.error, e_dot, eta);
    f = AllocateMoving(alpha, eta, out.tau_eta);
  }
  // Output stage. The tilt gate: thrust only where the thrusters really point. An instant
  // tilt (T_tilt = 0) is a servo that is there at once: the angle measured before this
  // tick's switch is not held against it.
  const bool instant_switch = switched && !state.tilting;
  out.tilt_mismatch = !state.tilting && !instant_switch &&
                      !(std::abs(alpha - out.alpha_command) <= params_.max_tilt_error);
  out.thrust = out.tilt_mismatch ? Vector4::Zero() : SaturateThrust(f, params_.max_thrust);
  law.thrust = out.thrust;
  law.alpha = alpha;
  return out;
}

Vector6 SwitchingController::ResidualUrgency(const Vector6& dimless) {
  // A DOF weighs more the further it is off (1 + 2 (e - 0.3) past 0.3 references), so
  // that a DOF the servo's angle starves is served before it leaves the band. Measured on
  // 300 real-water cases each of seeds 1000 and 2000: pitched set points at 0.6 s tilts,
  // whose failures were yaw swinging past 10 deg while the servo held roll and pitch,
  // converge in 300 and 295 instead of 287 and 288; the other cells moved by -1 to +5
  // runs. Still water at 4 s tilts, seeds 1000-4000: 292 of 300 against 280.
  constexpr double kUrgentFrom = 0.3, kUrgency = 2.0;
  return Vector6::Ones() + kUrgency * (dimless.array() - kUrgentFrom).max(0.0).matrix();
}

double SwitchingController::TiltResidual(long grid_index, const Vector6& w, const Vector6& urgency) const {
  // Roll and pitch count five times: wherever the servo leaves them idle the hull's
  // attitude is passive (neutral in still water) and capsizes first (measured: 1x loses
  // roll in 16 % of real-water runs at 0.6 s tilts, 5x in none).
  constexpr double kAttitudeWeight = 5.0;
  const auto k = static_cast<std::size_t>(grid_index);
  const Vector6 miss = w - grid_b_[k] * (grid_pinv_[k] * w);
  // Per reference: the force or moment that one reference of error asks of the law.
  Vector6 weighted = miss.cwiseQuotient(kp_per_reference_);
  weighted(kRoll) *= kAttitudeWeight;
  weighted(kPitch) *= kAttitudeWeight;
  return weighted.cwiseProduct(urgency).norm();
}

long SwitchingController::GreedyServoStep(long here, const Vector6& w, const Vector6& dimless) const {
  constexpr double kBetter = 0.8;  // move only for a 20 % smaller residual
  const Vector6 urgency = ResidualUrgency(dimless);
  const double at_here = TiltResidual(here, w, urgency);
  long best_k = here;
  double best = at_here;
  for (long k = 0; k <= kGridSteps; ++k) {
    if (k == here) continue;  // at_here
    const double r = TiltResidual(k, w, urgency);
    if (r < best) best = r, best_k = k;
  }
  return best < kBetter * at_here ? StepTowards(here, best_k) : here;
}

std::optional<long> SwitchingController::PlannedServoStep(PredictionState& p, long here, double alpha,
                                                          const LawState& law,
                                           const Vector6& eta, const Vector6& nu, const Vector6& eta_d) const {
  // Move only for a 5 % lower cost. Measured on 30 still-water cases at 4 s tilts (seed
  // 1000), when the planner ran only outside the band: the greedy rule alone converged in
  // 6, the planner in 24.
  constexpr double kBetter = 0.95;
  const Vector6 wrench = params_.law_terms.observer() ? law.disturbance : Vector6::Zero();
  std::int64_t ticks = 0;
  double at_here = std::numeric_limits<double>::infinity(), best = at_here;
  long best_k = here;
  double cost[kGridSteps + 1];
  planner_->Costs(alpha, law, eta, nu, eta_d, wrench, cost, ticks);
  for (long k = 0; k <= kGridSteps; ++k) {
    if (k == here) at_here = cost[k];
    if (cost[k] < best) best = cost[k], best_k = k;
  }
  p.rollout_ticks += ticks;
  ++p.evaluations;
  if (best_k != here && best < kBetter * at_here) return StepTowards(here, best_k);
  return std::nullopt;
}

ControllerOutput SwitchingController::StepContinuous(SwitchingState& state, LawState& law,
                                                     PredictionState* prediction, std::int64_t tick,
                                                     const Vector6& eta, const Vector6& nu, const Vector6& eta_d,
                                                     double alpha) const {
  constexpr double kArrived = 0.5 * kDegree;
  ControllerOutput out;
  Matrix6 jacobian;
  const Vector6 e_dot = BeginTick(out, law, eta, nu, eta_d, &jacobian);
  const bool resting = std::abs(alpha - state.alpha_target) <= kArrived;
  // The integral runs on all six DOFs while the servo rests, and is frozen while it moves.
  // B(alpha) reaches only four: the others' integrals (clamped) enter the wrench whose best
  // angle the servo seeks. Measured: integrating only the DOFs where diag(B B^+) >= 1/2
  // left 1.6-1.8 cm and 0.5-0.9 deg of offset at 0.6 s tilts in real water, all six 0.6 cm
  // and 0.3 deg.
  // Near the set point it runs while the servo moves too, on servos faster than the
  // planner's (the planner's rollouts then integrate as the controller does): there
  // the servo sweeps 77-100 % of the time in a current (the common pattern cannot push x
  // without z, point 7 of docs/real-water.md), and a frozen integral left 1.2-1.5 cm of
  // offset at 1.5 s tilts. Measured on 50 real-water cases (seed 1000): below 0.3
  // references 0.6-0.8 cm, no convergence lost; only the DOFs the angle reaches, 1.1 cm;
  // at any error, the long tilts lost. On the planner's slow servos it cost still water at
  // 4 s tilts (24 to 21 of 30 cases, seed 1000).
  constexpr double kIntegrateMovingBelow = 0.3;  // references
  const bool near = !SlowServo(params_) && out.dimless.maxCoeff() < kIntegrateMovingBelow;
  const DofMask integrating = resting || near ? AllDofs() : DofMask::Zero();
  // The planner plans every period while the servo rests, near the set point too: planning
  // only outside the band (latched above 1 reference until below 0.5) left the servo's
  // limit cycles about the set point to the greedy rule (still water at 4 s tilts: 24 of 30
  // training cases, seed 1000, and 36 of 50, seed 2000; planning always, 28 and 46). It
  // rolls out from the law state of this tick before its force (as the switching policy's
  // rollouts do): their tick 0 takes this tick's error.
  std::optional<LawState> plan_from;
  if (planner_ && prediction != nullptr && resting && tick >= prediction->next_tick) plan_from = law;
  out.tau_eta = LawForce(law, AllDofs(), integrating, out.error, e_dot, eta);
  const Vector6 wrench = jacobian.transpose() * out.tau_eta;  // the body wrench asked for
  if (resting) {
    const long here = GridIndex(state.alpha_target);
    std::optional<long> planned;
    if (plan_from) {
      prediction->next_tick = tick + period_ticks_;
      planned = PlannedServoStep(*prediction, here, alpha, *plan_from, eta, nu, eta_d);
    }
    // The greedy rule: one grid step towards the angle whose B(alpha) best makes the
    // wrench; the choice is made again from where the servo arrives.
    const long to = planned ? *planned : GreedyServoStep(here, wrench, out.dimless);
    if (to != here) {
      state.alpha_target = GridAngle(to);
      ++state.switches;
    }
  }
  // Reported as the nearer configuration (45 deg and up: vertical).
  state.configuration = GridIndex(state.alpha_target) * 2 >= kGridSteps ? Configuration::kVertical
                                                                          : Configuration::kHorizontal;
  state.tilting = std::abs(alpha - state.alpha_target) > kArrived;
  out.configuration = state.configuration;
  out.tilting = state.tilting;
  out.alpha_command = state.alpha_target;
  // Thrusters that may not thrust while they rotate are off for each (short) move.
  out.thrust = state.tilting && !params_.tilt_control ? Vector4::Zero()
                                                       : SaturateThrust(ContinuousAllocation(state.tilting, alpha, eta,
                                                                                             out.tau_eta, wrench),
                                                                        params_.max_thrust);
  law.thrust = out.thrust;
  law.alpha = alpha;
  return out;
}

Vector4 SwitchingController::ContinuousAllocation(bool moving, double alpha, const Vector6& eta,
                                                  const Vector6& tau_eta, const Vector6& wrench) const {
  if (moving && params_.tilt_allocation == TiltAllocation::kUnharmful)
    return allocator_.AllocateUnharmful(alpha, eta, tau_eta);
  // Least squares, B(alpha)^+ w, as Allocator::Allocate makes it; on the grid its B^+
  // formed once (the allocator's, to the bit).
  const long k = GridIndex(alpha);
  if (alpha == GridAngle(k)) return grid_pinv_[static_cast<std::size_t>(k)] * wrench;
  return allocator_.PseudoInverse(alpha) * wrench;
}

Vector4 SwitchingController::AllocateMoving(double alpha, const Vector6& eta, const Vector6& tau_eta) const {
  return params_.tilt_allocation == TiltAllocation::kUnharmful ? allocator_.AllocateUnharmful(alpha, eta, tau_eta)
                                                               : allocator_.Allocate(alpha, eta, tau_eta);
}

ControllerOutput SwitchingController::StepPitchRecovery(ControllerState& state, std::int64_t tick, const Vector6& eta,
                                                        const Vector6& nu, double alpha) const {
  state.prediction.running = false;  // rolled forward from a state the upset has made moot
  state.law.started = false;         // the observer resumes from its estimate afterwards
  state.law.thrust.setZero();
  if (state.tilting && tick >= state.tilt_end_tick) {
    state.tilting = false;
    state.arrival_tick = tick;
  }
  bool switched = false;
  if (!state.tilting && state.configuration != Configuration::kVertical) {  // pitch is a vertical DOF
    switched = true;
    state.configuration = Configuration::kVertical;
    ++state.switches;
    state.tilting = tilt_ticks_ > 0;
    state.tilt_end_tick = tick + tilt_ticks_;
    if (!state.tilting) state.arrival_tick = tick;
  }
  ControllerOutput out;
  out.error = Error(eta, Vector6::Zero());
  out.error.head<3>().setZero();  // only the attitude matters here
  out.dimless = Dimensionless(out.error);
  out.configuration = state.configuration;
  out.tilting = state.tilting;
  out.alpha_command = ConfigurationAngle(state.configuration);
  state.alpha_target = out.alpha_command;  // continuous tilt resumes from the vertical
  if (state.tilting) return out;
  const double theta = eta(kPitch), phi = eta(kRoll);
  const double theta_dot = nu(4) * std::cos(phi) - nu(5) * std::sin(phi);  // well defined at any pitch
  Vector6 tau_body = Vector6::Zero();
  tau_body(4) = -(params_.gains.kp(kPitch) * theta + params_.gains.kd(kPitch) * theta_dot);
  const Vector4 f = allocator_.PseudoInverse(out.alpha_command) * tau_body;
  out.tau_eta(kPitch) = tau_body(4);
  out.tilt_mismatch = !switched && !(std::abs(alpha - out.alpha_command) <= params_.max_tilt_error);
  out.thrust = out.tilt_mismatch ? Vector4::Zero() : SaturateThrust(f, params_.max_thrust);
  return out;
}

ControllerOutput SwitchingController::Step(ControllerState& state, std::int64_t tick, const Vector6& eta,
                                           const Vector6& nu, const Vector6& eta_d, double alpha) const {
  if (params_.continuous_tilt) return StepContinuous(state, state.law, &state.prediction, tick, eta, nu, eta_d, alpha);
  return StepSwitching(state, state.law, &state.prediction, tick, eta, nu, eta_d, alpha);
}

}  // namespace tturt
