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
    : params_(params),
      servo_((params.Validate(), params.servo)),
      lag_(params.thrusters.time_constant > 0.0),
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

Plant::Derivative Plant::Evaluate(const Vector6& eta, const Vector6& nu, const Vector4& thrust,
                                  const Vector4& f_cmd, const Matrix64& b, const Vector6& tau_held) const {
  Derivative d;
  // With a lag the thrust is a state that changes within the step; without one the
  // force/moment held over the stage was computed once by the caller.
  const Vector6 tau_ext =
      lag_ ? Vector6(b * ApplyFailures(params_.thrusters, thrust) + params_.disturbance.body_wrench) : tau_held;
  detail::VehicleRates(params_.vehicle, params_.disturbance.current_ned, eta, nu, tau_ext, d.eta_dot, d.nu_dot);
  d.thrust_dot = lag_ ? ThrustRate(params_.thrusters, f_cmd, thrust) : Vector4::Zero();
  return d;
}

void Plant::Step(PlantState& s, const Vector4& f_cmd_raw, double t, double h) const {
  const Vector4 f_cmd = SaturateThrust(f_cmd_raw, params_.thrusters.max_thrust);
  const VehicleParams& v = params_.vehicle;
  const bool restricted =
      params_.restrict_xy_in_vertical && s.servo.alpha_end == ConfigurationAngle(Configuration::kVertical);
  const double x_held = s.eta(kX), y_held = s.eta(kY);
  if (restricted) s.nu(0) = s.nu(1) = 0.0;
  // B(alpha) at the stage times t, t + h/2, t + h. At rest the servo sits exactly at
  // its commanded angle (TiltServo::Angle), whose B is cached for both configurations.
  const bool moving = servo_.Moving(s.servo, t);
  Matrix64 b_moving[3];
  if (moving) {
    b_moving[0] = ThrustMatrix(servo_.Angle(s.servo, t), v.width, v.length);
    b_moving[1] = ThrustMatrix(servo_.Angle(s.servo, t + 0.5 * h), v.width, v.length);
    b_moving[2] = ThrustMatrix(servo_.Angle(s.servo, t + h), v.width, v.length);
  }
  const Matrix64& b0 = moving ? b_moving[0] : RestingThrustMatrix(s.servo.alpha_end, b_moving[0]);
  const Matrix64& bm = moving ? b_moving[1] : b0;
  const Matrix64& b1 = moving ? b_moving[2] : b0;

  // Without a lag the held wrench B f + body wrench changes only with B.
  Vector6 tau0, taum, tau1;
  if (!lag_) {
    const Vector4 f = ApplyFailures(params_.thrusters, f_cmd);
    const Vector6& wrench = params_.disturbance.body_wrench;
    tau0 = b0 * f + wrench;
    taum = moving ? Vector6(bm * f + wrench) : tau0;
    tau1 = moving ? Vector6(b1 * f + wrench) : tau0;
  }

  const Derivative k1 = Evaluate(s.eta, s.nu, s.thrust, f_cmd, b0, tau0);
  const Derivative k2 = Evaluate(s.eta + 0.5 * h * k1.eta_dot, s.nu + 0.5 * h * k1.nu_dot,
                                 s.thrust + 0.5 * h * k1.thrust_dot, f_cmd, bm, taum);
  const Derivative k3 = Evaluate(s.eta + 0.5 * h * k2.eta_dot, s.nu + 0.5 * h * k2.nu_dot,
                                 s.thrust + 0.5 * h * k2.thrust_dot, f_cmd, bm, taum);
  const Derivative k4 = Evaluate(s.eta + h * k3.eta_dot, s.nu + h * k3.nu_dot,
                                 s.thrust + h * k3.thrust_dot, f_cmd, b1, tau1);
  const double w = h / 6.0;
  s.eta += w * (k1.eta_dot + 2.0 * k2.eta_dot + 2.0 * k3.eta_dot + k4.eta_dot);
  s.nu += w * (k1.nu_dot + 2.0 * k2.nu_dot + 2.0 * k3.nu_dot + k4.nu_dot);
  if (lag_) s.thrust += w * (k1.thrust_dot + 2.0 * k2.thrust_dot + 2.0 * k3.thrust_dot + k4.thrust_dot);
  else s.thrust = f_cmd;
  if (restricted) {
    s.eta(kX) = x_held;
    s.eta(kY) = y_held;
    s.nu(0) = s.nu(1) = 0.0;
  }
}

bool Plant::Healthy(const PlantState& s) {
  return s.eta.allFinite() && s.nu.allFinite() && s.thrust.allFinite() &&
         std::abs(s.eta(kPitch)) < kMaxPitch;
}

}  // namespace tturt
