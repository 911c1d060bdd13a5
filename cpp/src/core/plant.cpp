#include "tturt/plant.hpp"

#include <cmath>
#include <limits>

#include "vehicle_model.hpp"

namespace tturt {

namespace {

// The RK4 step on plain doubles, x = [eta; nu] (12): the wrench tau0 (6) at t, taum at
// t + h/2 and tau1 at t + h, held over each stage (detail::StateRates).
template <bool kCg, bool kCurrent>
TTURT_ALWAYS_INLINE void Rk4Step(const VehicleParams& v, const Vector3& current_ned, const double* tau0,
                                 const double* taum, const double* tau1, double h, double* x) {
  double k1[12], k2[12], k3[12], k4[12], y[12];
  detail::StateRates<kCg, kCurrent>(v, current_ned, x, tau0, k1);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  detail::StateRates<kCg, kCurrent>(v, current_ned, y, taum, k2);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  detail::StateRates<kCg, kCurrent>(v, current_ned, y, taum, k3);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + h * k3[i];
  detail::StateRates<kCg, kCurrent>(v, current_ned, y, tau1, k4);
  const double w = h / 6.0;
  for (int i = 0; i < 12; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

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
  const double* t0 = tau0.data();
  const double* tm = taum.data();
  const double* t1 = tau1.data();
  // Two loops, not one with a branch inside: the restriction's held x, y would stay
  // live across the step (10 % slower in the common, unrestricted case).
  if (!restricted) {
    for (std::int64_t j = 0; j < steps; ++j) Rk4Step<kCg, kCurrent>(v, current_ned, t0, tm, t1, h, x);
  } else {
    for (std::int64_t j = 0; j < steps; ++j) {
      const double x_held = x[kX], y_held = x[kY];
      x[6] = x[7] = 0.0;
      Rk4Step<kCg, kCurrent>(v, current_ned, t0, tm, t1, h, x);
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
                               params.vehicle.length)) {}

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

template <class Time>
void Plant::Run(PlantState& s, const Vector4& f_cmd_raw, std::int64_t steps, double h, const Time& time,
               const Vector6& wrench, bool zero_thrust_is_wrench, const Vector3& current) const {
  if (steps <= 0) return;
  // A current given to a plant built without one (StepInCurrent, AdvanceInCurrent) counts too.
  const bool in_current = current_ || detail::HasCurrent(current);
  const Vector4 f_cmd = ApplyDeadband(SaturateThrust(f_cmd_raw, params_.thrusters.max_thrust),
                                      params_.thrusters.deadband);
  if (lag_) {
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      RunLagged<decltype(cg)::value, decltype(cur)::value>(s, f_cmd, steps, h, time, wrench, current);
    });
    return;
  }
  // Without a lag the thrust is f_cmd at once and the held wrench B f + body wrench
  // changes only with B.
  const VehicleParams& v = params_.vehicle;
  const Vector4 f = ApplyFailures(params_.thrusters, f_cmd);
  const bool restricted =
      params_.restrict_xy_in_vertical && s.servo.alpha_end == ConfigurationAngle(Configuration::kVertical);
  // With zero thrust (the controller's while tilting) the wrench is the body wrench
  // whatever B, at rest or during a move alike.
  if (zero_thrust_is_wrench && (f.array() == 0.0).all()) {
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      Rk4Steps<decltype(cg)::value, decltype(cur)::value>(v, current, wrench, wrench, wrench, h, steps, restricted,
                                                          s);
    });
    s.thrust = f_cmd;
    return;
  }
  // During a move, B(alpha) at the stage times t, t + h/2, t + h.
  std::int64_t j = 0;
  for (; j < steps; ++j) {
    const double t = time(j);
    if (!servo_.Moving(s.servo, t)) break;  // and stays at rest: t only grows
    const Vector6 tau0 = ThrustMatrix(servo_.Angle(s.servo, t), v.width, v.length) * f + wrench;
    const Vector6 taum = ThrustMatrix(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length) * f + wrench;
    const Vector6 tau1 = ThrustMatrix(servo_.Angle(s.servo, t + h), v.width, v.length) * f + wrench;
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      Rk4Steps<decltype(cg)::value, decltype(cur)::value>(v, current, tau0, taum, tau1, h, 1, restricted, s);
    });
  }
  if (j < steps) {
    // At rest the servo sits exactly at its commanded angle (TiltServo::Angle), whose
    // B is cached for both configurations.
    Matrix64 scratch;
    const Vector6 tau = RestingThrustMatrix(s.servo.alpha_end, scratch) * f + wrench;
    detail::DispatchModel(cg_, in_current, [&](auto cg, auto cur) {
      Rk4Steps<decltype(cg)::value, decltype(cur)::value>(v, current, tau, tau, tau, h, steps - j, restricted, s);
    });
  }
  s.thrust = f_cmd;
}

