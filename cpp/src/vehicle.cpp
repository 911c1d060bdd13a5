#include "tturt/vehicle.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "validate.hpp"

namespace tturt {

using detail::RequireFinite;
using detail::RequireNonNegative;
using detail::RequirePositive;

void VehicleParams::Validate() const {
  RequirePositive("mass", mass);
  RequireNonNegative("quadratic_damping", quadratic_damping);
  RequirePositive("width", width);
  RequirePositive("length", length);
  RequirePositive("dry_mass", dry_mass);
  RequireNonNegative("gravity", gravity);
  RequireFinite("cg_offset", cg_offset);
}

void Disturbance::Validate() const {
  RequireFinite("body_wrench", body_wrench);
  RequireFinite("current_ned", current_ned);
}

namespace {

// Skew-symmetric S(a) with S(a) b = a x b.
Matrix3 Skew(const Vector3& a) {
  Matrix3 s;
  s << 0.0, -a(2), a(1),  //
      a(2), 0.0, -a(0),   //
      -a(1), a(0), 0.0;
  return s;
}

}  // namespace

namespace {

// sin and cos of the three Euler angles of eta.
struct EulerTrig {
  double cphi, sphi, cth, sth, cpsi, spsi;
};

inline EulerTrig TrigOf(const Vector6& eta) {
  EulerTrig c;
  c.cphi = std::cos(eta(kRoll));
  c.sphi = std::sin(eta(kRoll));
  c.cth = std::cos(eta(kPitch));
  c.sth = std::sin(eta(kPitch));
  c.cpsi = std::cos(eta(kYaw));
  c.spsi = std::sin(eta(kYaw));
  return c;
}

// The pieces of the model that need the Euler angles' sin/cos, taking them precomputed,
// so that one RK4 stage evaluates each sin/cos once (detail::VehicleRates) while the
// public functions below keep their signatures. Same arithmetic either way.

Matrix3 RotationOf(const EulerTrig& c) {
  const double cphi = c.cphi, sphi = c.sphi, cth = c.cth, sth = c.sth, cpsi = c.cpsi, spsi = c.spsi;
  Matrix3 r;
  r << cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,  //
      spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,   //
      -sth, cth * sphi, cth * cphi;
  return r;
}

// eta_dot = J(eta) nu written out: on the RK4 hot path, four times a step.
inline Vector6 EtaDotOf(const EulerTrig& c, const Vector6& nu) {
  const double cphi = c.cphi, sphi = c.sphi, cth = c.cth, sth = c.sth, cpsi = c.cpsi, spsi = c.spsi;
  const double u = nu(0), v = nu(1), w = nu(2), p = nu(3), q = nu(4), r = nu(5);
  Vector6 d;
  d(0) = cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v + (spsi * sphi + cpsi * cphi * sth) * w;
  d(1) = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (-cpsi * sphi + sth * spsi * cphi) * w;
  d(2) = -sth * u + cth * sphi * v + cth * cphi * w;
  const double qs = sphi * q + cphi * r;  // shared by the roll and yaw rates
  d(3) = p + qs * sth / cth;
  d(4) = cphi * q - sphi * r;
  d(5) = qs / cth;
  return d;
}

// The moment part of g(eta) (its force part is zero: weight = buoyancy). Uses phi, theta.
inline Vector3 RestoringMomentOf(const VehicleParams& params, const EulerTrig& c) {
  const double weight = params.dry_mass * params.gravity;
  const double xg = params.cg_offset(0) * weight, yg = params.cg_offset(1) * weight,
               zg = params.cg_offset(2) * weight;
  const double cphi = c.cphi, sphi = c.sphi, cth = c.cth, sth = c.sth;
  Vector3 g;
  g(0) = -yg * cth * cphi + zg * cth * sphi;
  g(1) = zg * sth + xg * cth * cphi;
  g(2) = -xg * cth * sphi - yg * sth;
  return g;
}

bool HasCgOffset(const VehicleParams& params) { return !params.cg_offset.isZero(0.0); }
bool HasCurrent(const Vector3& current_ned) { return !current_ned.isZero(0.0); }

// nu_dot for tau_ext = tau + body wrench; trig is read only with a CG offset or a current.
inline Vector6 AccelerationOf(const VehicleParams& params, const Vector3& current_ned, const EulerTrig& c,
                              bool cg, bool current, const Vector6& nu, const Vector6& tau_ext) {
  Vector6 nu_r = nu;
  Vector3 nu_c_dot;
  if (current) {
    const Vector3 v_c_body = RotationOf(c).transpose() * current_ned;
    nu_r.head<3>() -= v_c_body;
    // d/dt (R^T v_c) = -omega x (R^T v_c) for a current constant in the earth frame.
    nu_c_dot = v_c_body.cross(nu.tail<3>());
  }
  // C(nu_r) nu_r and D(nu_r) nu_r without forming the matrices (hot path).
  const Vector3 a = params.mass.head<3>().cwiseProduct(nu_r.head<3>());
  const Vector3 b = params.mass.tail<3>().cwiseProduct(nu_r.tail<3>());
  Vector6 c_nu;
  c_nu.head<3>() = -a.cross(nu_r.tail<3>());
  c_nu.tail<3>() = -a.cross(nu_r.head<3>()) - b.cross(nu_r.tail<3>());
  const Vector6 d_nu = params.quadratic_damping.cwiseProduct(nu_r.cwiseAbs()).cwiseProduct(nu_r);
  Vector6 rhs = tau_ext - c_nu - d_nu;
  if (cg) rhs.tail<3>() -= RestoringMomentOf(params, c);  // g(eta) is zero otherwise
  Vector6 nu_dot = rhs.cwiseQuotient(params.mass);
  if (current) nu_dot.head<3>() += nu_c_dot;
  return nu_dot;
}

}  // namespace

void detail::VehicleRates(const VehicleParams& params, const Vector3& current_ned, const Vector6& eta,
                          const Vector6& nu, const Vector6& tau_ext, Vector6& eta_dot, Vector6& nu_dot) {
  const EulerTrig c = TrigOf(eta);  // once for the kinematics, g(eta) and the current
  eta_dot = EtaDotOf(c, nu);
  nu_dot = AccelerationOf(params, current_ned, c, HasCgOffset(params), HasCurrent(current_ned), nu, tau_ext);
}

Matrix3 Rotation(const Vector6& eta) { return RotationOf(TrigOf(eta)); }

Matrix3 AngularTransform(const Vector6& eta) {
  const double cphi = std::cos(eta(kRoll)), sphi = std::sin(eta(kRoll));
  const double cth = std::cos(eta(kPitch)), tth = std::tan(eta(kPitch));
  Matrix3 t;
  t << 1.0, sphi * tth, cphi * tth,  //
      0.0, cphi, -sphi,              //
      0.0, sphi / cth, cphi / cth;
  return t;
}

Matrix6 Jacobian(const Vector6& eta) {
  Matrix6 j = Matrix6::Zero();
  j.topLeftCorner<3, 3>() = Rotation(eta);
  j.bottomRightCorner<3, 3>() = AngularTransform(eta);
  return j;
}

Vector6 EtaDot(const Vector6& eta, const Vector6& nu) { return EtaDotOf(TrigOf(eta), nu); }

Matrix64 ThrustMatrix(double alpha, double width, double length) {
  const double c = std::cos(alpha), s = std::sin(alpha);
  const double ch = c / std::sqrt(2.0);
  const double sw = width * s / 2.0, sl = length * s / 2.0;
  const double cy = (width + length) * c / (2.0 * std::sqrt(2.0));
  Matrix64 b;
  b << ch, ch, ch, ch,      //
      ch, -ch, ch, -ch,     //
      -s, -s, -s, -s,       //
      sw, -sw, -sw, sw,     //
      sl, sl, -sl, -sl,     //
      cy, -cy, -cy, cy;
  return b;
}

Matrix6 CoriolisMatrix(const VehicleParams& params, const Vector6& nu) {
  const Vector3 a = params.mass.head<3>().cwiseProduct(nu.head<3>());
  const Vector3 b = params.mass.tail<3>().cwiseProduct(nu.tail<3>());
  Matrix6 c = Matrix6::Zero();
  c.topRightCorner<3, 3>() = -Skew(a);
  c.bottomLeftCorner<3, 3>() = -Skew(a);
  c.bottomRightCorner<3, 3>() = -Skew(b);
  return c;
}

Matrix6 DampingMatrix(const VehicleParams& params, const Vector6& nu) {
  return params.quadratic_damping.cwiseProduct(nu.cwiseAbs()).asDiagonal();
}

Vector6 Restoring(const VehicleParams& params, const Vector6& eta) {
  Vector6 g = Vector6::Zero();
  if (!HasCgOffset(params)) return g;
  g.tail<3>() = RestoringMomentOf(params, TrigOf(eta));
  return g;
}

Vector6 Acceleration(const VehicleParams& params, const Disturbance& disturbance,
                     const Vector6& eta, const Vector6& nu, const Vector6& tau) {
  const bool cg = HasCgOffset(params), current = HasCurrent(disturbance.current_ned);
  const EulerTrig c = cg || current ? TrigOf(eta) : EulerTrig{};
  return AccelerationOf(params, disturbance.current_ned, c, cg, current, nu, tau + disturbance.body_wrench);
}

double KineticEnergy(const VehicleParams& params, const Vector6& nu) {
  return 0.5 * nu.dot(params.mass.cwiseProduct(nu));
}

}  // namespace tturt
