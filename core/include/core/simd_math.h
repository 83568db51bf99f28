#pragma once
// Branch-free sin, cos, sincos, atan2, log and exp for double that g++ vectorises inside `#pragma omp simd`
// lane loops without -ffast-math.
//
// Why: glibc's sin/cos/atan2 are scalar calls, and Eigen 3.4's ArrayXd::sin()/cos() fall back to
// them for double (its vector psin/pcos exist only for float; packet_traits<double> has no HasSin
// / HasCos). On this machine a scalar sin costs about 10 ns, atan2 about 14 ns, a vector lane
// well under 1 ns (/work/shared/PERF-NOTES.md). These functions are plain inline arithmetic (no
// calls, no tables, no data-dependent branches: every condition is a select), so a lane loop that
// calls them vectorises like any other arithmetic, and every lane runs the same instructions
// (results do not depend on the batch size or the lane's position). g++ 12 does not vectorise
// std::signbit of a computed value ("no vectype for stmt" on a load in the inlined body): until
// session 23 every atan2 loop ran the inlined scalar kernel. Written as copysign(1, x) < 0
// (session 18) the loop vectorised, but its lanes then differed from the scalar kernel in the
// last bit. atan2 now reads the sign bit as an integer compare of the bits, the same value as
// std::signbit: its loops vectorise and every lane gets the scalar kernel's bits (test
// SimdMath.VectorisedLaneLoopMatchesScalarCallsBitForBit; 2e6 random and special arguments
// checked by hand, session 23), and the campaign's records stay bit for bit the same, 6 % faster.
// One gap is left: a loop whose x argument is a select (c ? a : b) still does not vectorise with
// g++ 12 (the bit test of a select); the sign test x < 0 || (x == 0 && 1 / x < 0) would, at the
// price of a division in every call. Callers write such an x as a sum instead (the attitude law's
// zero-direction default, core/src/attitude_control.cpp).
// Nor does g++ 12 vectorise std::fmax / std::fmin (it calls libm): max_num / min_num below are
// the same functions as selects.
//
// Methods (references):
// - sin/cos: Cody-Waite reduction x = n pi/2 + r, |r| <= pi/4 (W. J. Cody and W. Waite, Software
//   Manual for the Elementary Functions, Prentice-Hall 1980, ch. 8), with pi/2 split in three
//   33-bit parts and a 53-bit tail so that n * part is exact for |n| <= 2^20 (the split used by
//   fdlibm's e_rem_pio2.c, Sun Microsystems 1993; the constants are the bits of pi/2, checked
//   with mpmath at 80 digits). The reduction is exact up to the tail and carries r as hi + lo
//   (error-free TwoSum, D. E. Knuth, TAOCP vol. 2, 4.2.2). Then the Taylor series of sin to r^17
//   and of cos to r^16 (coefficients 1/k!, each correctly rounded; the first neglected terms are
//   below 1.2e-19 and 2.8e-18 of the result on |r| <= pi/4), with the cos step 1 - r^2/2 done in
//   compensated form (its rounding error is recovered exactly).
// - atan2: reduction to t = min(|x|,|y|) / max(|x|,|y|) in [0, 1], then for t > tan(pi/8) to
//   (t - 1) / (t + 1) with atan(t) = pi/4 + atan((t - 1) / (t + 1)), so |t_r| <= tan(pi/8); then
//   atan(t_r) = t_r + t_r^3 P(t_r^2) with P of degree 10 from a Chebyshev fit at 60 digits
//   (mpmath.chebyfit; scripts/simd_math_coefficients.py reproduces the coefficients), relative
//   error 7.1e-18 with the coefficients rounded to double. The octant is put back as
//   k pi/4 +- atan(t_r), k = 0..4, with k pi/4 in hi + lo parts, and the sign of y copied on.
// - log: fdlibm's e_log.c (Sun Microsystems 1993; the algorithm of glibc's old ieee754 log and of
//   musl): x = 2^k (1 + f) with sqrt(2)/2 <= 1 + f < sqrt(2), s = f / (2 + f), log(1 + f) =
//   2 atanh(s) = f - s (f - R(s^2)) with R a degree-7 Remez polynomial in s^2 (coefficients Lg1..Lg7
//   of e_log.c, error < 2^-58.45), then k ln2 with ln2 in hi + lo parts; fdlibm's two forms of the
//   last step (with hfsq = f^2 / 2 for 1 + f near sqrt(2) or sqrt(2)/2) are both computed and
//   selected, subnormals are scaled by 2^54 first, and the exponent is taken with integer bit
//   operations and turned into a double without an int-to-double conversion (all selects).
// - exp: fdlibm's e_exp.c: x = k ln2 + r, k = nearest integer to x / ln2, |r| <= ln2 / 2 with ln2
//   in hi + lo parts (k ln2_hi exact), exp(r) = 1 + 2r / (2 - c), c = r - r^2 P(r^2) with P the
//   degree-5 Remez polynomial P1..P5 of e_exp.c (error < 2^-59), then the scaling by 2^k as two
//   exact powers of two 2^k1 2^k2 built from bits (one rounding, also for subnormal results).
//   fdlibm's special cases for k = 0 and |x| < 2^-28 are the general formula's values there.
//
// Validity and accuracy (tests/core/simd_math_test.cpp checks these bounds against glibc's
// std::sin/cos/atan2 on dense and random samples; glibc itself is within 1 ulp of the exact
// value):
// - sin, cos, sincos: |x| < 2^20 pi/2 (about 1.647e6 rad): within 2 ulp of std::sin/std::cos
//   (measured: at most 1 ulp, on 6e5 samples including arguments next to multiples of pi/2).
//   Beyond that range the reduction is not exact and the result is not accurate (no Payne-Hanek
//   reduction; callers pass angles of a few rad). NaN or +-Inf give NaN.
// - atan2: all finite (y, x), including signed zeros (atan2(+-0, +0) = +-0, atan2(+-0, -0) =
//   +-pi, as std::atan2): within 2 ulp of std::atan2, absolute error <= 4.5e-16 rad (measured on
//   3e7 random points: 91 % identical, 9 % 1 ulp, 2.4e-6 of them 2 ulp, next to y/x = +-0.43 where
//   the folded argument (t - 1) / (t + 1) is rounded twice). NaN in either argument gives NaN; one
//   infinite argument gives the limit angle; both infinite give NaN (std::atan2 gives a multiple
//   of pi/4).
// - log: all x >= 0 and +inf, including subnormals: within 2 ulp of std::log (fdlibm states < 1 ulp
//   of the exact value; measured: at most 1 ulp on 5e5 random and 2.8e4 boundary arguments);
//   log(+-0) = -inf, log(+inf) = +inf, log(x < 0) and log(NaN) = NaN.
// - exp: all x: within 2 ulp of std::exp (fdlibm states < 1 ulp of the exact value; measured: at
//   most 1 ulp on 4e5 random and 1.6e4 boundary arguments), subnormal results counted in units
//   of the subnormal spacing;
//   x > 709.78 gives +inf, x < -745.13 gives +0, exp(-inf) = 0, exp(+inf) = +inf, NaN gives NaN.
// - Results are identical whatever the loop or batch size: no lane-dependent code paths.
//
// Cost in a 64-lane loop on this machine (noisy VM, one run): exp 1.1 ns vs glibc 7.3 ns, log
// 1.6 ns vs 5.8 ns per element. Both vectorise with g++ 12 (-fopt-info-vec).
//
// The compiler may contract a * b + c into an FMA (g++'s default -ffp-contract=fast for C++);
// every product in the error-free steps is exact, so contraction changes nothing there, and in
// the polynomials it only removes roundings.
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace touchdown::core::simd_math {

namespace detail {

inline constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;  // 2/pi rounded
// pi/2 = kPio2_1 + kPio2_2 + kPio2_3 + kPio2_3t (to about 2^-157): three 33-bit parts, exact
// when multiplied by an integer of up to 20 bits, and the rest rounded to 53 bits.
inline constexpr double kPio2_1 = 0x1.921fb544p+0;
inline constexpr double kPio2_2 = 0x1.0b4611a6p-34;
inline constexpr double kPio2_3 = 0x1.3198a2ep-69;
inline constexpr double kPio2_3t = 0x1.b839a252049c1p-104;
// 1.5 * 2^52: x + kRoundMagic - kRoundMagic rounds x to an integer for |x| < 2^51, and the
// integer's low bits sit in the low mantissa bits of x + kRoundMagic.
inline constexpr double kRoundMagic = 0x1.8p52;

constexpr double inverse_factorial(int k) {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) f *= i;  // exact up to 22!
  return 1.0 / f;                       // correctly rounded 1/k!
}

/// s + e = a + b exactly (Knuth's TwoSum, no condition on the magnitudes).
inline void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

/// x = n pi/2 + hi + lo with |hi + lo| <= pi/4 (to rounding), quadrant = n mod 4 (low bits).
inline void reduce_pio2(double x, double& hi, double& lo, std::uint64_t& quadrant) {
  const double t = x * kTwoOverPi + kRoundMagic;
  const double fn = t - kRoundMagic;
  quadrant = std::bit_cast<std::uint64_t>(t);
  const double a = x - fn * kPio2_1;  // exact: fn kPio2_1 is exact and within a factor 2 of x
  double s1, e1, s2, e2;
  two_sum(a, -(fn * kPio2_2), s1, e1);
  two_sum(s1, -(fn * kPio2_3), s2, e2);
  two_sum(s2, (e1 + e2) - fn * kPio2_3t, hi, lo);
}

/// sin(hi + lo) for |hi + lo| <= pi/4, |lo| <= ulp(hi).
inline double sin_kernel(double hi, double lo) {
  constexpr double s3 = -inverse_factorial(3), s5 = inverse_factorial(5), s7 = -inverse_factorial(7),
                   s9 = inverse_factorial(9), s11 = -inverse_factorial(11), s13 = inverse_factorial(13),
                   s15 = -inverse_factorial(15), s17 = inverse_factorial(17);
  const double z = hi * hi;
  const double p = s3 + z * (s5 + z * (s7 + z * (s9 + z * (s11 + z * (s13 + z * (s15 + z * s17))))));
  // sin(hi + lo) = sin(hi) + lo cos(hi) + O(lo^2), cos(hi) ~ 1 - z/2 is enough for the lo term.
  return hi + (hi * z * p + lo * (1.0 - 0.5 * z));
}

/// cos(hi + lo) for |hi + lo| <= pi/4, |lo| <= ulp(hi).
inline double cos_kernel(double hi, double lo) {
  constexpr double c4 = inverse_factorial(4), c6 = -inverse_factorial(6), c8 = inverse_factorial(8),
                   c10 = -inverse_factorial(10), c12 = inverse_factorial(12), c14 = -inverse_factorial(14),
                   c16 = inverse_factorial(16);
  const double z = hi * hi;
  const double q = c4 + z * (c6 + z * (c8 + z * (c10 + z * (c12 + z * (c14 + z * c16)))));
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  // ((1 - w) - hz) is the rounding error of w (1 >= hz); cos(hi + lo) = cos(hi) - lo sin(hi).
  return w + (((1.0 - w) - hz) + (z * z * q - hi * lo));
}

}  // namespace detail

