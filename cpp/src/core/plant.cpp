#include "tturt/plant.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "isa.hpp"
#include "packs.hpp"
#include "plant_step.hpp"

namespace tturt {

namespace {

// The integrators' flat state: eta then nu.
inline void LoadState(const PlantState& s, double* x) {
  for (int i = 0; i < 6; ++i) {
    x[i] = s.eta(i);
    x[6 + i] = s.nu(i);
  }
}
inline void StoreState(const double* x, PlantState& s) {
  for (int i = 0; i < 6; ++i) {
    s.eta(i) = x[i];
    s.nu(i) = x[6 + i];
  }
}

// `steps` RK4 steps under the wrench tau0, taum, tau1 (one step unless all three are
// the same); with `restricted`, x, y held and u = v = 0 around each step (the paper's
// simplification in the vertical mode).
template <bool kCg, bool kCurrent>
void Rk4Steps(const VehicleParams& v, const Vector3& current_ned, const Vector6& tau0, const Vector6& taum,
              const Vector6& tau1, double h, std::int64_t steps, bool restricted, PlantState& s) {
  double x[12];
  LoadState(s, x);
  double weight_cg[3];
  const detail::RateTerms<double> k = detail::RateTermsOf(v, current_ned, weight_cg);
  const double* t0 = tau0.data();
  const double* tm = taum.data();
  const double* t1 = tau1.data();
  // Two loops, not one with a branch inside: the restriction's held x, y would stay
  // live across the step (10 % slower in the common, unrestricted case).
  if (!restricted) {
    for (std::int64_t j = 0; j < steps; ++j) detail::Rk4Step<kCg, kCurrent>(k, t0, tm, t1, h, x);
  } else {
    for (std::int64_t j = 0; j < steps; ++j) {
      const double x_held = x[kX], y_held = x[kY];
      x[6] = x[7] = 0.0;
      detail::Rk4Step<kCg, kCurrent>(k, t0, tm, t1, h, x);
      x[kX] = x_held;
      x[kY] = y_held;
      x[6] = x[7] = 0.0;
    }
  }
  StoreState(x, s);
}

// No entry is -0.0: then B f + wrench = wrench exactly for f = 0, whatever B (a sum of
// signed zeros plus w is w for w != 0, and +0 for w = +0).
bool NoNegativeZero(const Vector6& wrench) {
  for (int i = 0; i < 6; ++i)
    if (wrench(i) == 0.0 && std::signbit(wrench(i))) return false;
  return true;
}

// StepTogether's packs: the plant's terms in every lane, each state's x and stage wrenches.
template <int W>
struct TogetherPacks {
  using V = typename PackOf<W>::V;
  detail::RateTerms<V> terms;
  V x[12];
  V tau[3][6];
};

// One kernel per pack width, model and instruction set, as batch.cpp's.
#define TTURT_TOGETHER_STEP(NAME, ATTRIBUTE)                                           \
  template <int W, bool kCg, bool kCurrent>                                          \
  ATTRIBUTE void NAME(TogetherPacks<W>& p, double h) {                               \
    detail::Rk4Step<kCg, kCurrent>(p.terms, p.tau[0], p.tau[1], p.tau[2], h, p.x);   \
  }
#ifdef TTURT_PACKS_X86
TTURT_TOGETHER_STEP(TogetherAvx512, TTURT_TARGET_AVX512)
TTURT_TOGETHER_STEP(TogetherAvx2, TTURT_TARGET_AVX2)
#endif
TTURT_TOGETHER_STEP(TogetherBase, )

template <int W, bool kCg, bool kCurrent>
void TogetherKernel(TogetherPacks<W>& p, double h) {
#ifdef TTURT_PACKS_X86
  switch (detail::DetectIsa()) {
    case detail::Isa::kAvx512: return TogetherAvx512<W, kCg, kCurrent>(p, h);
    case detail::Isa::kAvx2: return TogetherAvx2<W, kCg, kCurrent>(p, h);
    case detail::Isa::kBase: break;
  }
#endif
  TogetherBase<W, kCg, kCurrent>(p, h);
}

}  // namespace

CurrentProcess::CurrentProcess(const Disturbance& d)
    : variation_(d.variation),
      vertical_(d.current_ned(2)),
      mean_speed_(std::hypot(d.current_ned(0), d.current_ned(1))),
      mean_heading_(std::atan2(d.current_ned(1), d.current_ned(0))),
      speed_(mean_speed_),
      heading_(mean_heading_),
      varying_(d.variation.enabled()),
      current_(d.current_ned),
      rng_(d.variation.seed) {}

const Vector3& CurrentProcess::Next(double dt) {
  if (!varying_) return current_;
  if (started_) {
    // Exact Ornstein-Uhlenbeck step: x' = m + (x - m) e^(-dt/tau) + std sqrt(1 - e^(-2 dt/tau)) xi.
    const auto step = [&](double x, double mean, double std, double tau) {
      const double a = std::exp(-dt / tau);
      return mean + (x - mean) * a + std * std::sqrt(1.0 - a * a) * normal_(rng_);
    };
    speed_ = std::max(0.0, step(speed_, mean_speed_, variation_.speed_std, variation_.speed_time_constant));
    heading_ = step(heading_, mean_heading_, variation_.direction_std, variation_.direction_time_constant);
  }
  started_ = true;
  current_ << speed_ * std::cos(heading_), speed_ * std::sin(heading_), vertical_;
  return current_;
}

void PlantParams::Validate() const {
  vehicle.Validate();
  thrusters.Validate();
  servo.Validate();
  disturbance.Validate();
}

Plant::Plant(const PlantParams& params)
    : params_(params),
      servo_((params.Validate(), params.servo)),
      lag_(params.thrusters.time_constant > 0.0),
      cg_(detail::HasCgOffset(params.vehicle)),
      current_(detail::HasCurrent(params.disturbance.current_ned) || params.disturbance.variation.enabled()),
      zero_thrust_is_wrench_(NoNegativeZero(params.disturbance.body_wrench)),
      b_horizontal_(ThrustMatrix(ConfigurationAngle(Configuration::kHorizontal), params.vehicle.width,
                                 params.vehicle.length)),
      b_vertical_(ThrustMatrix(ConfigurationAngle(Configuration::kVertical), params.vehicle.width,
                               params.vehicle.length)) {
  // The packs' instruction set, chosen now: a bad TTURT_MAX_ISA is refused when a plant (or
  // a controller's rollout model) is made, not at its first step.
  detail::DetectIsa();
}

void Plant::CommandTilt(PlantState& state, double alpha, double t) const {
  servo_.Command(state.servo, alpha, t);
}

const Matrix64& Plant::RestingThrustMatrix(double alpha, Matrix64& scratch) const {
  if (alpha == ConfigurationAngle(Configuration::kHorizontal)) return b_horizontal_;
  if (alpha == ConfigurationAngle(Configuration::kVertical)) return b_vertical_;
  scratch = ThrustMatrix(alpha, params_.vehicle.width, params_.vehicle.length);
  return scratch;
}

void Plant::Step(PlantState& s, const Vector4& f_cmd, double t, double h) const {
  Run(s, f_cmd, 1, h, [t](std::int64_t) { return t; }, params_.disturbance.body_wrench, zero_thrust_is_wrench_,
      params_.disturbance.current_ned);
}

void Plant::Step(PlantState& s, const Vector4& f_cmd, double t, double h, const Vector6& body_wrench) const {
  Run(s, f_cmd, 1, h, [t](std::int64_t) { return t; }, body_wrench, NoNegativeZero(body_wrench),
      params_.disturbance.current_ned);
}

void Plant::StepInCurrent(PlantState& s, const Vector4& f_cmd, double t, double h, const Vector3& current) const {
  Run(s, f_cmd, 1, h, [t](std::int64_t) { return t; }, params_.disturbance.body_wrench, zero_thrust_is_wrench_,
      current);
}

void Plant::AdvanceInCurrent(PlantState& s, const Vector4& f_cmd, std::int64_t first_step, std::int64_t steps,
                             double h, const Vector3& current) const {
  Run(s, f_cmd, steps, h, [first_step, h](std::int64_t j) { return static_cast<double>(first_step + j) * h; },
      params_.disturbance.body_wrench, zero_thrust_is_wrench_, current);
}

void Plant::Advance(PlantState& s, const Vector4& f_cmd, std::int64_t first_step, std::int64_t steps,
                    double h) const {
  Run(s, f_cmd, steps, h, [first_step, h](std::int64_t j) { return static_cast<double>(first_step + j) * h; },
      params_.disturbance.body_wrench, zero_thrust_is_wrench_, params_.disturbance.current_ned);
}

void Plant::StepTogether(PlantState* const* states, const Vector4* f_cmd, const double* t, int n, double h,
                         const Vector6& body_wrench) const {
  if (n < 1 || n > kMaxTogether)
    throw std::invalid_argument("StepTogether: 1 to " + std::to_string(kMaxTogether) + " states, got " +
                                std::to_string(n));
  // A lagged plant's thrust is a state of its own, and the restriction holds x and y
  // around the step: neither is what the rollouts and the planner step (no pack for them).
  const auto one_by_one = [&] {
    for (int l = 0; l < n; ++l) Step(*states[l], f_cmd[l], t[l], h, body_wrench);
  };
  if (n == 1 || lag_) return one_by_one();
  Command command[kMaxTogether];
  const bool zero_thrust_is_wrench = NoNegativeZero(body_wrench);
  for (int l = 0; l < n; ++l) {
    command[l] = Prepare(*states[l], f_cmd[l], zero_thrust_is_wrench);
    if (command[l].restricted) return one_by_one();
  }
  detail::DispatchModel(cg_, current_, [&](auto cg, auto cur) {
    constexpr bool kCg = decltype(cg)::value, kCurrent = decltype(cur)::value;
    if (n <= 2) StepPacks<2, kCg, kCurrent>(states, command, t, n, h, body_wrench);
    else if (n <= 4) StepPacks<4, kCg, kCurrent>(states, command, t, n, h, body_wrench);
    else StepPacks<8, kCg, kCurrent>(states, command, t, n, h, body_wrench);
  });
}

template <int W, bool kCg, bool kCurrent>
void Plant::StepPacks(PlantState* const* states, const Command* command, const double* t, int n, double h,
                      const Vector6& wrench) const {
  // Lanes past n are idle lanes (packs.hpp): a zero state under zero wrench. Set lane by
  // lane, not value-initialised: zeroing the whole packs (a rep stos) took half of this
  // function's time (perf, the predictive policy's rollouts).
  TogetherPacks<W> p;
  double weight_cg[3];
  const detail::RateTerms<double> k = detail::RateTermsOf(params_.vehicle, params_.disturbance.current_ned, weight_cg);
  for (int l = 0; l < W; ++l) l < n ? SetLaneTerms(p.terms, l, k) : SetIdleTerms(p.terms, l);
  for (int l = n; l < W; ++l) {
    for (int i = 0; i < 12; ++i) p.x[i][l] = 0.0;
    for (int stage = 0; stage < 3; ++stage)
      for (int i = 0; i < 6; ++i) p.tau[stage][i][l] = 0.0;
  }
  for (int l = 0; l < n; ++l) {
    const PlantState& s = *states[l];
    Vector6 tau[3];
    StageWrenches(s, command[l], wrench, t[l], h, tau);
    for (int i = 0; i < 6; ++i) {
      p.x[i][l] = s.eta(i);
      p.x[6 + i][l] = s.nu(i);
      for (int stage = 0; stage < 3; ++stage) p.tau[stage][i][l] = tau[stage](i);
    }
  }
  TogetherKernel<W, kCg, kCurrent>(p, h);
  for (int l = 0; l < n; ++l) {
    PlantState& s = *states[l];
    for (int i = 0; i < 6; ++i) {
      s.eta(i) = p.x[i][l];
      s.nu(i) = p.x[6 + i][l];
    }
    s.thrust = command[l].f_cmd;
  }
}

Plant::Command Plant::Prepare(const PlantState& s, const Vector4& f_cmd_raw, bool zero_thrust_is_wrench) const {
  Command c;
  c.f_cmd = ApplyDeadband(SaturateThrust(f_cmd_raw, params_.thrusters.max_thrust), params_.thrusters.deadband);
  c.restricted =
      params_.restrict_xy_in_vertical && s.servo.alpha_end == ConfigurationAngle(Configuration::kVertical);
  if (lag_) return c;  // the failures act on the lagged thrust, stage by stage
  c.f = ApplyFailures(params_.thrusters, c.f_cmd);
  // With zero thrust (the controller's while tilting) the wrench is the body wrench
  // whatever B, at rest or during a move alike.
  c.wrench_only = zero_thrust_is_wrench && (c.f.array() == 0.0).all();
  return c;
}

bool Plant::StageWrenches(const PlantState& s, const Command& c, const Vector6& wrench, double t, double h,
                          Vector6* tau) const {
  if (c.wrench_only) {
    tau[0] = tau[1] = tau[2] = wrench;
    return false;
  }
  const VehicleParams& v = params_.vehicle;
  if (!servo_.Moving(s.servo, t)) {
    // At rest the servo sits exactly at its commanded angle (TiltServo::Angle), whose B is
    // cached for both configurations.
    Matrix64 scratch;
    tau[0] = tau[1] = tau[2] = RestingThrustMatrix(s.servo.alpha_end, scratch) * c.f + wrench;
    return false;
  }
  tau[0] = ThrustMatrix(servo_.Angle(s.servo, t), v.width, v.length) * c.f + wrench;
  tau[1] = ThrustMatrix(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length) * c.f + wrench;
  tau[2] = ThrustMatrix(servo_.Angle(s.servo, t + h), v.width, v.length) * c.f + wrench;
  return true;
}

TTURT_ALWAYS_INLINE bool Plant::MoveThrustMatrices(const PlantState& s, double t, double h,
                                                   StageMatrices& stage) const {
  // An if around the work, not an early return: GCC 12 compiled that into 4 % more
  // instructions of the lagged steps.
  const bool moving = servo_.Moving(s.servo, t);
  if (moving) {
    // B at t is the last step's B at its t + h whenever the two times are the same double
    // (B is a function of the time).
    const VehicleParams& v = params_.vehicle;
    Matrix64* b = stage.moving;
    if (t == stage.end_time) b[0] = b[2];
    else detail::ThrustMatrixInto(servo_.Angle(s.servo, t), v.width, v.length, b[0]);
    detail::ThrustMatrixInto(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length, b[1]);
    stage.end_time = t + h;
    detail::ThrustMatrixInto(servo_.Angle(s.servo, stage.end_time), v.width, v.length, b[2]);
  }
  return moving;
}

bool Plant::StageAngles(const PlantState& s, double t, double h, double* alpha) const {
  // MoveThrustMatrices' angles (the resting B is B at alpha_end, cached or not).
  if (!servo_.Moving(s.servo, t)) {
    alpha[0] = alpha[1] = alpha[2] = s.servo.alpha_end;
    return false;
  }
  alpha[0] = servo_.Angle(s.servo, t);
  alpha[1] = servo_.Angle(s.servo, t + 0.5 * h);
  alpha[2] = servo_.Angle(s.servo, t + h);
  return true;
}

template <class Time>
void Plant::Run(PlantState& s, const Vector4& f_cmd_raw, std::int64_t steps, double h, const Time& time,
               const Vector6& wrench, bool zero_thrust_is_wrench, const Vector3& current) const {
  if (steps <= 0) return;
  // A current given to a plant built without one (StepInCurrent, AdvanceInCurrent) counts too.
  const bool in_current = current_ || detail::HasCurrent(current);
  const Command command = Prepare(s, f_cmd_raw, zero_thrust_is_wrench);
  const Vector4& f_cmd = command.f_cmd;
  if (lag_) {
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      RunLagged<decltype(cg)::value, decltype(cur)::value>(s, command, steps, h, time, wrench, current);
    });
    return;
  }
  // Without a lag the thrust is f_cmd at once and the held wrench B f + body wrench
  // changes only with B: step by step while the servo moves, then every step left at once.
  for (std::int64_t j = 0; j < steps;) {
    Vector6 tau[3];
    const bool moving = StageWrenches(s, command, wrench, time(j), h, tau);
    const std::int64_t n = moving ? 1 : steps - j;
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      Rk4Steps<decltype(cg)::value, decltype(cur)::value>(params_.vehicle, current, tau[0], tau[1], tau[2], h, n,
                                                          command.restricted, s);
    });
    j += n;
  }
  s.thrust = f_cmd;
}

