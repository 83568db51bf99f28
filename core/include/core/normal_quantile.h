#pragma once
/// The standard normal distribution's quantile (inverse CDF) and CDF, for the counter-based
/// random numbers (campaigns/rng.h) and the sensor models' batched draws (core/imu_model.h).
/// Moved from campaigns/rng.h in session 21, unchanged.

namespace touchdown::core {

/// Inverse of the standard normal CDF, Phi^-1(p) for p in (0, 1): Wichura's algorithm AS 241
/// PPND16 (Applied Statistics 37(3), 1988, pp. 477-484), relative accuracy about 1e-16. Uses only
/// +, -, *, /, fused multiply-adds, sqrt and simd_math::log (core/simd_math.h: fdlibm's log in
/// IEEE arithmetic, since session 23; the libm's std::log before), so results are identical on
/// every IEEE-754 platform. Returns -inf for p = 0, +inf for p = 1, NaN for p outside [0, 1] or NaN.
double standard_normal_quantile(double p);

/// z[i] = standard_normal_quantile(p[i]) for i < n, bit for bit, for arrays: the central branch
/// (|p - 0.5| <= 0.425, 85 % of draws) and the tail branch for all elements in one vectorised loop
/// (the same operations as the scalar function), then a select; the scalar function only for p
/// outside (0, 1).
/// n <= kMaxQuantileBatch.
inline constexpr int kMaxQuantileBatch = 16;
void standard_normal_quantiles(const double* p, double* z, int n);

/// Standard normal CDF Phi(x) = erfc(-x / sqrt(2)) / 2 (std::erfc; accurate in both tails
/// because erfc keeps relative precision for small results).
double standard_normal_cdf(double x);

}  // namespace touchdown::core
