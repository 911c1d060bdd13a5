// The plant's RK4 step, generic over the number type as the rates are
// (vehicle_model.hpp): the scalar Plant runs it on doubles, the batched engine on SIMD
// packs of lanes, so that each lane is the scalar plant to the bit. Private to the core.
#pragma once

#include <type_traits>

#include "vehicle_model.hpp"

namespace tturt::detail {

// One RK4 step of x = [eta; nu] (12): the wrench tau0 (6) at t, taum at t + h/2 and tau1
// at t + h, held over each stage.
template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void Rk4Step(const RateTerms<T>& k, const T* tau0, const T* taum, const T* tau1, double h,
                                 T* x) {
  T k1[12], k2[12], k3[12], k4[12], y[12];
  StateRates<kCg, kCurrent>(k, x, tau0, k1);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  StateRates<kCg, kCurrent>(k, y, taum, k2);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  StateRates<kCg, kCurrent>(k, y, taum, k3);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + h * k3[i];
  StateRates<kCg, kCurrent>(k, y, tau1, k4);
  const double w = h / 6.0;
  for (int i = 0; i < 12; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

// What a lagged step holds besides the rates' terms: the thrust command (N), which
// thrusters give thrust (Math<T>::Mask: true, or all bits set, where one does), the body
// wrench (N, N m) and the lag's time constant (s).
template <class T>
struct LagTerms {
  T f_cmd[4];
  typename Math<T>::Mask works[4];
  T wrench[6];
  T time_constant;
};

// One stage of the lagged step: the wrench B f + body wrench of the stage's thrust ts
// (4; b: B(alpha), 6 x 4 column-major), the rates k, and the thrust's rate kt.
template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void LaggedStage(const RateTerms<T>& k, const LagTerms<T>& lag, const T* xs, const T* ts,
                                     const T* b, T* kx, T* kt) {
  T f[4], tau[6];
  for (int j = 0; j < 4; ++j) f[j] = Math<T>::Keep(lag.works[j], ts[j]);
  for (int i = 0; i < 6; ++i) {  // the product sums j = 0..3 in order, then the wrench
    T sum = b[i] * f[0];
    sum += b[i + 6] * f[1];
    sum += b[i + 12] * f[2];
    sum += b[i + 18] * f[3];
    tau[i] = sum + lag.wrench[i];
  }
  StateRates<kCg, kCurrent>(k, xs, tau, kx);
  for (int j = 0; j < 4; ++j) kt[j] = (lag.f_cmd[j] - ts[j]) / lag.time_constant;
}

// The scalar plant's stage, out of line: inlined four times into the step, the step ran
// 7-10 % slower (GCC 12: registers spilled across the twelve sincos calls).
template <bool kCg, bool kCurrent>
__attribute__((noinline)) void LaggedStageOutOfLine(const RateTerms<double>& k, const LagTerms<double>& lag,
                                                    const double* xs, const double* ts, const double* b, double* kx,
                                                    double* kt) {
  LaggedStage<kCg, kCurrent>(k, lag, xs, ts, b, kx, kt);
}

template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void Stage(const RateTerms<T>& k, const LagTerms<T>& lag, const T* xs, const T* ts, const T* b,
                               T* kx, T* kt) {
  if constexpr (std::is_same_v<T, double>) LaggedStageOutOfLine<kCg, kCurrent>(k, lag, xs, ts, b, kx, kt);
  else LaggedStage<kCg, kCurrent>(k, lag, xs, ts, b, kx, kt);
}

// One RK4 step of x = [eta; nu] (12) and the lagged thrust (4), through B at t, t + h/2
// and t + h (b0, bm, b1).
template <bool kCg, bool kCurrent, class T>
TTURT_ALWAYS_INLINE void Rk4StepLagged(const RateTerms<T>& k, const LagTerms<T>& lag, const T* b0, const T* bm,
                                       const T* b1, double h, T* x, T* thrust) {
  T k1[12], k2[12], k3[12], k4[12], y[12];
  T t1[4], t2[4], t3[4], t4[4], ty[4];
  Stage<kCg, kCurrent>(k, lag, x, thrust, b0, k1, t1);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + 0.5 * h * t1[j];
  Stage<kCg, kCurrent>(k, lag, y, ty, bm, k2, t2);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + 0.5 * h * t2[j];
  Stage<kCg, kCurrent>(k, lag, y, ty, bm, k3, t3);
  for (int i = 0; i < 12; ++i) y[i] = x[i] + h * k3[i];
  for (int j = 0; j < 4; ++j) ty[j] = thrust[j] + h * t3[j];
  Stage<kCg, kCurrent>(k, lag, y, ty, b1, k4, t4);
  const double w = h / 6.0;
  for (int i = 0; i < 12; ++i) x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  for (int j = 0; j < 4; ++j) thrust[j] += w * (t1[j] + 2.0 * t2[j] + 2.0 * t3[j] + t4[j]);
}

}  // namespace tturt::detail