/// sin(x) and cos(x) [x in rad]; see the file comment for the range (|x| < 1.647e6) and accuracy.
inline void sincos(double x, double& sin_x, double& cos_x) {
  double hi, lo;
  std::uint64_t n;
  detail::reduce_pio2(x, hi, lo, n);
  const double s = detail::sin_kernel(hi, lo), c = detail::cos_kernel(hi, lo);
  // Quadrant n mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
  const bool odd = (n & 1u) != 0, flip_sin = (n & 2u) != 0, flip_cos = ((n + 1u) & 2u) != 0;
  const double sin_abs = odd ? c : s, cos_abs = odd ? s : c;
  sin_x = flip_sin ? -sin_abs : sin_abs;
  cos_x = flip_cos ? -cos_abs : cos_abs;
}

/// sin(x) [x in rad]; range and accuracy as sincos.
inline double sin(double x) {
  double s, c;
  sincos(x, s, c);
  return s;
}

/// cos(x) [x in rad]; range and accuracy as sincos.
inline double cos(double x) {
  double s, c;
  sincos(x, s, c);
  return c;
}

/// atan2(y, x) [rad] in [-pi, pi], the angle of the point (x, y); see the file comment.
inline double atan2(double y, double x) {
  constexpr double kTanPi8 = 0x1.a827999fcef32p-2;  // tan(pi/8) rounded
  // Degree-10 fit of P(s) with atan(t) = t + t^3 P(t^2) on |t| <= tan(pi/8).
  constexpr double p0 = -0x1.5555555555555p-2, p1 = 0x1.999999999934cp-3, p2 = -0x1.2492492436201p-3,
                   p3 = 0x1.c71c71853d7fap-4, p4 = -0x1.745d0b28a7e37p-4, p5 = 0x1.3b1263064f6b9p-4,
                   p6 = -0x1.10fa77b1a6d57p-4, p7 = 0x1.dfe6497e96323p-5, p8 = -0x1.a0999c632b6edp-5,
                   p9 = 0x1.4162c02b1dda3p-5, p10 = -0x1.3a31b1c0fd3b7p-6;
  // k pi/4 = hi + lo, k = 0..4.
  constexpr double q1_hi = 0x1.921fb54442d18p-1, q1_lo = 0x1.1a62633145c07p-55;
  constexpr double q2_hi = 0x1.921fb54442d18p+0, q2_lo = 0x1.1a62633145c07p-54;
  constexpr double q3_hi = 0x1.2d97c7f3321d2p+1, q3_lo = 0x1.a79394c9e8a0ap-54;
  constexpr double q4_hi = 0x1.921fb54442d18p+1, q4_lo = 0x1.1a62633145c07p-53;

  const double ax = std::fabs(x), ay = std::fabs(y);
  const bool swap = ay > ax;  // false for NaN: then big or small is the NaN and so is the result
  const double big = swap ? ay : ax, small = swap ? ax : ay;
  const bool fold = small > kTanPi8 * big;  // t > tan(pi/8): use (t - 1) / (t + 1)
  const double num = fold ? small - big : small;
  const double den_raw = fold ? small + big : big;
  const double den = den_raw == 0.0 ? 1.0 : den_raw;  // (0, 0): t = 0 (NaN stays NaN)
  const double t = num / den;
  const double z = t * t;
  const double p = p0 + z * (p1 + z * (p2 + z * (p3 + z * (p4 + z * (p5 + z * (p6 + z * (p7 + z * (p8 + z * (p9 + z * p10)))))))));
  // Angle = k pi/4 + sign atan(t): fold adds pi/4, swap maps a -> pi/2 - a, x < 0 maps a -> pi - a.
  const double k0 = fold ? 1.0 : 0.0;
  const double k1 = swap ? 2.0 - k0 : k0;
  const bool x_negative = std::bit_cast<std::int64_t>(x) < 0;  // the sign bit (std::signbit does not vectorise)
  const double k = x_negative ? 4.0 - k1 : k1;
  const bool negate = swap != x_negative;
  const double c_hi = k == 0.0 ? 0.0 : k == 1.0 ? q1_hi : k == 2.0 ? q2_hi : k == 3.0 ? q3_hi : q4_hi;
  const double c_lo = k == 0.0 ? 0.0 : k == 1.0 ? q1_lo : k == 2.0 ? q2_lo : k == 3.0 ? q3_lo : q4_lo;
  const double a_hi = negate ? -t : t;
  const double a_lo = a_hi * z * p;
  const double angle = c_hi + (a_hi + (a_lo + c_lo));
  return std::copysign(angle, y);
}

