#include "core/simd_math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace touchdown::core {
namespace {

namespace sm = simd_math;
constexpr double kPi = std::numbers::pi;
// The header's bound: within 2 ulp of glibc (glibc is within 1 ulp of the exact value, the kernels
// within about 1 ulp: reduction carried to ~2^-100, polynomial error < 0.03 ulp, two roundings).
constexpr double kMaxUlp = 2.0;
constexpr double kMaxReducibleArg_rad = 0x1p20 * kPi / 2;  // the range of the exact reduction

/// |a - b| in units of the last place of b (the reference), for finite b.
double ulp_error(double a, double b) {
  const double ab = std::fabs(b);
  const double ulp = ab == 0.0 ? std::numeric_limits<double>::denorm_min()
                               : std::nextafter(ab, std::numeric_limits<double>::infinity()) - ab;
  return std::fabs(a - b) / ulp;
}

struct Worst {
  double ulp = 0.0, arg = 0.0;
  void add(double err, double x) {
    if (!(err <= ulp)) {
      ulp = err;
      arg = x;
    }
  }
};

void check_sincos(double x, Worst& ws, Worst& wc) {
  double s, c;
  sm::sincos(x, s, c);
  ws.add(ulp_error(s, std::sin(x)), x);
  wc.add(ulp_error(c, std::cos(x)), x);
  EXPECT_EQ(sm::sin(x), s);
  EXPECT_EQ(sm::cos(x), c);
}

TEST(SimdMath, SinCosWithin2UlpOfLibmOnDenseGridOverTwoTurns) {
  Worst ws, wc;
  constexpr int kN = 200001;
  for (int i = 0; i < kN; ++i) check_sincos(-2 * kPi + 4 * kPi * i / (kN - 1), ws, wc);
  std::printf("[-2pi, 2pi]: worst sin %.3f ulp at %.17g, cos %.3f ulp at %.17g\n", ws.ulp, ws.arg, wc.ulp, wc.arg);
  EXPECT_LE(ws.ulp, kMaxUlp);
  EXPECT_LE(wc.ulp, kMaxUlp);
}

TEST(SimdMath, SinCosWithin2UlpOfLibmForRandomArgumentsUpToTheReductionLimit) {
  std::mt19937_64 gen(20261213);
  std::uniform_real_distribution<double> log_mag(-30.0, std::log2(kMaxReducibleArg_rad));
  Worst ws, wc;
  for (int i = 0; i < 200000; ++i) {
    const double x = (i % 2 ? -1.0 : 1.0) * std::exp2(log_mag(gen));
    check_sincos(x, ws, wc);
  }
  std::printf("|x| in [2^-30, 2^20 pi/2]: worst sin %.3f ulp at %.17g, cos %.3f ulp at %.17g\n", ws.ulp, ws.arg,
              wc.ulp, wc.arg);
  EXPECT_LE(ws.ulp, kMaxUlp);
  EXPECT_LE(wc.ulp, kMaxUlp);
}

TEST(SimdMath, SinCosKeepRelativeAccuracyNextToMultiplesOfHalfPi) {
  // Where sin or cos is small the result's ulp is tiny, so this tests the reduction (a reduction
  // to 53 bits only would be off by millions of ulp here).
  Worst ws, wc;
  for (double k : {1.0, 2.0, 3.0, 4.0, 7.0, 100.0, 1001.0, 65536.0, 1e5 + 3.0, 1e6 + 1.0}) {
    double x = k * (kPi / 2);
    for (int j = 0; j < 8; ++j) x = std::nextafter(x, 0.0);
    for (int j = 0; j < 16; ++j, x = std::nextafter(x, 1e300)) {
      check_sincos(x, ws, wc);
      check_sincos(-x, ws, wc);
    }
  }
  std::printf("next to k pi/2: worst sin %.3f ulp at %.17g, cos %.3f ulp at %.17g\n", ws.ulp, ws.arg, wc.ulp, wc.arg);
  EXPECT_LE(ws.ulp, kMaxUlp);
  EXPECT_LE(wc.ulp, kMaxUlp);
}

TEST(SimdMath, SinCosOfZeroTinyAndNonFiniteArguments) {
  double s, c;
  sm::sincos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  for (double x : {1e-300, -1e-300, 4.9e-324, 1e-20, -3e-9}) {
    sm::sincos(x, s, c);
    EXPECT_EQ(s, x) << x;  // sin x = x - x^3/6 rounds to x
    EXPECT_EQ(c, 1.0) << x;
  }
  for (double x : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()}) {
    sm::sincos(x, s, c);
    EXPECT_TRUE(std::isnan(s)) << x;
    EXPECT_TRUE(std::isnan(c)) << x;
  }
}

