// The scalar limit of the plant's RK4, for the benchmark: the same rigid body and
// hydrodynamics as the Plant (diagonal M, Fossen's C(nu), quadratic D, J(eta)
// kinematics) under a zero-order-held body force, written as the plainest scalar C++,
// with no servo, thrusters, disturbance, controller or record. tools/benchmark.py
// divides tturt.simulate's steps/s by this loop's.
#include "bare_rk4.hpp"

#include <cmath>

namespace tturt {

namespace {

// The default VehicleParams, as compile-time constants.
constexpr double kMass[6] = {96.3, 133.04, 168.57, 4.47, 9.26, 8.1};
constexpr double kDamping[6] = {34.55, 104.4, 146.5, 0.68, 5.34, 3.07};

// x = [eta, nu]; tau: body force/moment. Writes dx.
inline void Rates(const double* x, const double* tau, double* dx) {
  const double cphi = std::cos(x[3]), sphi = std::sin(x[3]);
  const double cth = std::cos(x[4]), sth = std::sin(x[4]);
  const double cpsi = std::cos(x[5]), spsi = std::sin(x[5]);
  const double u = x[6], v = x[7], w = x[8], p = x[9], q = x[10], r = x[11];
  // eta_dot = J(eta) nu.
  dx[0] = cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v + (spsi * sphi + cpsi * cphi * sth) * w;
  dx[1] = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (-cpsi * sphi + sth * spsi * cphi) * w;
  dx[2] = -sth * u + cth * sphi * v + cth * cphi * w;
  const double qs = sphi * q + cphi * r;
  dx[3] = p + qs * sth / cth;
  dx[4] = cphi * q - sphi * r;
  dx[5] = qs / cth;
  // M nu_dot = tau - C(nu) nu - D(nu) nu, with a = M1 nu1, b = M2 nu2:
  // C(nu) nu = [-a x nu2; -a x nu1 - b x nu2].
  const double a0 = kMass[0] * u, a1 = kMass[1] * v, a2 = kMass[2] * w;
  const double b0 = kMass[3] * p, b1 = kMass[4] * q, b2 = kMass[5] * r;
  const double c0 = -(a1 * r - a2 * q), c1 = -(a2 * p - a0 * r), c2 = -(a0 * q - a1 * p);
  const double c3 = -(a1 * w - a2 * v) - (b1 * r - b2 * q);
  const double c4 = -(a2 * u - a0 * w) - (b2 * p - b0 * r);
  const double c5 = -(a0 * v - a1 * u) - (b0 * q - b1 * p);
  dx[6] = (tau[0] - c0 - kDamping[0] * std::abs(u) * u) / kMass[0];
  dx[7] = (tau[1] - c1 - kDamping[1] * std::abs(v) * v) / kMass[1];
  dx[8] = (tau[2] - c2 - kDamping[2] * std::abs(w) * w) / kMass[2];
  dx[9] = (tau[3] - c3 - kDamping[3] * std::abs(p) * p) / kMass[3];
  dx[10] = (tau[4] - c4 - kDamping[4] * std::abs(q) * q) / kMass[4];
  dx[11] = (tau[5] - c5 - kDamping[5] * std::abs(r) * r) / kMass[5];
}

}  // namespace

BareState BareRk4(const BareState& start, const Vector6& tau_body, double h, std::int64_t steps) {
  double x[12], tau[6];
  for (int i = 0; i < 6; ++i) {
    x[i] = start.eta(i);
    x[6 + i] = start.nu(i);
    tau[i] = tau_body(i);
  }
  double k1[12], k2[12], k3[12], k4[12], y[12];
  const double hh = 0.5 * h, w = h / 6.0;
  for (std::int64_t n = 0; n < steps; ++n) {
    Rates(x, tau, k1);
    for (int i = 0; i < 12; ++i) y[i] = x[i] + hh * k1[i];
    Rates(y, tau, k2);
    for (int i = 0; i < 12; ++i) y[i] = x[i] + hh * k2[i];
    Rates(y, tau, k3);
    for (int i = 0; i < 12; ++i) y[i] = x[i] + h * k3[i];
    Rates(y, tau, k4);
    for (int i = 0; i < 12; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  BareState end;
  for (int i = 0; i < 6; ++i) {
    end.eta(i) = x[i];
    end.nu(i) = x[6 + i];
  }
  return end;
}

}  // namespace tturt