/// std::fmax and std::fmin (the other argument where one is NaN; equal arguments give b) as
/// selects, which vectorise.
inline double max_num(double a, double b) { return (b != b || a > b) ? a : b; }
inline double min_num(double a, double b) { return (b != b || a < b) ? a : b; }

/// Natural logarithm of x; see the file comment for the method (fdlibm e_log.c) and accuracy.
inline double log(double x) {
  constexpr double kLn2Hi = 0x1.62e42feep-1, kLn2Lo = 0x1.a39ef35793c76p-33;  // ln 2 = hi + lo, hi with 32 bits
  constexpr double kLg1 = 0x1.5555555555593p-1, kLg2 = 0x1.999999997fa04p-2, kLg3 = 0x1.2492494229359p-2,
                   kLg4 = 0x1.c71c51d8e78afp-3, kLg5 = 0x1.7466496cb03dep-3, kLg6 = 0x1.39a09d078c69fp-3,
                   kLg7 = 0x1.2f112df3e5244p-3;
  const bool subnormal = x < 0x1p-1022;  // also 0, negatives: fixed up at the end
  const double xs = subnormal ? x * 0x1p54 : x;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(xs);
  const std::uint64_t high = bits >> 32;
  const std::uint64_t mantissa_high = high & 0xfffffu;
  // i = 2^20 when the mantissa is >= sqrt(2) - 1 (then 1 + f is halved and k raised by one).
  const std::uint64_t i = (mantissa_high + 0x95f64u) & 0x100000u;
  const std::uint64_t high_normalised = mantissa_high | (i ^ 0x3ff00000u);
  const double xr = std::bit_cast<double>((high_normalised << 32) | (bits & 0xffffffffu));
  const std::uint64_t biased_k = ((high >> 20) & 0x7ffu) + (i >> 20);
  // 2^52 + biased_k exactly, minus 2^52: the biased exponent as a double (biased_k < 2^12).
  const double dk = (std::bit_cast<double>(0x4330000000000000u | biased_k) - 0x1p52) - (subnormal ? 1077.0 : 1023.0);
  const double f = xr - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double w = z * z;
  // The sums of two products are explicit FMAs: left to contraction, a * b + c * d fuses either
  // product, and g++ 12 chose differently in a vector loop and in a scalar call (1 ulp in 3 of
  // 1003 arguments, session 19). Every other product has one sum to fuse with, or is exact.
  const double t1 = w * (kLg2 + w * (kLg4 + w * kLg6));
  const double r = std::fma(z, kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7)), t1);
  const double hfsq = 0.5 * f * f;
  // fdlibm takes the hfsq form for mantissa bits in [0x6147a, 0x6b851] (1 + f near sqrt(2) or
  // sqrt(2)/2, |f| > 0.29), the other form elsewhere; with k = 0 both reduce to its k == 0 forms.
  const bool near_sqrt2 = mantissa_high >= 0x6147au && mantissa_high <= 0x6b851u;
  const double k_lo = dk * kLn2Lo;
  const double with_hfsq = dk * kLn2Hi - ((hfsq - std::fma(s, hfsq + r, k_lo)) - f);
  const double without = dk * kLn2Hi - (std::fma(s, f - r, -k_lo) - f);
  const double finite = near_sqrt2 ? with_hfsq : without;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double positive = x < kInf ? finite : x;                                  // +inf -> +inf
  return x > 0.0 ? positive : (x == 0.0 ? -kInf : std::numeric_limits<double>::quiet_NaN());  // NaN, x < 0 -> NaN
}