template <bool kCg, bool kCurrent, class Time>
void Plant::RunLagged(PlantState& s, const Command& command, std::int64_t steps, double h, const Time& time,
                      const Vector6& wrench, const Vector3& current) const {
  const VehicleParams& v = params_.vehicle;
  const Vector4& f_cmd = command.f_cmd;
  const bool restricted = command.restricted;
  double x[12];
  LoadState(s, x);
  double thrust[4] = {s.thrust(0), s.thrust(1), s.thrust(2), s.thrust(3)};
  double weight_cg[3];
  const detail::RateTerms<double> k = detail::RateTermsOf(v, current, weight_cg);
  detail::LagTerms<double> lag;
  for (int j = 0; j < 4; ++j) {
    lag.f_cmd[j] = f_cmd(j);
    lag.works[j] = !params_.thrusters.failed[static_cast<std::size_t>(j)];
  }
  for (int i = 0; i < 6; ++i) lag.wrench[i] = wrench(i);
  lag.time_constant = params_.thrusters.time_constant;
  StageMatrices stage;
  for (std::int64_t j = 0; j < steps; ++j) {
    const double x_held = x[kX], y_held = x[kY];
    if (restricted) x[6] = x[7] = 0.0;
    // B(alpha) at the stage times t, t + h/2, t + h: StageThrustMatrices inlined (a call
    // per step costs 6 %).
    const bool moving = MoveThrustMatrices(s, time(j), h, stage);
    const Matrix64* b = stage.moving;
    const Matrix64& b0 = moving ? b[0] : RestingThrustMatrix(s.servo.alpha_end, stage.moving[0]);
    const Matrix64& bm = moving ? b[1] : b0;
    const Matrix64& b1 = moving ? b[2] : b0;
    detail::Rk4StepLagged<kCg, kCurrent>(k, lag, b0.data(), bm.data(), b1.data(), h, x, thrust);
    if (restricted) {
      x[kX] = x_held;
      x[kY] = y_held;
      x[6] = x[7] = 0.0;
    }
  }
  StoreState(x, s);
  s.thrust << thrust[0], thrust[1], thrust[2], thrust[3];
}

bool Plant::Healthy(const PlantState& s) {
  return s.eta.allFinite() && s.nu.allFinite() && s.thrust.allFinite() &&
         std::abs(s.eta(kPitch)) < kMaxPitch;
}

}  // namespace tturt
