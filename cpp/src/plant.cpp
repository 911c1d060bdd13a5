#include "tturt/plant.hpp"

#include <cmath>

namespace tturt {

void PlantParams::Validate() const {
  vehicle.Validate();
  thrusters.Validate();
  servo.Validate();
  disturbance.Validate();
}

Plant::Plant(const PlantParams& params)
    : params_(params), servo_((params.Validate(), params.servo)), lag_(params.thrusters.time_constant > 0.0) {}

void Plant::CommandTilt(PlantState& state, double alpha, double t) const {
  servo_.Command(state.servo, alpha, t);
}

Plant::Derivative Plant::Evaluate(const Vector6& eta, const Vector6& nu, const Vector4& thrust,
                                  const Vector4& f_cmd, const Matrix64& b) const {
  Derivative d;
  const Vector6 tau = b * ApplyFailures(params_.thrusters, lag_ ? thrust : f_cmd);
  d.eta_dot = EtaDot(eta, nu);
  d.nu_dot = Acceleration(params_.vehicle, params_.disturbance, eta, nu, tau);
  d.thrust_dot = lag_ ? ThrustRate(params_.thrusters, f_cmd, thrust) : Vector4::Zero();
  return d;
}

void Plant::Step(PlantState& s, const Vector4& f_cmd_raw, double t, double h) const {
  const Vector4 f_cmd = SaturateThrust(f_cmd_raw, params_.thrusters.max_thrust);
  const VehicleParams& v = params_.vehicle;
  // B(alpha) at the stage times t, t + h/2, t + h; computed once when the servo rests.
  const bool moving = servo_.Moving(s.servo, t);
  const Matrix64 b0 = ThrustMatrix(servo_.Angle(s.servo, t), v.width, v.length);
  const Matrix64 bm = moving ? ThrustMatrix(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length) : b0;
  const Matrix64 b1 = moving ? ThrustMatrix(servo_.Angle(s.servo, t + h), v.width, v.length) : b0;

  const Derivative k1 = Evaluate(s.eta, s.nu, s.thrust, f_cmd, b0);
  const Derivative k2 = Evaluate(s.eta + 0.5 * h * k1.eta_dot, s.nu + 0.5 * h * k1.nu_dot,
                                 s.thrust + 0.5 * h * k1.thrust_dot, f_cmd, bm);
  const Derivative k3 = Evaluate(s.eta + 0.5 * h * k2.eta_dot, s.nu + 0.5 * h * k2.nu_dot,
                                 s.thrust + 0.5 * h * k2.thrust_dot, f_cmd, bm);
  const Derivative k4 = Evaluate(s.eta + h * k3.eta_dot, s.nu + h * k3.nu_dot,
                                 s.thrust + h * k3.thrust_dot, f_cmd, b1);
  const double w = h / 6.0;
  s.eta += w * (k1.eta_dot + 2.0 * k2.eta_dot + 2.0 * k3.eta_dot + k4.eta_dot);
  s.nu += w * (k1.nu_dot + 2.0 * k2.nu_dot + 2.0 * k3.nu_dot + k4.nu_dot);
  if (lag_) s.thrust += w * (k1.thrust_dot + 2.0 * k2.thrust_dot + 2.0 * k3.thrust_dot + k4.thrust_dot);
  else s.thrust = f_cmd;
}

bool Plant::Healthy(const PlantState& s) {
  return s.eta.allFinite() && s.nu.allFinite() && s.thrust.allFinite() &&
         std::abs(s.eta(kPitch)) < 85.0 * kDegree;
}

}  // namespace tturt