TEST(SimdMath, Atan2Within2UlpOfLibmForRandomPointsOfAllMagnitudes) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi), log_r(-300.0, 300.0), log_ratio(-60.0, 60.0);
  Worst w;
  for (int i = 0; i < 200000; ++i) {
    double y, x;
    if (i % 4 == 3) {  // very flat or very steep: tests the small-t end and the swap
      const double r = std::exp2(log_r(gen) * 0.5);
      x = (i % 8 == 3 ? -r : r);
      y = r * std::exp2(log_ratio(gen)) * (i % 16 < 8 ? 1.0 : -1.0);
    } else {
      const double r = std::exp2(log_r(gen)), a = angle(gen);
      y = r * std::sin(a);
      x = r * std::cos(a);
    }
    w.add(ulp_error(sm::atan2(y, x), std::atan2(y, x)), y / x);
  }
  std::printf("atan2 random: worst %.3f ulp at y/x = %.17g\n", w.ulp, w.arg);
  EXPECT_LE(w.ulp, kMaxUlp);
}

TEST(SimdMath, Atan2Within2UlpAcrossTheOctantAndFoldBoundaries) {
  // Dense in angle, so every branch of the reduction (t = tan(pi/8) fold, 45 deg swap, the
  // half-planes) is crossed many times, and exactly on the boundaries (|y| = |x|, y or x = 0).
  Worst w;
  constexpr int kN = 400000;
  for (int i = 0; i <= kN; ++i) {
    const double a = -kPi + 2 * kPi * i / kN;
    const double y = 3.7 * std::sin(a), x = 3.7 * std::cos(a);
    w.add(ulp_error(sm::atan2(y, x), std::atan2(y, x)), a);
  }
  const double tan_pi8 = std::tan(kPi / 8);
  for (double t = tan_pi8 * (1 - 1e-12); t < tan_pi8 * (1 + 1e-12); t = std::nextafter(t, 1.0)) {
    for (double sy : {1.0, -1.0})
      for (double sx : {1.0, -1.0}) {
        w.add(ulp_error(sm::atan2(sy * t, sx), std::atan2(sy * t, sx)), t);
        w.add(ulp_error(sm::atan2(sy, sx * t), std::atan2(sy, sx * t)), t);
      }
  }
  for (double v : {1.0, 1e-300, 1e300, 3.0}) {
    for (double sy : {1.0, -1.0})
      for (double sx : {1.0, -1.0}) {
        EXPECT_LE(ulp_error(sm::atan2(sy * v, sx * v), std::atan2(sy * v, sx * v)), kMaxUlp) << sy << " " << sx;
        EXPECT_LE(ulp_error(sm::atan2(sy * v, 0.0), std::atan2(sy * v, 0.0)), kMaxUlp);
        EXPECT_LE(ulp_error(sm::atan2(sy * v, -0.0), std::atan2(sy * v, -0.0)), kMaxUlp);
        EXPECT_LE(ulp_error(sm::atan2(0.0, sx * v), std::atan2(0.0, sx * v)), kMaxUlp);
      }
  }
  std::printf("atan2 across octants: worst %.3f ulp at %.17g\n", w.ulp, w.arg);
  EXPECT_LE(w.ulp, kMaxUlp);
}

TEST(SimdMath, Atan2SignedZerosInfinitiesAndNaNAsLibm) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  for (double y : {0.0, -0.0})
    for (double x : {0.0, -0.0, 2.0, -2.0}) {
      const double got = sm::atan2(y, x), want = std::atan2(y, x);
      EXPECT_EQ(got, want) << y << " " << x;
      EXPECT_EQ(std::signbit(got), std::signbit(want)) << y << " " << x;
    }
  EXPECT_DOUBLE_EQ(sm::atan2(inf, 1.0), kPi / 2);
  EXPECT_DOUBLE_EQ(sm::atan2(-inf, -1.0), -kPi / 2);
  EXPECT_EQ(sm::atan2(1.0, inf), 0.0);
  EXPECT_DOUBLE_EQ(sm::atan2(1.0, -inf), kPi);
  EXPECT_TRUE(std::isnan(sm::atan2(nan, 1.0)));
  EXPECT_TRUE(std::isnan(sm::atan2(1.0, nan)));
  EXPECT_TRUE(std::isnan(sm::atan2(nan, 0.0)));
  EXPECT_TRUE(std::isnan(sm::atan2(0.0, nan)));
  EXPECT_TRUE(std::isnan(sm::atan2(nan, nan)));
}

