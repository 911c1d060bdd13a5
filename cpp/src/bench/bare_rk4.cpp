// The scalar limit of the plant's RK4, for the benchmark: the same rigid body and
// hydrodynamics as the Plant (diagonal M, Fossen's C(nu), quadratic D, J(eta)
// kinematics) under a zero-order-held body force, written as the plainest scalar C++,
// with no servo, thrusters, disturbance, controller or record. tools/benchmark.py
// divides tturt.simulate's steps/s by this loop's.
#include "bare_rk4.hpp"

#include <cmath>
#include <random>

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

// The real-water right-hand side: x = [eta, nu, thrust] (16); writes dx (16).
inline void RatesReal(const double* x, const BareTerms& t, double* dx) {
  const double cphi = std::cos(x[3]), sphi = std::sin(x[3]);
  const double cth = std::cos(x[4]), sth = std::sin(x[4]);
  const double cpsi = std::cos(x[5]), spsi = std::sin(x[5]);
  const double u0 = x[6], v0 = x[7], w0 = x[8], p = x[9], q = x[10], r = x[11];
  // R(eta), row by row; eta_dot = J(eta) nu.
  const double r00 = cpsi * cth, r01 = -spsi * cphi + cpsi * sth * sphi, r02 = spsi * sphi + cpsi * cphi * sth;
  const double r10 = spsi * cth, r11 = cpsi * cphi + sphi * sth * spsi, r12 = -cpsi * sphi + sth * spsi * cphi;
  const double r20 = -sth, r21 = cth * sphi, r22 = cth * cphi;
  dx[0] = r00 * u0 + r01 * v0 + r02 * w0;
  dx[1] = r10 * u0 + r11 * v0 + r12 * w0;
  dx[2] = r20 * u0 + r21 * v0 + r22 * w0;
  const double qs = sphi * q + cphi * r;
  dx[3] = p + qs * sth / cth;
  dx[4] = cphi * q - sphi * r;
  dx[5] = qs / cth;
  // The current in the body frame, R^T v_c, and the velocity relative to the water.
  const double* vc = t.current_ned.data();
  const double c0b = r00 * vc[0] + r10 * vc[1] + r20 * vc[2];
  const double c1b = r01 * vc[0] + r11 * vc[1] + r21 * vc[2];
  const double c2b = r02 * vc[0] + r12 * vc[1] + r22 * vc[2];
  const double u = u0 - c0b, v = v0 - c1b, w = w0 - c2b;
  // The wrench of the lagged thrust.
  double tau[6];
  for (int i = 0; i < 6; ++i) {
    tau[i] = 0.0;
    for (int k = 0; k < 4; ++k) tau[i] += t.b(i, k) * x[12 + k];
  }
  const double a0 = kMass[0] * u, a1 = kMass[1] * v, a2 = kMass[2] * w;
  const double b0 = kMass[3] * p, b1 = kMass[4] * q, b2 = kMass[5] * r;
  const double c0 = -(a1 * r - a2 * q), c1 = -(a2 * p - a0 * r), c2 = -(a0 * q - a1 * p);
  const double c3 = -(a1 * w - a2 * v) - (b1 * r - b2 * q);
  const double c4 = -(a2 * u - a0 * w) - (b2 * p - b0 * r);
  const double c5 = -(a0 * v - a1 * u) - (b0 * q - b1 * p);
  // g(eta): the moments of weight = buoyancy with the CG at r_g.
  const double xg = t.cg_offset(0) * t.weight, yg = t.cg_offset(1) * t.weight, zg = t.cg_offset(2) * t.weight;
  const double g3 = -yg * cth * cphi + zg * cth * sphi, g4 = zg * sth + xg * cth * cphi, g5 = -xg * cth * sphi - yg * sth;
  dx[6] = (tau[0] - c0 - kDamping[0] * std::abs(u) * u) / kMass[0] + (c1b * r - c2b * q);
  dx[7] = (tau[1] - c1 - kDamping[1] * std::abs(v) * v) / kMass[1] + (c2b * p - c0b * r);
  dx[8] = (tau[2] - c2 - kDamping[2] * std::abs(w) * w) / kMass[2] + (c0b * q - c1b * p);
  dx[9] = (tau[3] - c3 - kDamping[3] * std::abs(p) * p - g3) / kMass[3];
  dx[10] = (tau[4] - c4 - kDamping[4] * std::abs(q) * q - g4) / kMass[4];
  dx[11] = (tau[5] - c5 - kDamping[5] * std::abs(r) * r - g5) / kMass[5];
  for (int k = 0; k < 4; ++k) dx[12 + k] = (t.f_cmd(k) - x[12 + k]) / t.time_constant;
}

}  // namespace

BareState BareRk4Real(const BareState& start, Vector4& thrust, const BareTerms& terms, double h, std::int64_t steps) {
  double x[16];
  for (int i = 0; i < 6; ++i) {
    x[i] = start.eta(i);
    x[6 + i] = start.nu(i);
  }
  for (int k = 0; k < 4; ++k) x[12 + k] = thrust(k);
  std::mt19937_64 rng(terms.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  double noise = 0.0;  // the draws' sum: kept, so that they are made
  double k1[16], k2[16], k3[16], k4[16], y[16];
  const double hh = 0.5 * h, w = h / 6.0;
  for (std::int64_t n = 0; n < steps; ++n) {
    if (terms.noise_every > 0 && n % terms.noise_every == 0)
      for (int i = 0; i < 12; ++i) noise += normal(rng);
    RatesReal(x, terms, k1);
    for (int i = 0; i < 16; ++i) y[i] = x[i] + hh * k1[i];
    RatesReal(y, terms, k2);
    for (int i = 0; i < 16; ++i) y[i] = x[i] + hh * k2[i];
    RatesReal(y, terms, k3);
    for (int i = 0; i < 16; ++i) y[i] = x[i] + h * k3[i];
    RatesReal(y, terms, k4);
    for (int i = 0; i < 16; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  BareState end;
  for (int i = 0; i < 6; ++i) {
    end.eta(i) = x[i];
    end.nu(i) = x[6 + i];
  }
  for (int k = 0; k < 4; ++k) thrust(k) = x[12 + k];
  // The noise enters nothing: its sum is only made observable (1e-300 of it).
  end.eta(0) += noise * 1e-300;
  return end;
}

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
