// The vehicle model's hot pieces, one implementation shared by vehicle.cpp (the public
// functions) and plant.cpp (the RK4 step), inline so that the plant's step compiles into
// one loop without calls. Private to the core: no API.
#pragma once

#include <Eigen/Geometry>  // cross
#include <cmath>
#include <type_traits>

#include "sincos.hpp"
#include "tturt/vehicle.hpp"

// The plant's RK4 step must compile into its caller's loop, stages and all: left out of
// line (GCC 12 -O3 does), with its 12-element loops vectorised, a step took 189 ns
// against 149 ns inlined (156 ns with -fno-tree-vectorize), most likely packed loads
// of values just stored one at a time waiting for the stores (TTURT_ALWAYS_INLINE: sincos.hpp).

namespace tturt::detail {

// sin and cos, abs and masks of the number type (below: double; packs.hpp: the lanes).
template <class T>
struct Math;

// sin and cos of the three Euler angles of eta (T: double, or a pack of lanes). Kept
// together: GCC pairs the products of neighbouring fields into packed multiplies.
template <class T>
struct Trig {
  T cphi, sphi, cth, sth, cpsi, spsi;
};
using EulerTrig = Trig<double>;

// The three angles' sin and cos: for the scalar plant on one pack (sincos.hpp's SinCos3),
// for lanes angle by angle; the same values either way.
template <class T>
TTURT_ALWAYS_INLINE void EulerTrigOf(T phi, T theta, T psi, Trig<T>& c) {
  if constexpr (std::is_same_v<T, double>) {
    double s[3], co[3];
    SinCos3(phi, theta, psi, s, co);
    c.sphi = s[0];
    c.cphi = co[0];
    c.sth = s[1];
    c.cth = co[1];
    c.spsi = s[2];
    c.cpsi = co[2];
  } else {
    Math<T>::SinCos(phi, c.sphi, c.cphi);
    Math<T>::SinCos(theta, c.sth, c.cth);
    Math<T>::SinCos(psi, c.spsi, c.cpsi);
  }
}

TTURT_ALWAYS_INLINE EulerTrig TrigOf(double phi, double theta, double psi) {
  EulerTrig c;
  EulerTrigOf(phi, theta, psi, c);
  return c;
}

inline EulerTrig TrigOf(const Vector6& eta) { return TrigOf(eta(kRoll), eta(kPitch), eta(kYaw)); }

// The pieces of the model that need the Euler angles' sin/cos, taking them precomputed,
// so that one RK4 stage evaluates each sin/cos once (VehicleRates, the plant's step)
// while the public functions of vehicle.hpp keep their signatures. Same arithmetic
// either way.

inline Matrix3 RotationOf(const EulerTrig& c) {
  const double cphi = c.cphi, sphi = c.sphi, cth = c.cth, sth = c.sth, cpsi = c.cpsi, spsi = c.spsi;
  Matrix3 r;
  r << cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth,  //
      spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi,   //
      -sth, cth * sphi, cth * cphi;
  return r;
}

// eta_dot = J(eta) nu written out (nu: 6, d: 6): on the RK4 hot path, four times a step.
template <class T>
TTURT_ALWAYS_INLINE void EtaDotOf(const Trig<T>& c, const T* nu, T* d) {
  const T cphi = c.cphi, sphi = c.sphi, cth = c.cth, sth = c.sth, cpsi = c.cpsi, spsi = c.spsi;
  const T u = nu[0], v = nu[1], w = nu[2], p = nu[3], q = nu[4], r = nu[5];
  d[0] = cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v + (spsi * sphi + cpsi * cphi * sth) * w;
  d[1] = spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (-cpsi * sphi + sth * spsi * cphi) * w;
  d[2] = -sth * u + cth * sphi * v + cth * cphi * w;
  const T qs = sphi * q + cphi * r;  // shared by the roll and yaw rates
  d[3] = p + qs * sth / cth;
  d[4] = cphi * q - sphi * r;
  d[5] = qs / cth;
}

inline Vector6 EtaDotOf(const EulerTrig& c, const Vector6& nu) {
  Vector6 d;
  EtaDotOf(c, nu.data(), d.data());
  return d;
}

// B(alpha) (6 x 4, column-major) into b: the scalar plant's three times a step of a move
// with the thrust on, the lagged lanes' from their angles on the packs.
template <class T>
TTURT_ALWAYS_INLINE void ThrustEntries(T alpha, T width, T length, T* b) {
  T c, s;
  Math<T>::SinCos(alpha, s, c);
  const T ch = c / std::sqrt(2.0);
  const T sw = width * s / 2.0, sl = length * s / 2.0;
  const T cy = (width + length) * c / (2.0 * std::sqrt(2.0));
  const T col0[6] = {ch, ch, -s, sw, sl, cy};
  const T col1[6] = {ch, -ch, -s, -sw, sl, -cy};
  const T col2[6] = {ch, ch, -s, -sw, -sl, -cy};
  const T col3[6] = {ch, -ch, -s, sw, -sl, cy};
  for (int i = 0; i < 6; ++i) {
    b[i] = col0[i];
    b[6 + i] = col1[i];
    b[12 + i] = col2[i];
    b[18 + i] = col3[i];
  }
}

TTURT_ALWAYS_INLINE void ThrustMatrixInto(double alpha, double width, double length, Matrix64& b) {
  ThrustEntries(alpha, width, length, b.data());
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

inline bool HasCgOffset(const VehicleParams& params) { return !params.cg_offset.isZero(0.0); }
inline bool HasCurrent(const Vector3& current_ned) { return !current_ned.isZero(0.0); }

// --- The plant's right-hand side, generic over the number type -----------------------
// T is double for the scalar plant, or a SIMD pack of lanes for the batched engine
// (batch.cpp), one run per lane: one implementation of the model's arithmetic, so that
// every lane computes exactly what the scalar plant does. Math<T> gives sin and cos, abs and a mask;
// every other operation is +, -, *, / in the order written, which IEEE fixes to the bit
// without fused multiply-add (the core is built without it).

template <>
struct Math<double> {
  /// sin x and cos x (sincos.hpp, the lanes' arithmetic).
  static TTURT_ALWAYS_INLINE void SinCos(double x, double& sin, double& cos) { detail::SinCos(x, sin, cos); }
  static double Abs(double x) { return std::abs(x); }
  using Mask = bool;
  static double Keep(bool keep, double x) { return keep ? x : 0.0; }
};

// The per-run constants the rates read: per lane for a pack; for the scalar plant the
// vehicle's own arrays, read where they are needed (copied into the step's frame, GCC
// keeps them in registers across the twelve sincos calls and spills them: 8 % slower).
template <class T>
struct RateTerms {
  T mass[6], damping[6];
  T weight_cg[3];  ///< cg_offset * dry_mass * gravity, N m
  T current[3];    ///< the current, NED, m/s
};
template <>
struct RateTerms<double> {
  const double* mass;
  const double* damping;
  const double* weight_cg;
  const double* current;
};

// The scalar plant's terms: weight_cg (3) is the caller's storage, filled here.
inline RateTerms<double> RateTermsOf(const VehicleParams& v, const Vector3& current_ned, double* weight_cg) {
  const double weight = v.dry_mass * v.gravity;
  for (int i = 0; i < 3; ++i) weight_cg[i] = v.cg_offset(i) * weight;
  return RateTerms<double>{v.mass.data(), v.quadratic_damping.data(), weight_cg, current_ned.data()};
}

// nu_dot = M^-1 (tau_ext - C(nu_r) nu_r - D(nu_r) nu_r - g(eta)) + nu_c_dot (nu, tau_ext,
// nu_dot: 6), tau_ext = B f + body wrench, with the Euler angles' sin/cos given. kCg: a CG
// offset (g(eta) != 0); kCurrent: an ocean current (nu_r = nu - [R^T v_c; 0]); the trig is
// read only with either. C(nu_r) nu_r and D(nu_r) nu_r without forming the matrices.
template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void AccelerationOf(const RateTerms<T>& k, const Trig<T>& trig, const T* nu, const T* tau_ext,
                                        T* nu_dot) {
  const T cphi = trig.cphi, sphi = trig.sphi, cth = trig.cth, sth = trig.sth, cpsi = trig.cpsi, spsi = trig.spsi;
  T u = nu[0], v = nu[1], w = nu[2];
  const T p = nu[3], q = nu[4], r = nu[5];
  T vc_dot0{}, vc_dot1{}, vc_dot2{};
  if constexpr (kCurrent) {
    // v_c in the body frame, R^T v_c (R: RotationOf's entries).
    const T r00 = cpsi * cth, r01 = -spsi * cphi + cpsi * sth * sphi, r02 = spsi * sphi + cpsi * cphi * sth;
    const T r10 = spsi * cth, r11 = cpsi * cphi + sphi * sth * spsi, r12 = -cpsi * sphi + sth * spsi * cphi;
    const T r20 = -sth, r21 = cth * sphi, r22 = cth * cphi;
    const T* c = k.current;
    const T vc0 = r00 * c[0] + r10 * c[1] + r20 * c[2];
    const T vc1 = r01 * c[0] + r11 * c[1] + r21 * c[2];
    const T vc2 = r02 * c[0] + r12 * c[1] + r22 * c[2];
    u -= vc0;
    v -= vc1;
    w -= vc2;
    // d/dt (R^T v_c) = -omega x (R^T v_c) = (R^T v_c) x omega for a constant current.
    vc_dot0 = vc1 * r - vc2 * q;
    vc_dot1 = vc2 * p - vc0 * r;
    vc_dot2 = vc0 * q - vc1 * p;
  }
  const T* m = k.mass;
  const T* d = k.damping;
  // a = M1 nu_r1, b = M2 nu_r2; C(nu_r) nu_r = [-a x nu_r2; -a x nu_r1 - b x nu_r2].
  const T a0 = m[0] * u, a1 = m[1] * v, a2 = m[2] * w;
  const T b0 = m[3] * p, b1 = m[4] * q, b2 = m[5] * r;
  const T c0 = -(a1 * r - a2 * q), c1 = -(a2 * p - a0 * r), c2 = -(a0 * q - a1 * p);
  const T c3 = -(a1 * w - a2 * v) - (b1 * r - b2 * q);
  const T c4 = -(a2 * u - a0 * w) - (b2 * p - b0 * r);
  const T c5 = -(a0 * v - a1 * u) - (b0 * q - b1 * p);
  T rhs3 = tau_ext[3] - c3 - d[3] * Math<T>::Abs(p) * p;
  T rhs4 = tau_ext[4] - c4 - d[4] * Math<T>::Abs(q) * q;
  T rhs5 = tau_ext[5] - c5 - d[5] * Math<T>::Abs(r) * r;
  if constexpr (kCg) {  // g(eta) is zero otherwise (RestoringMomentOf's arithmetic)
    const T xg = k.weight_cg[0], yg = k.weight_cg[1], zg = k.weight_cg[2];
    rhs3 -= -yg * cth * cphi + zg * cth * sphi;
    rhs4 -= zg * sth + xg * cth * cphi;
    rhs5 -= -xg * cth * sphi - yg * sth;
  }
  nu_dot[0] = (tau_ext[0] - c0 - d[0] * Math<T>::Abs(u) * u) / m[0];
  nu_dot[1] = (tau_ext[1] - c1 - d[1] * Math<T>::Abs(v) * v) / m[1];
  nu_dot[2] = (tau_ext[2] - c2 - d[2] * Math<T>::Abs(w) * w) / m[2];
  nu_dot[3] = rhs3 / m[3];
  nu_dot[4] = rhs4 / m[4];
  nu_dot[5] = rhs5 / m[5];
  if constexpr (kCurrent) {
    nu_dot[0] += vc_dot0;
    nu_dot[1] += vc_dot1;
    nu_dot[2] += vc_dot2;
  }
}

template <bool kCg, bool kCurrent>
TTURT_ALWAYS_INLINE void AccelerationOf(const VehicleParams& params, const Vector3& current_ned, const EulerTrig& c,
                                        const double* nu, const double* tau_ext, double* nu_dot) {
  double weight_cg[3];
  AccelerationOf<kCg, kCurrent>(RateTermsOf(params, current_ned, weight_cg), c, nu, tau_ext, nu_dot);
}

// The plant's right-hand side: x = [eta; nu] (12) and the held wrench tau_ext (6) -> dx =
// [eta_dot; nu_dot] (12). Each sin/cos once per call.
template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void StateRates(const RateTerms<T>& k, const T* x, const T* tau_ext, T* dx) {
  Trig<T> c;
  EulerTrigOf(x[kRoll], x[kPitch], x[kYaw], c);
  EtaDotOf(c, x + 6, dx);
  AccelerationOf<kCg, kCurrent>(k, c, x + 6, tau_ext, dx + 6);
}

// Calls fn(cg, current) with the run-time flags as std::bool_constant, for the
// templates above.
template <class Fn>
inline void DispatchModel(bool cg, bool current, const Fn& fn) {
  if (cg) {
    if (current) fn(std::true_type{}, std::true_type{});
    else fn(std::true_type{}, std::false_type{});
  } else {
    if (current) fn(std::false_type{}, std::true_type{});
    else fn(std::false_type{}, std::false_type{});
  }
}

}  // namespace tturt::detail
