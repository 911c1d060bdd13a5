// TTURT rigid-body + hydrodynamic model (paper appendix A.1-A.4, Fossen's notation).
//
//   eta_dot = J(eta) nu
//   M nu_dot + C(nu) nu + D(nu) nu + g(eta) = B(alpha) f + tau_dist
//
// eta = [x, y, z, phi, theta, psi] (m, rad) in the earth-fixed NED frame with ZYX
// Euler angles; nu = [u, v, w, p, q, r] (m/s, rad/s) in the body frame at the centre
// of mass. Pure functions: no state, no I/O.
#pragma once

#include "tturt/serialize.hpp"
#include "tturt/thrusters.hpp"
#include "tturt/types.hpp"

namespace tturt {

/// Vehicle parameters. Defaults are the paper's TTURT (docs/model.md).
struct VehicleParams {
  /// Diagonal of M = M_RB + M_A (A.2): [kg, kg, kg, kg m^2, kg m^2, kg m^2].
  Vector6 mass = (Vector6() << 96.3, 133.04, 168.57, 4.47, 9.26, 8.1).finished();
  /// Quadratic damping coefficients, D(nu) = diag(d_i |nu_i|) (A.4):
  /// [kg/m, kg/m, kg/m, kg m^2, kg m^2, kg m^2].
  Vector6 quadratic_damping = (Vector6() << 34.55, 104.4, 146.5, 0.68, 5.34, 3.07).finished();
  double width = 0.326;   ///< W, body width, m (B(alpha), eq. 5)
  double length = 0.755;  ///< L, body length, m
  double dry_mass = 57.1;  ///< m, kg: weight W_g = m g = buoyancy (neutral)
  double gravity = 9.81;   ///< g, m/s^2
  /// r_g, centre of gravity relative to the centre of buoyancy (body origin), m.
  /// Zero (the paper's assumption) makes g(eta) = 0.
  Vector3 cg_offset = Vector3::Zero();
  /// Its thrusters' rating (TTURT's: 60 N each; the 0.15 s lag is an assumed first-order
  /// lag, not a measured one; no deadband). Descriptive: a simulation's plant stays ideal
  /// unless told (the paper's tables); real water and the daemon take it.
  ThrusterRating thrusters = TturtThrusters();

  static ThrusterRating TturtThrusters() {
    ThrusterRating r;
    r.max_thrust = 60.0;
    r.time_constant = 0.15;
    return r;
  }

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
  void Serialize(Archive* a);  ///< the one description of these fields (serialize.cpp)
};

/// A first-order Gauss-Markov variation of the current's horizontal speed and direction
/// about their means (uuv_simulator's model of an ocean current): each an
/// Ornstein-Uhlenbeck process x' = -(x - mean) / tau + noise of stationary std `*_std`,
/// advanced exactly once per control tick from `seed`. All std 0: a constant current.
struct CurrentVariation {
  double speed_std = 0.0;                 ///< m/s, stationary std of the speed (kept >= 0)
  double speed_time_constant = 30.0;      ///< s
  double direction_std = 0.0;             ///< rad, stationary std of the heading
  double direction_time_constant = 60.0;  ///< s
  std::uint64_t seed = 0;

  bool enabled() const { return speed_std > 0.0 || direction_std > 0.0; }
  void Validate() const;
  void Serialize(Archive* a);
};

/// External disturbance acting on the plant (never seen by the controller).
struct Disturbance {
  /// Constant body-frame force/moment added to tau, [N, N, N, N m, N m, N m].
  Vector6 body_wrench = Vector6::Zero();
  /// Constant irrotational ocean current in the earth frame (NED), m/s. The
  /// hydrodynamic and rigid-body terms are evaluated at the relative velocity
  /// nu_r = nu - [R^T v_c; 0] (Fossen 2011, Property 8.1).
  Vector3 current_ned = Vector3::Zero();
  /// The current's variation about current_ned (none by default).
  CurrentVariation variation;

  void Validate() const;
  void Serialize(Archive* a);
};

/// R_zyx(phi, theta, psi) = Rz(psi) Ry(theta) Rx(phi): body -> earth rotation.
Matrix3 Rotation(const Vector6& eta);

/// T(phi, theta): body angular rates -> Euler angle rates. Singular at
/// cos(theta) = 0 (returns non-finite entries there).
Matrix3 AngularTransform(const Vector6& eta);

/// J(eta) = blockdiag(R, T) (A.1 with its typos resolved, docs/model.md).
Matrix6 Jacobian(const Vector6& eta);

/// eta_dot = J(eta) nu, without forming J.
Vector6 EtaDot(const Vector6& eta, const Vector6& nu);
/// EtaDot, and J(eta) into `jacobian` from the same sin and cos (a control tick needs
/// both): each the very value EtaDot and Jacobian give.
Vector6 EtaDot(const Vector6& eta, const Vector6& nu, Matrix6& jacobian);

/// Thrust vectoring matrix B(alpha), 6x4 (paper eq. 5). Rows x, y, z, roll, pitch,
/// yaw; columns thrusters 1..4; alpha in rad; width, length in m.
Matrix64 ThrustMatrix(double alpha, double width, double length);

/// C(nu) = [[0, -S(M1 nu1)], [-S(M1 nu1), -S(M2 nu2)]] (A.3), skew-symmetric.
Matrix6 CoriolisMatrix(const VehicleParams& params, const Vector6& nu);

/// D(nu) = diag(d_i |nu_i|) (A.4).
Matrix6 DampingMatrix(const VehicleParams& params, const Vector6& nu);

/// g(eta): restoring force/moment of a CG offset with weight = buoyancy (Fossen).
Vector6 Restoring(const VehicleParams& params, const Vector6& eta);

/// nu_dot = M^-1 (tau - C(nu_r) nu_r - D(nu_r) nu_r - g(eta)) + nu_c_dot.
/// tau: body-frame thrust force/moment (B f). The disturbance wrench is added to
/// tau; with a current, nu_r = nu - nu_c and nu_c_dot = [v_c_b x omega; 0].
Vector6 Acceleration(const VehicleParams& params, const Disturbance& disturbance,
                     const Vector6& eta, const Vector6& nu, const Vector6& tau);

/// Kinetic energy 0.5 nu^T M nu, J.
double KineticEnergy(const VehicleParams& params, const Vector6& nu);

namespace detail {

/// The plant's right-hand side at one RK4 stage: eta_dot = J(eta) nu and nu_dot as
/// Acceleration with tau_ext = B f + the disturbance's body wrench. Evaluates the
/// sin/cos of the Euler angles once for the kinematics, g(eta) and the current; the
/// same pieces and arithmetic as EtaDot, Restoring and Acceleration.
void VehicleRates(const VehicleParams& params, const Vector3& current_ned, const Vector6& eta,
                  const Vector6& nu, const Vector6& tau_ext, Vector6& eta_dot, Vector6& nu_dot);

}  // namespace detail

}  // namespace tturt
