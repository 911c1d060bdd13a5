// Tilt servo: all four thrusters turn together along a trapezoidal velocity profile.
#pragma once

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

}  // namespace tturt
