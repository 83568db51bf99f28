#include "core/normal_quantile.h"

#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "common/error.h"
#include "core/simd_math.h"

namespace touchdown::core {

double standard_normal_cdf(double x) { return 0.5 * std::erfc(-x * 0.70710678118654752440); }

namespace {

// Horner evaluation c[0] + c[1] x + ... with explicit fused multiply-adds: std::fma is correctly
// rounded by IEEE 754, so the result does not depend on whether the compiler would have
// contracted a * b + c (it does with -march=native on FMA hardware, not on older targets).
// Unrolled at compile time (straight-line code, so the batch loop below vectorises); the same
// operations in the same order as the loop acc = fma(acc, x, c[i]) for i = N - 2 .. 0.
template <std::size_t N, std::size_t... I>
inline double horner_unrolled(const std::array<double, N>& c, double x, std::index_sequence<I...>) {
  double acc = c[N - 1];
  ((acc = std::fma(acc, x, c[N - 2 - I])), ...);
  return acc;
}
template <std::size_t N>
inline double horner(const std::array<double, N>& c, double x) {
  return horner_unrolled(c, x, std::make_index_sequence<N - 1>{});
}

// Wichura, M. J. (1988) Algorithm AS 241: The percentage points of the normal distribution.
// Applied Statistics 37(3), 477-484. PPND16 coefficients, lowest order first.
constexpr std::array<double, 8> kA = {3.3871328727963666080e+0, 1.3314166789178437745e+2, 1.9715909503065514427e+3,
                                      1.3731693765509461125e+4, 4.5921953931549871457e+4, 6.7265770927008700853e+4,
                                      3.3430575583588128105e+4, 2.5090809287301226727e+3};
constexpr std::array<double, 8> kB = {1.0,
                                      4.2313330701600911252e+1, 6.8718700749205790830e+2, 5.3941960214247511077e+3,
                                      2.1213794301586595867e+4, 3.9307895800092710610e+4, 2.8729085735721942674e+4,
                                      5.2264952788528545610e+3};
constexpr std::array<double, 8> kC = {1.42343711074968357734e+0, 4.63033784615654529590e+0, 5.76949722146069140550e+0,
                                      3.64784832476320460504e+0, 1.27045825245236838258e+0, 2.41780725177450611770e-1,
                                      2.27238449892691845833e-2, 7.74545014278341407640e-4};
constexpr std::array<double, 8> kD = {1.0,
                                      2.05319162663775882187e+0, 1.67638483018380384940e+0, 6.89767334985100004550e-1,
                                      1.48103976427480074590e-1, 1.51986665636164571966e-2, 5.47593808499534494600e-4,
                                      1.05075007164441684324e-9};
constexpr std::array<double, 8> kE = {6.65790464350110377720e+0, 5.46378491116411436990e+0, 1.78482653991729133580e+0,
                                      2.96560571828504891230e-1, 2.65321895265761230930e-2, 1.24266094738807843860e-3,
                                      2.71155556874348757815e-5, 2.01033439929228813265e-7};
constexpr std::array<double, 8> kF = {1.0,
                                      5.99832206555887937690e-1, 1.36929880922735805310e-1, 1.48753612908506148525e-2,
                                      7.86869131145613259100e-4, 1.84631831751005468180e-5, 1.42151175831644588870e-7,
                                      2.04426310338993978564e-15};

// The tail branch of standard_normal_quantile for p in (0, 1) with |p - 0.5| > 0.425 (also
// evaluated, and discarded, for central p by the batch below): log by simd_math (fdlibm's method,
// within 2 ulp of std::log), so the scalar and the vector loop give the same bits and the draws do
// not depend on the platform's libm (session 23; std::log before, one element at a time).
inline double tail_value(double p, double q) {
  double r = q < 0.0 ? p : 1.0 - p;  // 1 - p is exact for p >= 0.5 (Sterbenz lemma)
  r = std::sqrt(-simd_math::log(r));
  const double value = r <= 5.0 ? horner(kC, r - 1.6) / horner(kD, r - 1.6)   // min(p, 1-p) >= exp(-25)
                                : horner(kE, r - 5.0) / horner(kF, r - 5.0);  // far tails
  return q < 0.0 ? -value : value;
}

}  // namespace

double standard_normal_quantile(double p) {
  if (std::isnan(p) || p < 0.0 || p > 1.0) return std::numeric_limits<double>::quiet_NaN();
  if (p == 0.0) return -std::numeric_limits<double>::infinity();
  if (p == 1.0) return std::numeric_limits<double>::infinity();
  const double q = p - 0.5;
  if (std::fabs(q) <= 0.425) {  // 0.075 <= p <= 0.925
    const double r = std::fma(-q, q, 0.180625);
    return q * horner(kA, r) / horner(kB, r);
  }
  return tail_value(p, q);
}

namespace {

// standard_normal_quantiles over a padded batch of kWidth elements (padding p = 0.5): both branches
// in one loop with a fixed trip count, so it vectorises at full width, then a select.
template <int kWidth>
void quantiles_padded(const double* p, double* z, int n) {
  double pp[kWidth], zz[kWidth];
  for (int i = 0; i < kWidth; ++i) pp[i] = i < n ? p[i] : 0.5;
#pragma omp simd
  for (int i = 0; i < kWidth; ++i) {
    const double pi = pp[i] > 0.0 && pp[i] < 1.0 ? pp[i] : 0.5;  // keeps the tail's log finite
    const double q = pi - 0.5;
    const double r = std::fma(-q, q, 0.180625);
    const double central = q * horner(kA, r) / horner(kB, r);
    zz[i] = std::fabs(q) <= 0.425 ? central : tail_value(pi, q);
  }
  for (int i = 0; i < n; ++i) z[i] = p[i] > 0.0 && p[i] < 1.0 ? zz[i] : standard_normal_quantile(p[i]);
}

}  // namespace

void standard_normal_quantiles(const double* p, double* z, int n) {
  TOUCHDOWN_CHECK(n >= 0 && n <= kMaxQuantileBatch, n);
  // Both branches for the batch padded to 8 or 16 elements (the sensors draw 6 at a time), the same
  // operations as standard_normal_quantile per element, then a select. p outside (0, 1) or NaN
  // (never from u01_open_53) takes the scalar function. The tails, 15 % of the draws, went one at
  // a time through the scalar function and std::log until session 23; this batch (with the padding
  // to 8) took about 6 % off a campaign's CPU (docs/campaign_runner.md, session 23).
  static_assert(kMaxQuantileBatch == 16);
  if (n <= 8) quantiles_padded<8>(p, z, n);
  else quantiles_padded<16>(p, z, n);
}

}  // namespace touchdown::core