namespace {

// One RK4 step of x = [eta; nu] (12) and the lagged thrust (4) on plain doubles: the
// wrench B f + body wrench at each stage from the stage's thrust, through B at t, t + h/2
// and t + h (b0, bm, b1). Every operation is the one Eigen's `b * f + wrench` and the
// Vector4 arithmetic made before (the product sums k = 0..3 in order, then the wrench), so
// the results are the same to the bit, without a call per stage.
template <bool kCg, bool kCurrent>
TTURT_ALWAYS_INLINE void Rk4StepLagged(const VehicleParams& v, const ThrusterParams& thr, const Vector3& current,
                                       const Matrix64& b0, const Matrix64& bm, const Matrix64& b1,
                                       const Vector4& f_cmd, const Vector6& wrench, double h, double* x,
                                       double* thrust) {
  double k1[12], k2[12], k3[12], k4[12], y[12];
  double t1[4], t2[4], t3[4], t4[4], ty[4];
  const double lag = thr.time_constant;  // s: divided by, as ThrustRate does
  const auto stage = [&](const double* xs, const double* ts, const Matrix64& b, double* k, double* kt) {
    double f[4], tau[6];
    for (int j = 0; j < 4; ++j) f[j] = thr.failed[static_cast<std::size_t>(j)] ? 0.0 : ts[j];
    for (int i = 0; i < 6; ++i) {
      double sum = b(i, 0) * f[0];
      sum += b(i, 1) * f[1];
      sum += b(i, 2) * f[2];
      sum += b(i, 3) * f[3];
      tau[i] = sum + wrench(i);
    }
    detail::StateRates<kCg, kCurrent>(v, current, xs, tau, k);
    for (int j = 0; j < 4; ++j) kt[j] = (f_cmd(j) - ts[j]) / lag;
  };
  stage(x, thrust, b0, k1, t1);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + 0.5 * h * t1[j];
  stage(y, ty, bm, k2, t2);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + 0.5 * h * t2[j];
  stage(y, ty, bm, k3, t3);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + h * k3[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + h * t3[j];
  stage(y, ty, b1, k4, t4);
  const double w = h / 6.0;
  for (int i = 0; i < 12; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  for (int j = 0; j < 4; ++j) thrust[j] += w * (t1[j] + 2.0 * t2[j] + 2.0 * t3[j] + t4[j]);
}

}  // namespace

template <bool kCg, bool kCurrent, class Time>
void Plant::RunLagged(PlantState& s, const Vector4& f_cmd, std::int64_t steps, double h, const Time& time,
                      const Vector6& wrench, const Vector3& current) const {
  const VehicleParams& v = params_.vehicle;
  const bool restricted =
      params_.restrict_xy_in_vertical && s.servo.alpha_end == ConfigurationAngle(Configuration::kVertical);
  double x[12];
  LoadState(s, x);
  double thrust[4] = {s.thrust(0), s.thrust(1), s.thrust(2), s.thrust(3)};
  Matrix64 b_moving[3];
  double b_end_time = std::numeric_limits<double>::quiet_NaN();  // the time b_moving[2] is B at
  for (std::int64_t j = 0; j < steps; ++j) {
    const double t = time(j);
    const double x_held = x[kX], y_held = x[kY];
    if (restricted) x[6] = x[7] = 0.0;
    // B(alpha) at the stage times t, t + h/2, t + h; B at t is the last step's B at its
    // t + h whenever the two times are the same double (B is a function of the time).
    const bool moving = servo_.Moving(s.servo, t);
    if (moving) {
      if (t == b_end_time) b_moving[0] = b_moving[2];
      else detail::ThrustMatrixInto(servo_.Angle(s.servo, t), v.width, v.length, b_moving[0]);
      detail::ThrustMatrixInto(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length, b_moving[1]);
      b_end_time = t + h;
      detail::ThrustMatrixInto(servo_.Angle(s.servo, b_end_time), v.width, v.length, b_moving[2]);
    }
    const Matrix64& b0 = moving ? b_moving[0] : RestingThrustMatrix(s.servo.alpha_end, b_moving[0]);
    const Matrix64& bm = moving ? b_moving[1] : b0;
    const Matrix64& b1 = moving ? b_moving[2] : b0;
    Rk4StepLagged<kCg, kCurrent>(v, params_.thrusters, current, b0, bm, b1, f_cmd, wrench, h, x, thrust);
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
