// The simulated vehicle: dynamics + tilt servo + thrusters, advanced by fixed-step RK4.
// Used by the closed-loop simulator and by the tturt-sim daemon alike.
#pragma once

#include "tturt/thrusters.hpp"
#include "tturt/tilt_servo.hpp"
#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

struct PlantParams {
  VehicleParams vehicle;
  ThrusterParams thrusters;
  TiltServoParams servo;
  Disturbance disturbance;
  /// The paper's simplification (not the default): "x- and y-directional motions are
  /// restricted in the vertical mode". While the servo is commanded vertical, u = v = 0
  /// and x, y are held.
  bool restrict_xy_in_vertical = false;

  void Validate() const;
};

/// Everything that evolves in the plant.
struct PlantState {
  Vector6 eta = Vector6::Zero();  ///< m, rad (earth frame)
  Vector6 nu = Vector6::Zero();   ///< m/s, rad/s (body frame)
  Vector4 thrust = Vector4::Zero();  ///< actual thrust before failures, N (lag state)
  TiltServoState servo;           ///< starts at rest in the horizontal configuration
};

class Plant {
 public:
  /// Throws std::invalid_argument on bad params.
  explicit Plant(const PlantParams& params);

  /// Commands the tilt servo (rad) at time t (s); a no-op if already going there.
  void CommandTilt(PlantState& state, double alpha, double t) const;

  /// One RK4 step of length h (s) from time t (s), thrust command f_cmd (N) held.
  /// f_cmd is limited by SaturateThrust before it reaches the thrusters.
  void Step(PlantState& state, const Vector4& f_cmd, double t, double h) const;

  /// Tilt angle at time t, rad.
  double TiltAngle(const PlantState& state, double t) const { return servo_.Angle(state.servo, t); }

  /// True while the state is finite and away from the Euler singularity
  /// (|theta| < 85 deg): past that the model is no longer meaningful.
  static bool Healthy(const PlantState& state);

  const PlantParams& params() const { return params_; }

 private:
  struct Derivative {
    Vector6 eta_dot, nu_dot;
    Vector4 thrust_dot;
  };
  /// One RK4 stage. With a lag, tau from the lagged thrust through b; without one,
  /// tau_held = B f + body wrench, computed once per step by the caller.
  Derivative Evaluate(const Vector6& eta, const Vector6& nu, const Vector4& thrust, const Vector4& f_cmd,
                      const Matrix64& b, const Vector6& tau_held) const;
  /// B(alpha) of a servo at rest at alpha: the cached one of a configuration, else
  /// computed into scratch.
  const Matrix64& RestingThrustMatrix(double alpha, Matrix64& scratch) const;

  PlantParams params_;
  TiltServo servo_;
  bool lag_;
  Matrix64 b_horizontal_, b_vertical_;  ///< B(0), B(pi/2), computed once
};

}  // namespace tturt
