// sin and cos of one argument, the plant's own, generic over the number type: the scalar
// plant evaluates it on doubles and the batched engine on packs of lanes, with the same
// operations in the same order, so that a lane is the scalar plant to the bit (libm's
// sincos has no vector form with that property). Accurate to about an ulp (the tests
// measure it against long double). Private to the core.
//
// Cody-Waite reduction by pi/2 in three parts (the first two of 33 bits, so that k times
// either is exact for |k| < 2^20), then the Taylor series of sin and cos on |r| <= pi/4 up
// to r^17 and r^16 (the first left-out terms are below 1e-19), then the quadrant k mod 4
// by bit selects and sign flips. Beyond kSinCosReduced (far past any angle of a run that
// has not diverged) and for infinities, libm's values, lane by lane.
#pragma once


#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__GNUC__)
#define TTURT_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define TTURT_ALWAYS_INLINE inline
#endif

namespace tturt::detail {

// |x| up to which the reduction keeps 2 ulp (about 160 turns; at 1e4 rad the last
// rounding steps give 2.3 ulp).
inline constexpr double kSinCosReduced = 1.0e3;

inline constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
inline constexpr double kPiHalf1 = 0x1.921fb54400000p+0;   // pi/2 = kPiHalf1 + kPiHalf2 + kPiHalf3
inline constexpr double kPiHalf2 = 0x1.0b4611a600000p-34;  // to 1e-37
inline constexpr double kPiHalf3 = 0x1.3198a2e037073p-69;
inline constexpr double kRoundMagic = 0x1.8p52;  // x + 1.5 2^52 - 1.5 2^52 rounds x to an integer

// The series' coefficients: sin r = r + r z (kS[0] + kS[1] z + ...), cos r = 1 - z/2 + z^2
// (kC[0] + kC[1] z + ...), z = r^2.
inline constexpr double kS[8] = {-1.0 / 6.0,           1.0 / 120.0,          -1.0 / 5040.0,
                                 1.0 / 362880.0,       -1.0 / 39916800.0,    1.0 / 6227020800.0,
                                 -1.0 / 1307674368000.0, 1.0 / 355687428096000.0};
inline constexpr double kC[7] = {1.0 / 24.0,          -1.0 / 720.0,          1.0 / 40320.0,      -1.0 / 3628800.0,
                                 1.0 / 479001600.0,   -1.0 / 87178291200.0,  1.0 / 20922789888000.0};

// Bits<T>: the unsigned integer type of T's bits, and the casts both ways. The packs'
// traits live beside the packs (batch.cpp).
template <class T>
struct SinCosBits;
template <>
struct SinCosBits<double> {
  using Int = std::uint64_t;
  static Int ToInt(double x) {
    Int i;
    std::memcpy(&i, &x, sizeof i);
    return i;
  }
  static double ToReal(Int i) {
    double x;
    std::memcpy(&x, &i, sizeof x);
    return x;
  }
};

// Packs of W doubles (GCC/clang vector extensions), the batched engine's lanes
// (packs.hpp) and the scalar plant's three Euler angles at once; their comparison masks
// and bits. Plain typedefs (not a template) so that every compiler takes the size.
typedef double V2 __attribute__((vector_size(16)));
typedef double V4 __attribute__((vector_size(32)));
typedef double V8 __attribute__((vector_size(64)));
typedef long long M2 __attribute__((vector_size(16)));
typedef long long M4 __attribute__((vector_size(32)));
typedef long long M8 __attribute__((vector_size(64)));
typedef unsigned long long U2 __attribute__((vector_size(16)));
typedef unsigned long long U4 __attribute__((vector_size(32)));
typedef unsigned long long U8 __attribute__((vector_size(64)));

template <class V, class U>
struct PackBits {
  using Int = U;
  static TTURT_ALWAYS_INLINE U ToInt(V x) { return (U)x; }
  static TTURT_ALWAYS_INLINE V ToReal(U i) { return (V)i; }
};
template <>
struct SinCosBits<V2> : PackBits<V2, U2> {};
template <>
struct SinCosBits<V4> : PackBits<V4, U4> {};
template <>
struct SinCosBits<V8> : PackBits<V8, U8> {};

// sin x and cos x for |x| <= kSinCosReduced (NaN in, NaN out).
template <class T>
TTURT_ALWAYS_INLINE void SinCosReduced(T x, T& sin, T& cos) {
  using Bits = SinCosBits<T>;
  using Int = typename Bits::Int;
  // On |x|, sin taking x's sign back: odd and even to the bit, sin(-0) = -0.
  constexpr std::uint64_t sign_bit = std::uint64_t{1} << 63;
  const Int x_sign = Bits::ToInt(x) & sign_bit;
  const T ax = Bits::ToReal(Bits::ToInt(x) & ~sign_bit);
  const T q = ax * kTwoOverPi + kRoundMagic;
  const Int n = Bits::ToInt(q);  // its low bits are k's: the quadrant is n mod 4
  const T k = q - kRoundMagic;
  // In this order each subtraction but the last is exact: r keeps its bits next to a zero.
  const T r = ((ax - k * kPiHalf1) - k * kPiHalf2) - k * kPiHalf3;
  // Estrin's scheme (pairs, then pairs of pairs): a fifth of Horner's latency, which the
  // scalar plant waits for.
  const T z = r * r, z2 = z * z, z4 = z2 * z2;
  const T ps = ((kS[0] + z * kS[1]) + z2 * (kS[2] + z * kS[3])) + z4 * ((kS[4] + z * kS[5]) + z2 * (kS[6] + z * kS[7]));
  const T pc = ((kC[0] + z * kC[1]) + z2 * (kC[2] + z * kC[3])) + z4 * ((kC[4] + z * kC[5]) + z2 * kC[6]);
  const T sr = r + r * z * ps;
  const T cr = (1.0 - 0.5 * z) + z2 * pc;
  // Quadrant 1 swaps sin and cos and negates the cos, 2 negates both, 3 swaps and negates the sin.
  const Int swap = -(n & 1u);
  const Int sin_sign = ((n & 2u) << 62) ^ x_sign;
  const Int cos_sign = ((n + 1u) & 2u) << 62;
  const Int si = Bits::ToInt(sr), ci = Bits::ToInt(cr);
  sin = Bits::ToReal(((si & ~swap) | (ci & swap)) ^ sin_sign);
  cos = Bits::ToReal(((ci & ~swap) | (si & swap)) ^ cos_sign);
}

/// sin x and cos x as the plant computes them, for every double.
TTURT_ALWAYS_INLINE void SinCos(double x, double& sin, double& cos) {
  if (std::abs(x) > kSinCosReduced) {  // large or infinite; a NaN takes the reduced path
    sin = std::sin(x);
    cos = std::cos(x);
    return;
  }
  SinCosReduced(x, sin, cos);
}

/// sin and cos of every lane of a pack of W, each SinCos's to the bit: the reduced
/// arithmetic on the pack, or lane by lane where a lane is beyond its range.
template <int W, class V>
TTURT_ALWAYS_INLINE void SinCosPack(V x, V& sin, V& cos) {
  bool any_far = false;
  for (int l = 0; l < W; ++l) any_far |= std::abs(x[l]) > kSinCosReduced;
  if (__builtin_expect(any_far, 0)) {
    V s = {}, c = {};
    for (int l = 0; l < W; ++l) {
      double sl, cl;  // (clang binds no reference to a vector element)
      SinCos(x[l], sl, cl);
      s[l] = sl;
      c[l] = cl;
    }
    sin = s;
    cos = c;
    return;
  }
  SinCosReduced(x, sin, cos);
}

/// sin and cos of a, b and c on one pack (the scalar plant's Euler angles; with SSE2 two
/// packed operations do the work of three scalar ones).
TTURT_ALWAYS_INLINE void SinCos3(double a, double b, double c, double* sin, double* cos) {
  V4 s, co;
  SinCosPack<4>(V4{a, b, c, 0.0}, s, co);
  for (int i = 0; i < 3; ++i) {
    sin[i] = s[i];
    cos[i] = co[i];
  }
}

}  // namespace tturt::detail
