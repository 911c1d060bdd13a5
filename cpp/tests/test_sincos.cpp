// The plant's sin and cos (cpp/src/core/sincos.hpp): within 2 ulp of the long-double
// reference over the angles a run meets and far beyond them, exact where IEEE and the
// symmetry of the reduction fix the result, and on every SIMD pack width each lane equal
// to the scalar function to the bit, which is what makes a batched lane the scalar run.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "packs.hpp"
#include "sincos.hpp"

namespace tturt {
namespace {

using detail::SinCos;

std::uint64_t BitsOf(double x) {
  std::uint64_t i;
  std::memcpy(&i, &x, sizeof i);
  return i;
}

// |got - ref| in units of the last place of ref rounded to double.
double Ulps(double got, long double ref) {
  const double r = std::abs(static_cast<double>(ref));
  const double ulp = std::nextafter(r, std::numeric_limits<double>::infinity()) - r;
  return static_cast<double>(std::abs(static_cast<long double>(got) - ref)) / ulp;
}

TEST(SinCos, WithinTwoUlpOfTheLongDoubleReference) {
  if (LDBL_MANT_DIG <= DBL_MANT_DIG) GTEST_SKIP() << "long double is no wider than double here";
  std::mt19937_64 gen(11);
  for (const double range : {0.8, 4.0, 40.0, 1.0e3, 1.0e5}) {
    std::uniform_real_distribution<double> uniform(-range, range);
    double worst_sin = 0.0, worst_cos = 0.0;
    for (int i = 0; i < 200000; ++i) {
      const double x = uniform(gen);
      double s, c;
      SinCos(x, s, c);
      worst_sin = std::max(worst_sin, Ulps(s, std::sin(static_cast<long double>(x))));
      worst_cos = std::max(worst_cos, Ulps(c, std::cos(static_cast<long double>(x))));
    }
    EXPECT_LE(worst_sin, 2.0) << "|x| <= " << range;
    EXPECT_LE(worst_cos, 2.0) << "|x| <= " << range;
  }
}

TEST(SinCos, QuadrantEdgesAreAccurate) {
  if (LDBL_MANT_DIG <= DBL_MANT_DIG) GTEST_SKIP() << "long double is no wider than double here";
  // Around every multiple of pi/4 up to 8 pi, where the reduction changes quadrant or the
  // series reaches the end of its interval.
  for (int k = -32; k <= 32; ++k) {
    const double edge = k * 0.78539816339744830962;
    double x = edge;
    for (int step = 0; step < 64; ++step) x = std::nextafter(x, -1.0e9);
    for (int step = 0; step < 128; ++step, x = std::nextafter(x, 1.0e9)) {
      double s, c;
      SinCos(x, s, c);
      const long double rs = std::sin(static_cast<long double>(x)), rc = std::cos(static_cast<long double>(x));
      // Relative to the result even where it is tiny, next to a zero of sin or cos: the
      // reduction keeps the bits of r there.
      EXPECT_LE(Ulps(s, rs), 2.0) << x;
      EXPECT_LE(Ulps(c, rc), 2.0) << x;
    }
  }
}

TEST(SinCos, IsOddAndEvenToTheBit) {
  std::mt19937_64 gen(12);
  std::uniform_real_distribution<double> uniform(0.0, 50.0);
  for (int i = 0; i < 100000; ++i) {
    const double x = uniform(gen);
    double s, c, sn, cn;
    SinCos(x, s, c);
    SinCos(-x, sn, cn);
    ASSERT_EQ(BitsOf(sn), BitsOf(-s)) << x;
    ASSERT_EQ(BitsOf(cn), BitsOf(c)) << x;
  }
}

TEST(SinCos, SpecialValues) {
  double s, c;
  SinCos(0.0, s, c);
  EXPECT_EQ(BitsOf(s), BitsOf(0.0));
  EXPECT_EQ(c, 1.0);
  SinCos(-0.0, s, c);
  EXPECT_EQ(BitsOf(s), BitsOf(-0.0));
  EXPECT_EQ(c, 1.0);
  SinCos(1.0e-300, s, c);
  EXPECT_EQ(s, 1.0e-300);
  EXPECT_EQ(c, 1.0);
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    SinCos(bad, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << bad;
  }
  // Beyond the reduction's range: libm's values.
  for (const double far : {1.0e3 + 0.5, -3.0e7, 1.0e300}) {
    SinCos(far, s, c);
    EXPECT_EQ(s, std::sin(far)) << far;
    EXPECT_EQ(c, std::cos(far)) << far;
  }
}

// Every lane of a pack of width W is the scalar SinCos to the bit, far lanes, NaN and
// infinities mixed in.
template <class V, int W>
void ExpectLanesAreScalar() {
  std::mt19937_64 gen(13 + W);
  std::uniform_real_distribution<double> uniform(-20.0, 20.0);
  const std::vector<double> odd = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                   -0.0, 2.0e3, -1.0e12, 0.78539816339744828};
  for (int trial = 0; trial < 20000; ++trial) {
    V x;
    for (int l = 0; l < W; ++l) x[l] = trial % 7 == 0 && l == trial % W ? odd[(trial / 7) % odd.size()] : uniform(gen);
    V s, c;
    detail::Math<V>::SinCos(x, s, c);
    for (int l = 0; l < W; ++l) {
      double ss, cs;
      SinCos(x[l], ss, cs);
      if (std::isnan(ss)) {
        ASSERT_TRUE(std::isnan(s[l]) && std::isnan(c[l])) << x[l];
        continue;
      }
      ASSERT_EQ(BitsOf(s[l]), BitsOf(ss)) << "W " << W << " x " << x[l];
      ASSERT_EQ(BitsOf(c[l]), BitsOf(cs)) << "W " << W << " x " << x[l];
    }
  }
}

TEST(SinCos, EveryLaneOfEveryPackIsTheScalarFunction) {
  ExpectLanesAreScalar<V2, 2>();
  ExpectLanesAreScalar<V4, 4>();
  ExpectLanesAreScalar<V8, 8>();
}

}  // namespace
}  // namespace tturt
