#include "tturt/tilt_servo.hpp"

#include <cmath>

#include "tturt/types.hpp"
#include "validate.hpp"

namespace tturt {

void TiltServoParams::Validate() const {
  detail::RequireNonNegative("tilt_duration", tilt_duration);
  if (tilt_duration > kMaxTiltDuration)
    detail::Fail("tilt_duration", "must be <= " + detail::Num(kMaxTiltDuration) + " s, got " +
                                      detail::Num(tilt_duration));
  detail::RequireFinite("accel_fraction", accel_fraction);
  if (!(accel_fraction > 0.0 && accel_fraction <= 0.5))
    detail::Fail("accel_fraction", "must be in (0, 0.5], got " + detail::Num(accel_fraction));
}

TiltServo::TiltServo(const TiltServoParams& params) : params_(params) { params_.Validate(); }

double TiltServo::MoveDuration(double delta) const {
  return params_.tilt_duration * std::abs(delta) / (kPi / 2.0);
}

double TiltServo::PeakRate() const {
  if (params_.tilt_duration == 0.0) return INFINITY;
  return (kPi / 2.0) / ((1.0 - params_.accel_fraction) * params_.tilt_duration);
}

void TiltServo::Command(TiltServoState& state, double alpha_target, double t) const {
  if (alpha_target == state.alpha_end) return;  // already there or on the way
  state.alpha_start = Angle(state, t);
  state.alpha_end = alpha_target;
  state.t_start = t;
}

bool TiltServo::Moving(const TiltServoState& state, double t) const {
  return t - state.t_start < MoveDuration(state.alpha_end - state.alpha_start);
}

namespace {

// Normalised trapezoid: position in [0, 1] for tau = t / T in [0, 1], accel fraction f.
// Peak rate (in 1/T units) is 1 / (1 - f).
double UnitProfile(double tau, double f) {
  const double vmax = 1.0 / (1.0 - f);
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  if (tau < f) return 0.5 * vmax / f * tau * tau;
  if (tau <= 1.0 - f) return 0.5 * vmax * f + vmax * (tau - f);
  const double rem = 1.0 - tau;
  return 1.0 - 0.5 * vmax / f * rem * rem;
}

double UnitRate(double tau, double f) {
  const double vmax = 1.0 / (1.0 - f);
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  if (tau < f) return vmax * tau / f;
  if (tau <= 1.0 - f) return vmax;
  return vmax * (1.0 - tau) / f;
}

}  // namespace

double TiltServo::Angle(const TiltServoState& state, double t) const {
  const double delta = state.alpha_end - state.alpha_start;
  const double duration = MoveDuration(delta);
  if (duration <= 0.0) return state.alpha_end;
  const double tau = (t - state.t_start) / duration;
  if (tau >= 1.0) return state.alpha_end;  // exact end point, no rounding drift
  return state.alpha_start + delta * UnitProfile(tau, params_.accel_fraction);
}

double TiltServo::Progress(const TiltServoState& state, double t) const {
  const double duration = MoveDuration(state.alpha_end - state.alpha_start);
  if (duration <= 0.0) return 1.0;
  return UnitProfile((t - state.t_start) / duration, params_.accel_fraction);
}

double TiltServo::Rate(const TiltServoState& state, double t) const {
  const double delta = state.alpha_end - state.alpha_start;
  const double duration = MoveDuration(delta);
  if (duration <= 0.0) return 0.0;
  return delta / duration * UnitRate((t - state.t_start) / duration, params_.accel_fraction);
}

}  // namespace tturt
