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

Matrix3 Rotation(const Vector6& eta) {
  const double cphi = std::cos(eta(kRoll)), sphi = std::sin(eta(kRoll));
  const double cth = std::cos(eta(kPitch)), sth = std::sin(eta(kPitch));
  const double cpsi = std::cos(eta(kYaw)), spsi = std::sin(eta(kYaw));
  Matrix3 r;
  r << cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,  //
      spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,   //
      -sth, cth * sphi, cth * cphi;
  return r;
}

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

Vector6 EtaDot(const Vector6& eta, const Vector6& nu) {
  // Written out: this is on the RK4 hot path, four times a step.
  const double cphi = std::cos(eta(kRoll)), sphi = std::sin(eta(kRoll));
  const double cth = std::cos(eta(kPitch)), sth = std::sin(eta(kPitch));
  const double cpsi = std::cos(eta(kYaw)), spsi = std::sin(eta(kYaw));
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
  if (params.cg_offset.isZero(0.0)) return g;
  const double weight = params.dry_mass * params.gravity;
  const double xg = params.cg_offset(0) * weight, yg = params.cg_offset(1) * weight,
               zg = params.cg_offset(2) * weight;
  const double cphi = std::cos(eta(kRoll)), sphi = std::sin(eta(kRoll));
  const double cth = std::cos(eta(kPitch)), sth = std::sin(eta(kPitch));
  g(3) = -yg * cth * cphi + zg * cth * sphi;
  g(4) = zg * sth + xg * cth * cphi;
  g(5) = -xg * cth * sphi - yg * sth;
  return g;
}

Vector6 Acceleration(const VehicleParams& params, const Disturbance& disturbance,
                     const Vector6& eta, const Vector6& nu, const Vector6& tau) {
  Vector6 nu_r = nu;
  Vector6 nu_c_dot = Vector6::Zero();
  if (!disturbance.current_ned.isZero(0.0)) {
    const Vector3 v_c_body = Rotation(eta).transpose() * disturbance.current_ned;
    nu_r.head<3>() -= v_c_body;
    // d/dt (R^T v_c) = -omega x (R^T v_c) for a current constant in the earth frame.
    nu_c_dot.head<3>() = v_c_body.cross(nu.tail<3>());
  }
  // C(nu_r) nu_r and D(nu_r) nu_r without forming the matrices (hot path).
  const Vector3 a = params.mass.head<3>().cwiseProduct(nu_r.head<3>());
  const Vector3 b = params.mass.tail<3>().cwiseProduct(nu_r.tail<3>());
  Vector6 c_nu;
  c_nu.head<3>() = -a.cross(nu_r.tail<3>());
  c_nu.tail<3>() = -a.cross(nu_r.head<3>()) - b.cross(nu_r.tail<3>());
  const Vector6 d_nu = params.quadratic_damping.cwiseProduct(nu_r.cwiseAbs()).cwiseProduct(nu_r);
  const Vector6 rhs = tau + disturbance.body_wrench - c_nu - d_nu - Restoring(params, eta);
  return rhs.cwiseQuotient(params.mass) + nu_c_dot;
}

double KineticEnergy(const VehicleParams& params, const Vector6& nu) {
  return 0.5 * nu.dot(params.mass.cwiseProduct(nu));
}

}  // namespace tturt