// Scalar reference calls that the compiler cannot fold into the vector loop below.
[[gnu::noinline]] void scalar_sincos(double x, double& s, double& c) { sm::sincos(x, s, c); }
[[gnu::noinline]] double scalar_atan2(double y, double x) { return sm::atan2(y, x); }
[[gnu::noinline]] double scalar_log(double x) { return sm::log(x); }
[[gnu::noinline]] double scalar_exp(double x) { return sm::exp(x); }

TEST(SimdMath, LogWithin2UlpOfLibmOnRandomArgumentsOfAllMagnitudesAndNearOne) {
  // fdlibm's e_log.c states < 1 ulp of the exact value; glibc is within 1 ulp: at most 2 apart.
  Worst w;
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0);
  std::uniform_int_distribution<int> exponent(-1074, 1023);
  for (int k = 0; k < 400000; ++k) {
    const double x = std::ldexp(mantissa(gen), exponent(gen));
    if (x == 0.0 || std::isinf(x)) continue;
    w.add(ulp_error(sm::log(x), std::log(x)), x);
  }
  // Near 1 (relative accuracy of a small result) and across fdlibm's form switch (mantissa bits
  // 0x6147a and 0x6b851, 1 + f about 1.38 and 1.42) and the sqrt(2) normalisation boundary.
  std::uniform_real_distribution<double> near_one(-1e-3, 1e-3);
  for (int k = 0; k < 100000; ++k) {
    const double x = 1.0 + near_one(gen);
    w.add(ulp_error(sm::log(x), std::log(x)), x);
  }
  for (const double centre : {1.0 + 0x6147a / 0x1p20, 1.0 + 0x6b851 / 0x1p20, std::sqrt(2.0), std::sqrt(0.5),
                              0.075, 0.5, 1.0}) {
    double x = centre;
    for (int k = 0; k < 2000; ++k) x = std::nextafter(x, 0.0);
    for (int k = 0; k < 4000; ++k, x = std::nextafter(x, 2.0)) w.add(ulp_error(sm::log(x), std::log(x)), x);
  }
  std::printf("log: worst %.3f ulp at %a\n", w.ulp, w.arg);
  EXPECT_LE(w.ulp, kMaxUlp) << "at " << w.arg;
  EXPECT_EQ(sm::log(1.0), 0.0);
  EXPECT_EQ(sm::log(2.0), std::log(2.0));
  EXPECT_EQ(sm::log(0x1p-1074), std::log(0x1p-1074));  // smallest subnormal
}

