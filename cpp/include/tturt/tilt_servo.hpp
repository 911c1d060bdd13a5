// Tilt servo: all four thrusters turn together along a trapezoidal velocity profile.
#pragma once

#include <cmath>

#include "tturt/serialize.hpp"

namespace tturt {

/// Trapezoidal velocity profile of the tilt servo (docs/model.md, Thrusters and tilt).
struct TiltServoParams {
  /// T_tilt: time for a full move between the two configurations (90 deg), s. 0 = instant.
  double tilt_duration = 0.6;
  /// Fraction of the move spent accelerating (and again decelerating), in (0, 0.5].
  /// 0.5 gives a triangular profile.
  double accel_fraction = 0.25;

  void Validate() const;
  void Serialize(Archive* a);
};

/// Where the servo is going: a move from alpha_start, commanded at t_start.
struct TiltServoState {
  double alpha_start = 0.0;  ///< rad
  double alpha_end = 0.0;    ///< rad, the commanded angle
  double t_start = 0.0;      ///< s
};

namespace detail {

/// Normalised trapezoid: position in [0, 1] for tau = t / T in [0, 1], accel fraction f.
/// Peak rate (in 1/T units) is 1 / (1 - f).
inline double UnitProfile(double tau, double f) {
  const double vmax = 1.0 / (1.0 - f);
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  if (tau < f) return 0.5 * vmax / f * tau * tau;
  if (tau <= 1.0 - f) return 0.5 * vmax * f + vmax * (tau - f);
  const double rem = 1.0 - tau;
  return 1.0 - 0.5 * vmax / f * rem * rem;
}

}  // namespace detail

/// The servo's motion as a pure function of time. A move over |delta| rad takes
/// T_tilt |delta| / (pi/2) with the same profile shape, so a full 90 deg move takes
/// exactly T_tilt and its peak rate is (pi/2) / ((1 - accel_fraction) T_tilt).
class TiltServo {
 public:
  /// Throws std::invalid_argument on bad params.
  explicit TiltServo(const TiltServoParams& params);

  /// Starts a move to alpha_target at time t from wherever the servo is then.
  /// A new command during a move restarts the profile from rest at the present angle
  /// (the controller never does this: it waits for each tilt to end).
  void Command(TiltServoState& state, double alpha_target, double t) const;

  double Angle(const TiltServoState& state, double t) const;  ///< rad
  double Rate(const TiltServoState& state, double t) const;   ///< rad/s
  /// Share of the move done at t, 0 before it starts to 1 at its end (1 with no move).
  double Progress(const TiltServoState& state, double t) const;
  /// True until the move has ended (also before t_start: the servo has not arrived).
  bool Moving(const TiltServoState& state, double t) const;
  double MoveDuration(double delta) const;  ///< s, for a move of |delta| rad
  double PeakRate() const;                  ///< rad/s, of any move

  const TiltServoParams& params() const { return params_; }

 private:
  TiltServoParams params_;
};

// Inline: the plant asks them up to three times an RK4 step while the servo moves.
inline double TiltServo::MoveDuration(double delta) const {
  return params_.tilt_duration * std::abs(delta) / (kPi / 2.0);
}

inline bool TiltServo::Moving(const TiltServoState& state, double t) const {
  return t - state.t_start < MoveDuration(state.alpha_end - state.alpha_start);
}

inline double TiltServo::Angle(const TiltServoState& state, double t) const {
  const double delta = state.alpha_end - state.alpha_start;
  const double duration = MoveDuration(delta);
  if (duration <= 0.0) return state.alpha_end;
  const double tau = (t - state.t_start) / duration;
  if (tau >= 1.0) return state.alpha_end;  // exact end point, no rounding drift
  return state.alpha_start + delta * detail::UnitProfile(tau, params_.accel_fraction);
}

}  // namespace tturt
