#include "tturt/vehicle.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "validate.hpp"
#include "vehicle_model.hpp"

namespace tturt {

using detail::RequireFinite;
using detail::RequireNonNegative;
using detail::RequirePositive;
using detail::AccelerationOf;
using detail::EtaDotOf;
using detail::EulerTrig;
using detail::HasCgOffset;
using detail::HasCurrent;
using detail::RestoringMomentOf;
using detail::RotationOf;
using detail::TrigOf;

void VehicleParams::Validate() const {
  RequirePositive("mass", mass);
  RequireNonNegative("quadratic_damping", quadratic_damping);
  RequirePositive("width", width);
  RequirePositive("length", length);
  RequirePositive("dry_mass", dry_mass);
  RequireNonNegative("gravity", gravity);
  RequireFinite("cg_offset", cg_offset);
  detail::Prefixed("thrusters.", [&] { thrusters.Validate(); });
  // The centre of gravity lies within the hull: an offset larger than the vehicle is a
  // typo (centimetres for metres), whichever tool reads it.
  const double size = std::max(length, width);
  for (int i = 0; i < 3; ++i)
    if (std::abs(cg_offset(i)) > size)
      detail::Fail("cg_offset[" + std::to_string(i) + "]", "must be within the vehicle's size (" + detail::Num(size) +
                                                              " m), got " + detail::Num(cg_offset(i)) + " m");
}

void CurrentVariation::Validate() const {
  RequireNonNegative("variation.speed_std", speed_std);
  RequirePositive("variation.speed_time_constant", speed_time_constant);
  RequireNonNegative("variation.direction_std", direction_std);
  RequirePositive("variation.direction_time_constant", direction_time_constant);
  if (direction_std > kPi)
    detail::Fail("variation.direction_std", "must be <= pi rad (180 deg), got " + detail::Num(direction_std));
}

void Disturbance::Validate() const {
  RequireFinite("body_wrench", body_wrench);
  RequireFinite("current_ned", current_ned);
  variation.Validate();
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

void detail::VehicleRates(const VehicleParams& params, const Vector3& current_ned, const Vector6& eta,
                          const Vector6& nu, const Vector6& tau_ext, Vector6& eta_dot, Vector6& nu_dot) {
  double x[12], dx[12];
  for (int i = 0; i < 6; ++i) {
    x[i] = eta(i);
    x[6 + i] = nu(i);
  }
  detail::DispatchModel(HasCgOffset(params), HasCurrent(current_ned), [&](auto cg, auto current) {
    double weight_cg[3];
    detail::StateRates<decltype(cg)::value, decltype(current)::value>(detail::RateTermsOf(params, current_ned, weight_cg), x,
                                                                      tau_ext.data(), dx);
  });
  for (int i = 0; i < 6; ++i) {
    eta_dot(i) = dx[i];
    nu_dot(i) = dx[6 + i];
  }
}

Matrix3 Rotation(const Vector6& eta) { return RotationOf(TrigOf(eta)); }

namespace {

Matrix3 AngularTransformOf(double cphi, double sphi, double cth, double tth) {
  Matrix3 t;
  t << 1.0, sphi * tth, cphi * tth,  //
      0.0, cphi, -sphi,              //
      0.0, sphi / cth, cphi / cth;
  return t;
}

// Into j, block by block: a zeroed Matrix6 returned by value cost a rep stos and a rep
// movs of 288 bytes, each slower than the arithmetic on this host (perf, a control tick).
void JacobianInto(const EulerTrig& c, double tth, Matrix6& j) {
  j.topLeftCorner<3, 3>() = RotationOf(c);
  j.topRightCorner<3, 3>().setZero();
  j.bottomLeftCorner<3, 3>().setZero();
  j.bottomRightCorner<3, 3>() = AngularTransformOf(c.cphi, c.sphi, c.cth, tth);
}

}  // namespace

Matrix3 AngularTransform(const Vector6& eta) {
  const EulerTrig c = TrigOf(eta);  // the sin and cos of Jacobian's (and the plant's)
  return AngularTransformOf(c.cphi, c.sphi, c.cth, std::tan(eta(kPitch)));
}

Matrix6 Jacobian(const Vector6& eta) {
  Matrix6 j;
  JacobianInto(TrigOf(eta), std::tan(eta(kPitch)), j);
  return j;
}

Vector6 EtaDot(const Vector6& eta, const Vector6& nu) { return EtaDotOf(TrigOf(eta), nu); }

Vector6 EtaDot(const Vector6& eta, const Vector6& nu, Matrix6& jacobian) {
  const EulerTrig c = TrigOf(eta);
  JacobianInto(c, std::tan(eta(kPitch)), jacobian);
  return EtaDotOf(c, nu);
}

Matrix64 ThrustMatrix(double alpha, double width, double length) {
  Matrix64 b;
  detail::ThrustMatrixInto(alpha, width, length, b);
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
  const Vector6 tau_ext = tau + disturbance.body_wrench;
  Vector6 nu_dot;
  detail::DispatchModel(cg, current, [&](auto has_cg, auto has_current) {
    AccelerationOf<decltype(has_cg)::value, decltype(has_current)::value>(params, disturbance.current_ned, c,
                                                                          nu.data(), tau_ext.data(), nu_dot.data());
  });
  return nu_dot;
}

double KineticEnergy(const VehicleParams& params, const Vector6& nu) {
  return 0.5 * nu.dot(params.mass.cwiseProduct(nu));
}

}  // namespace tturt