TEST(SimdMath, LogOfZeroInfinityNegativeAndNaNAsLibm) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sm::log(0.0), -kInf);
  EXPECT_EQ(sm::log(-0.0), -kInf);
  EXPECT_EQ(sm::log(kInf), kInf);
  EXPECT_TRUE(std::isnan(sm::log(-1.0)));
  EXPECT_TRUE(std::isnan(sm::log(-kInf)));
  EXPECT_TRUE(std::isnan(sm::log(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(sm::log(-0x1p-1074)));
}

TEST(SimdMath, ExpWithin2UlpOfLibmOverTheWholeRangeIncludingSubnormalResults) {
  Worst w;
  std::mt19937_64 gen(13);
  std::uniform_real_distribution<double> wide(-745.2, 709.8), small(-1.0, 1.0), tiny_exp(-60.0, -1.0);
  for (int k = 0; k < 300000; ++k) {
    const double x = wide(gen);
    w.add(ulp_error(sm::exp(x), std::exp(x)), x);
  }
  for (int k = 0; k < 100000; ++k) {
    const double x = small(gen) * std::pow(2.0, tiny_exp(gen));  // near 0: exp(x) ~ 1 + x
    w.add(ulp_error(sm::exp(x), std::exp(x)), x);
  }
  // Around the reduction's half-integer boundaries x / ln2 = m + 1/2 and the range ends.
  for (const double centre : {0.5 * std::log(2.0), 1.5 * std::log(2.0), -0.5 * std::log(2.0), 700.5 * std::log(2.0),
                              -1022.5 * std::log(2.0), 709.78, -708.39, -745.0}) {
    double x = centre;
    for (int k = 0; k < 1000; ++k) x = std::nextafter(x, -1e9);
    for (int k = 0; k < 2000; ++k, x = std::nextafter(x, 1e9)) w.add(ulp_error(sm::exp(x), std::exp(x)), x);
  }
  std::printf("exp: worst %.3f ulp at %a\n", w.ulp, w.arg);
  EXPECT_LE(w.ulp, kMaxUlp) << "at " << w.arg;
  EXPECT_EQ(sm::exp(0.0), 1.0);
  EXPECT_EQ(sm::exp(-0.0), 1.0);
  EXPECT_LE(ulp_error(sm::exp(1.0), std::exp(1.0)), 1.0);
}

TEST(SimdMath, ExpOverflowUnderflowInfinitiesAndNaNAsLibm) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sm::exp(709.78), std::exp(709.78));  // largest results stay finite
  EXPECT_TRUE(std::isfinite(sm::exp(0x1.62e42fefa39efp+9)));
  EXPECT_EQ(sm::exp(709.8), kInf);
  EXPECT_EQ(sm::exp(1e300), kInf);
  EXPECT_EQ(sm::exp(kInf), kInf);
  EXPECT_EQ(sm::exp(-745.0), std::exp(-745.0));  // the smallest subnormal, 2^-1074
  EXPECT_EQ(sm::exp(-745.2), 0.0);
  EXPECT_EQ(sm::exp(-1e300), 0.0);
  EXPECT_EQ(sm::exp(-kInf), 0.0);
  EXPECT_TRUE(std::isnan(sm::exp(std::numeric_limits<double>::quiet_NaN())));
}

TEST(SimdMath, VectorisedLaneLoopMatchesScalarCallsBitForBit) {
  // Lane loops call these functions under `omp simd`: every lane must get the scalar result, so a
  // flight does not depend on its batch or its position in it. One loop per function: in one loop
  // of all four g++ 12 vectorised none ("control flow in loop"), and this compared two scalar
  // paths (until session 19). The sincos, log and exp loops vectorise (-fopt-info-vec); split out,
  // log differed from the scalar call by 1 ulp in 3 arguments, through contraction of its sums of
  // two products into FMAs, now explicit. The atan2 loop vectorises since session 23 (its sign test
  // an integer compare of the bits: g++ 12 does not vectorise std::signbit of a computed value).
  constexpr int kN = 1003;  // not a multiple of the vector width: exercises the remainder too
  std::vector<double> x(kN), y(kN), s(kN), c(kN), a(kN), l(kN), e(kN);
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-40.0, 40.0);
  for (int i = 0; i < kN; ++i) {
    x[i] = u(gen);
    y[i] = u(gen);
  }
  double* __restrict ps = s.data();
  double* __restrict pc = c.data();
  double* __restrict pa = a.data();
  const double* __restrict px = x.data();
  const double* __restrict py = y.data();
  double* __restrict pl = l.data();
  double* __restrict pe = e.data();
#pragma omp simd
  for (int i = 0; i < kN; ++i) sm::sincos(px[i], ps[i], pc[i]);
#pragma omp simd
  for (int i = 0; i < kN; ++i) pa[i] = sm::atan2(py[i], px[i]);
#pragma omp simd
  for (int i = 0; i < kN; ++i) pl[i] = sm::log(std::fabs(px[i]) * 1e-3);
#pragma omp simd
  for (int i = 0; i < kN; ++i) pe[i] = sm::exp(px[i] * py[i]);
  for (int i = 0; i < kN; ++i) {
    double s1, c1;
    scalar_sincos(x[i], s1, c1);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(s[i]), std::bit_cast<std::uint64_t>(s1)) << "sin " << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(c[i]), std::bit_cast<std::uint64_t>(c1)) << "cos " << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(scalar_atan2(y[i], x[i]))) << "atan2 " << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(l[i]), std::bit_cast<std::uint64_t>(scalar_log(std::fabs(x[i]) * 1e-3))) << "log " << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(e[i]), std::bit_cast<std::uint64_t>(scalar_exp(x[i] * y[i]))) << "exp " << i;
  }
}

}  // namespace
}  // namespace touchdown::core