/// e^x; see the file comment for the method (fdlibm e_exp.c) and accuracy.
inline double exp(double x) {
  constexpr double kInvLn2 = 0x1.71547652b82fep+0;
  constexpr double kLn2Hi = 0x1.62e42feep-1, kLn2Lo = 0x1.a39ef35793c76p-33;  // as in log()
  constexpr double kP1 = 0x1.555555555553ep-3, kP2 = -0x1.6c16c16bebd93p-9, kP3 = 0x1.1566aaf25de2cp-14,
                   kP4 = -0x1.bbd41c5d26bf1p-20, kP5 = 0x1.6376972bea4d0p-25;
  constexpr double kOverflow = 0x1.62e42fefa39efp+9;    // 709.78..., largest x with a finite e^x
  constexpr double kUnderflow = -0x1.74910d52d3051p+9;  // -745.13..., below: e^x rounds to 0
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Clamped copy so that k and the powers of two stay in range; the selects at the end give the
  // out-of-range and NaN results.
  const double xc = x > kOverflow ? kOverflow : (x < kUnderflow ? kUnderflow : x);
  const double kd = (xc * kInvLn2 + detail::kRoundMagic) - detail::kRoundMagic;  // nearest integer
  const double hi = xc - kd * kLn2Hi;  // exact: kd has <= 11 bits, kLn2Hi 32
  const double lo = kd * kLn2Lo;
  const double r = hi - lo;
  const double t = r * r;
  const double c = r - t * (kP1 + t * (kP2 + t * (kP3 + t * (kP4 + t * kP5))));
  const double y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
  // 2^k = 2^k1 2^k2 with k1 = round(k / 2), both normal for k in [-1075, 1024].
  const double k1 = (kd * 0.5 + detail::kRoundMagic) - detail::kRoundMagic;
  const double k2 = kd - k1;
  auto pow2 = [](double k) {  // 2^k for integral |k| <= 1022, from the bits of k + 1.5 * 2^52
    const std::uint64_t low = std::bit_cast<std::uint64_t>(k + detail::kRoundMagic) & 0xfffffffffffffu;
    return std::bit_cast<double>((low - 0x8000000000000u + 1023u) << 52);
  };
  const double scaled = y * pow2(k1) * pow2(k2);
  const double in_range = x > kOverflow ? kInf : (x < kUnderflow ? 0.0 : scaled);
  return x == x ? in_range : x;  // NaN stays NaN
}

}  // namespace touchdown::core::simd_math
