// Switching PD / PD-SMC hovering controller (paper eqs. 11-15, switching logic).
//
// Each control tick: if no tilt is under way, pick the configuration whose largest
// dimensionless error is larger (ties go horizontal); if that differs from the
// present one, start a tilt (thrust zero until it ends); otherwise apply
//   f = B(alpha_cfg)^+ J(eta)^T [Kp e + Kd e_dot + P phi(s, a)],  s = e_dot + Lambda e
// on the three DOFs of the configuration. Time enters only as the tick index.
#pragma once

#include <cstdint>

#include "tturt/types.hpp"
#include "tturt/vehicle.hpp"

namespace tturt {

enum class ControlLaw : std::int8_t { kPD = 0, kPDSMC = 1 };

/// The function replacing sign(s) in the sliding term (paper Fig 4).
enum class SwitchingFunction : std::int8_t {
  kSigmoid = 0,     ///< 2 / (1 + exp(-a s)) - 1 (eq. 15), the paper's choice
  kSign = 1,        ///< sign(s), sign(0) = 0
  kSaturation = 2,  ///< clamp(a s, -1, 1): boundary layer of half-width 1/a
};

/// Per-DOF gains, each in eta order [x, y, z, roll, pitch, yaw] (SI units: N/m,
/// N s/m, N, 1/s, s/m for positions; N m/rad, N m s/rad, N m, 1/s, s/rad for angles).
struct Gains {
  Vector6 kp, kd, p, lambda, a;
  /// The paper's Table 1 (optimal PD-SMC gains), re-ordered to eta order.
  static Gains Table1();
};

struct ControllerParams {
  ControlLaw law = ControlLaw::kPDSMC;
  SwitchingFunction switching_function = SwitchingFunction::kSigmoid;
  Gains gains = Gains::Table1();
  double tilt_duration = 0.6;    ///< T_tilt, s (>= 0)
  double control_period = 0.01;  ///< s (> 0)
  double position_reference = 0.1;           ///< m, for the dimensionless error
  double angle_reference = 10.0 * kDegree;   ///< rad

  /// Throws std::invalid_argument naming the field. The gains must satisfy the
  /// paper's eq. 18 condition per DOF with D = 0 (worst case): Kd - Lambda M > 0 and
  /// Lambda Kp > 0, with Lambda > 0, a > 0 and P >= 0.
  void Validate(const VehicleParams& model) const;
};

/// The controller's mutable state (Pinocchio-style Data), owned by the caller.
struct ControllerState {
  Configuration configuration = Configuration::kHorizontal;  ///< in force, or tilted to
  bool tilting = false;
  std::int64_t tilt_end_tick = 0;  ///< first tick at which control resumes
  std::int64_t switches = 0;       ///< number of tilts started
};

struct ControllerOutput {
  Vector4 thrust = Vector4::Zero();  ///< f, N, thrusters 1..4 (zero while tilting)
  Configuration configuration = Configuration::kHorizontal;
  bool tilting = false;
  double alpha_command = 0.0;        ///< tilt angle to command to the servo, rad
  Vector6 error = Vector6::Zero();   ///< e = eta_d - eta, angles wrapped to (-pi, pi]
  Vector6 dimless = Vector6::Zero(); ///< |e_i| / ref_i
  Vector6 tau_eta = Vector6::Zero(); ///< earth-frame generalised force of the law
};

class SwitchingController {
 public:
  /// model: the controller's view of the vehicle (mass for the stability check,
  /// width and length for B). Throws std::invalid_argument on bad params.
  SwitchingController(const ControllerParams& params, const VehicleParams& model);

  /// One control tick. tick: index of this tick (time = tick * control_period);
  /// eta, eta_d: earth frame (m, rad); nu: body frame (m/s, rad/s). Precondition:
  /// finite inputs and ticks given in increasing order.
  ControllerOutput Step(ControllerState& state, std::int64_t tick, const Vector6& eta,
                        const Vector6& nu, const Vector6& eta_d) const;

  /// Ticks a tilt keeps the thrust off: ceil(T_tilt / control_period), tolerance 1e-9.
  std::int64_t tilt_ticks() const { return tilt_ticks_; }
  const ControllerParams& params() const { return params_; }

  /// e = eta_d - eta with angle errors wrapped to (-pi, pi].
  static Vector6 Error(const Vector6& eta, const Vector6& eta_d);
  /// d_i = |e_i| / ref_i.
  Vector6 Dimensionless(const Vector6& error) const;
  /// The paper's switching logic: horizontal if max(d_x, d_y, d_psi) >= max(d_z, d_phi, d_theta).
  static Configuration WantedConfiguration(const Vector6& dimless);
  /// tau_eta of the law on the DOFs of `configuration`, zero on the others.
  Vector6 ControlForce(Configuration configuration, const Vector6& e, const Vector6& e_dot) const;
  /// f = B(alpha_cfg)^+ J(eta)^T tau_eta.
  Vector4 Allocate(Configuration configuration, const Vector6& eta, const Vector6& tau_eta) const;

 private:
  ControllerParams params_;
  Vector6 reference_;
  std::int64_t tilt_ticks_;
  Matrix46 pinv_[2];  // B^+ of each configuration, computed once
};

/// The switching function phi(s, a) of `kind`.
double SwitchingFunctionValue(SwitchingFunction kind, double s, double a);

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

}  // namespace tturt
