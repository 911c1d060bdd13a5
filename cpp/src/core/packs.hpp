// The batched engine's packs of lanes (sincos.hpp's V2, V4, V8) and their Math, through
// which vehicle_model.hpp computes on lanes what the scalar plant computes on doubles.
// Private to the core (batch.cpp, plant.cpp, and the tests).
#pragma once

#include "vehicle_model.hpp"

namespace tturt {

namespace {

using detail::M2;
using detail::M4;
using detail::M8;
using detail::V2;
using detail::V4;
using detail::V8;

template <int W>
struct PackOf;
template <>
struct PackOf<2> {
  using V = V2;
  using M = M2;
};
template <>
struct PackOf<4> {
  using V = V4;
  using M = M4;
};
template <>
struct PackOf<8> {
  using V = V8;
  using M = M8;
};

}  // namespace

// sin and cos on the packs by sincos.hpp's arithmetic, the scalar plant's (and lane by
// lane by its libm path where a lane's |x| is beyond the reduction's range); abs and Keep
// as bit masks, which is what fabs and the scalar ternary give, signed zeros and NaNs
// alike.
template <int W, class V, class M>
struct PackMath {
  using Mask = M;
  static TTURT_ALWAYS_INLINE void SinCos(V x, V& sin, V& cos) { detail::SinCosPack<W>(x, sin, cos); }
  static TTURT_ALWAYS_INLINE V Abs(V x) { return (V)((M)x & 0x7fffffffffffffffLL); }
  static TTURT_ALWAYS_INLINE V Keep(M keep, V x) { return (V)((M)x & keep); }
};

// Lane l of a pack's rate terms: a plant's (k), as RateTermsOf gives them.
template <class V>
void SetLaneTerms(detail::RateTerms<V>& p, int l, const detail::RateTerms<double>& k) {
  for (int i = 0; i < 6; ++i) {
    p.mass[i][l] = k.mass[i];
    p.damping[i][l] = k.damping[i];
  }
  for (int i = 0; i < 3; ++i) {
    p.weight_cg[i][l] = k.weight_cg[i];
    p.current[i][l] = k.current[i];
  }
}

// Lane l of a pack's rate terms for an idle lane: unit masses, no damping, weight or
// current, so that a zero state under a zero wrench steps to zeros (no NaN, no denormal).
template <class V>
void SetIdleTerms(detail::RateTerms<V>& p, int l) {
  for (int i = 0; i < 6; ++i) {
    p.mass[i][l] = 1.0;
    p.damping[i][l] = 0.0;
  }
  for (int i = 0; i < 3; ++i) p.weight_cg[i][l] = p.current[i][l] = 0.0;
}

template <>
struct detail::Math<V2> : PackMath<2, V2, M2> {};
template <>
struct detail::Math<V4> : PackMath<4, V4, M4> {};
template <>
struct detail::Math<V8> : PackMath<8, V8, M8> {};

}  // namespace tturt

