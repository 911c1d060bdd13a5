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

namespace {

double UnitRate(double tau, double f) {
  const double vmax = 1.0 / (1.0 - f);
  if (tau <= 0.0 || tau >= 1.0) return 0.0;
  if (tau < f) return vmax * tau / f;
  if (tau <= 1.0 - f) return vmax;
  return vmax * (1.0 - tau) / f;
}

}  // namespace

double TiltServo::Progress(const TiltServoState& state, double t) const {
  const double duration = MoveDuration(state.alpha_end - state.alpha_start);
  if (duration <= 0.0) return 1.0;
  return detail::UnitProfile((t - state.t_start) / duration, params_.accel_fraction);
}

double TiltServo::Rate(const TiltServoState& state, double t) const {
  const double delta = state.alpha_end - state.alpha_start;
  const double duration = MoveDuration(delta);
  if (duration <= 0.0) return 0.0;
  return delta / duration * UnitRate((t - state.t_start) / duration, params_.accel_fraction);
}

}  // namespace tturt
