// Counter-based RNG: known answers (Philox4x64-10, FNV-1a, normal quantile), purity, stream and
// run independence, and uniformity / normality with thresholds from stated significance levels.
#include "campaigns/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <vector>

namespace touchdown::campaigns {
namespace {

// Kolmogorov-Smirnov critical value for n samples at significance alpha, asymptotic form
// sqrt(-ln(alpha / 2) / (2 n)) (e.g. Stephens 1974; accurate for n >= 100). Tests use
// alpha = 0.001 with fixed seeds, so they are deterministic and a correct generator passes
// with 99.9 % confidence per test.
double ks_critical(double alpha, std::size_t n) { return std::sqrt(-std::log(alpha / 2) / (2.0 * static_cast<double>(n))); }
constexpr double kAlpha = 1e-3;
// Two-sided normal quantile for kAlpha, Phi^-1(1 - 0.0005).
constexpr double kZ = 3.2905267314919255;

template <typename Cdf>
double ks_statistic(std::vector<double> x, Cdf cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, f - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - f});
  }
  return d;
}

// Chi-square quantile by the Wilson-Hilferty approximation (Johnson, Kotz, Balakrishnan,
// Continuous Univariate Distributions vol. 1, eq. 18.24; relative error < 1e-3 for k >= 10).
double chi2_critical(double k, double z_upper) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z_upper * std::sqrt(c), 3);
}
constexpr double kZUpper = 3.090232306167814;  // Phi^-1(1 - 0.001), one-sided chi-square at kAlpha

TEST(Fnv1a, MatchesReferenceTestVectors) {
  // FNV reference test vectors (Landon Curt Noll's fnv test suite, FNV-1a 64-bit).
  EXPECT_EQ(fnv1a_64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a_64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a_64("foobar"), 0x85944171f73967e8ULL);
  static_assert(stream_id("a") == 0xaf63dc4c8601ec8cULL, "stream ids are compile-time constants");
}

TEST(Philox4x64_10, MatchesRandom123KnownAnswerVectors) {
  // Random123 1.14 distribution, examples/kat_vectors, lines "philox4x64 10 ..." (counter[4],
  // key[2], expected[4]); the same three vectors are reproduced in E. Sarmas' philox.py test.
  struct Kat {
    std::array<std::uint64_t, 4> ctr;
    std::array<std::uint64_t, 2> key;
    std::array<std::uint64_t, 4> expected;
  };
  const Kat kats[] = {
      {{0, 0, 0, 0}, {0, 0}, {0x16554d9eca36314cULL, 0xdb20fe9d672d0fdcULL, 0xd7e772cee186176bULL, 0x7e68b68aec7ba23bULL}},
      {{~0ULL, ~0ULL, ~0ULL, ~0ULL},
       {~0ULL, ~0ULL},
       {0x87b092c3013fe90bULL, 0x438c3c67be8d0224ULL, 0x9cc7d7c69cd777b6ULL, 0xa09caebf594f0ba0ULL}},
      {{0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL, 0xa4093822299f31d0ULL, 0x082efa98ec4e6c89ULL},
       {0x452821e638d01377ULL, 0xbe5466cf34e90c6cULL},
       {0xa528f45403e61d95ULL, 0x38c72dbd566e9788ULL, 0xa5a1610e72fd18b5ULL, 0x57bd43b5e52b7fe6ULL}},
  };
  for (const auto& kat : kats) EXPECT_EQ(philox4x64_10(kat.ctr, kat.key), kat.expected);
}

TEST(RunRandom, BlockIsPhiloxOfSeedStreamRunAndCounter) {
  const RunRandom rng(0x452821e638d01377ULL, 0x243f6a8885a308d3ULL, 0xbe5466cf34e90c6cULL);
  // counter {i_run, counter, 0, 0}, key {seed, stream}
  EXPECT_EQ(rng.block(0x13198a2e03707344ULL),
            philox4x64_10({0x243f6a8885a308d3ULL, 0x13198a2e03707344ULL, 0, 0}, {0x452821e638d01377ULL, 0xbe5466cf34e90c6cULL}));
}

TEST(U01Open53, NeverZeroOrOneAndHas53BitSteps) {
  constexpr double kStep = 1.0 / 9007199254740992.0;  // 2^-53
  EXPECT_EQ(u01_open_53(0), 0.5 * kStep);
  EXPECT_EQ(u01_open_53(2047), 0.5 * kStep);  // low 11 bits are dropped
  EXPECT_EQ(u01_open_53(1ULL << 11), kStep);
  EXPECT_EQ(u01_open_53(~0ULL), 1.0 - kStep);
  EXPECT_LT(u01_open_53(~0ULL), 1.0);
  EXPECT_EQ(u01_open_53(1ULL << 63), 0.5);
}

TEST(RunRandom, IsAPureFunctionOfItsArguments) {
  const RunRandom a(42, 7, stream_id("dry_mass_kg"));
  const RunRandom b(42, 7, stream_id("dry_mass_kg"));
  // Reading in a different order, or re-reading, gives the same values.
  const double a3 = a.uniform(3);
  const double a0 = a.uniform(0);
  EXPECT_EQ(b.uniform(0), a0);
  EXPECT_EQ(b.uniform(3), a3);
  EXPECT_EQ(a.uniform(3), a3);
  EXPECT_EQ(a.normal(5), b.normal(5));
  // Any change of seed, run, stream or counter changes the value.
  EXPECT_NE(RunRandom(43, 7, stream_id("dry_mass_kg")).uniform(0), a0);
  EXPECT_NE(RunRandom(42, 8, stream_id("dry_mass_kg")).uniform(0), a0);
  EXPECT_NE(RunRandom(42, 7, stream_id("dry_mass_kg2")).uniform(0), a0);
  EXPECT_NE(a.uniform(1), a0);
}

TEST(RunRandom, UniformsOverCountersPassKolmogorovSmirnov) {
  constexpr std::size_t kN = 100000;
  const RunRandom rng(20261213, 0, stream_id("ks"));
  std::vector<double> u(kN);
  for (std::size_t i = 0; i < kN; ++i) u[i] = rng.uniform(i);
  for (const double x : u) ASSERT_TRUE(x > 0.0 && x < 1.0);
  EXPECT_LT(ks_statistic(u, [](double x) { return x; }), ks_critical(kAlpha, kN));
}

TEST(RunRandom, UniformsOverRunsAndStreamsPassKolmogorovSmirnov) {
  // The sampler reads counter 0 of each (run, stream): the values across runs, and across
  // streams, must be uniform too.
  constexpr std::size_t kN = 50000;
  std::vector<double> over_runs(kN), over_streams(kN);
  for (std::size_t i = 0; i < kN; ++i) {
    over_runs[i] = RunRandom(1, i, stream_id("wind_speed_mps")).uniform(0);
    over_streams[i] = RunRandom(1, 0, stream_id("p" + std::to_string(i))).uniform(0);
  }
  EXPECT_LT(ks_statistic(over_runs, [](double x) { return x; }), ks_critical(kAlpha, kN));
  EXPECT_LT(ks_statistic(over_streams, [](double x) { return x; }), ks_critical(kAlpha, kN));
}

TEST(RunRandom, UniformHistogramPassesChiSquare) {
  constexpr std::size_t kN = 200000;
  constexpr std::size_t kBins = 100;
  std::vector<double> count(kBins, 0.0);
  const RunRandom rng(99, 3, stream_id("chi2"));
  for (std::size_t i = 0; i < kN; ++i) count[static_cast<std::size_t>(rng.uniform(i) * kBins)] += 1;
  const double expected = static_cast<double>(kN) / kBins;
  double chi2 = 0;
  for (const double c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, chi2_critical(kBins - 1, kZUpper));
}

TEST(RunRandom, NeighbouringRunsAndStreamsAreUncorrelated) {
  // Pearson correlation of paired draws; under independence r * sqrt(n) is asymptotically N(0, 1).
  constexpr std::size_t kN = 50000;
  auto correlation = [](const std::vector<double>& x, const std::vector<double>& y) {
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
    mx /= static_cast<double>(x.size());
    my /= static_cast<double>(y.size());
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      sxy += (x[i] - mx) * (y[i] - my);
      sxx += (x[i] - mx) * (x[i] - mx);
      syy += (y[i] - my) * (y[i] - my);
    }
    return sxy / std::sqrt(sxx * syy);
  };
  std::vector<double> a(kN), next_run(kN), other_stream(kN), next_counter(kN);
  for (std::size_t i = 0; i < kN; ++i) {
    a[i] = RunRandom(5, i, stream_id("engine_thrust_scale[0]")).uniform(0);
    next_run[i] = RunRandom(5, i + 1, stream_id("engine_thrust_scale[0]")).uniform(0);
    other_stream[i] = RunRandom(5, i, stream_id("engine_thrust_scale[1]")).uniform(0);
    next_counter[i] = RunRandom(5, i, stream_id("engine_thrust_scale[0]")).uniform(1);
  }
  const double limit = kZ / std::sqrt(static_cast<double>(kN));
  EXPECT_LT(std::fabs(correlation(a, next_run)), limit);
  EXPECT_LT(std::fabs(correlation(a, other_stream)), limit);
  EXPECT_LT(std::fabs(correlation(a, next_counter)), limit);
}

TEST(StandardNormalQuantile, MatchesTabulatedValuesAndInvertsTheCdf) {
  // Tabulated percentage points (Abramowitz & Stegun table 26.5; 16 digits from Wichura 1988).
  constexpr double kTabTol = 1e-15;  // AS241 is accurate to about 1e-16 relative
  EXPECT_NEAR(standard_normal_quantile(0.975), 1.959963984540054, kTabTol * 2);
  EXPECT_NEAR(standard_normal_quantile(0.025), -1.959963984540054, kTabTol * 2);
  EXPECT_NEAR(standard_normal_quantile(0.999), 3.090232306167814, kTabTol * 4);
  EXPECT_EQ(standard_normal_quantile(0.5), 0.0);
  EXPECT_EQ(standard_normal_quantile(0.0), -INFINITY);
  EXPECT_EQ(standard_normal_quantile(1.0), INFINITY);
  EXPECT_TRUE(std::isnan(standard_normal_quantile(1.5)));
  // Round trip through erfc, an independent implementation, over all three AS241 regions
  // (central, intermediate, far tail beyond exp(-25)). Relative tolerance: a few ulps of
  // Phi^-1 plus erfc's own error amplified by 1/(x phi(x)) ~ 1 near p = 1e-300.
  constexpr double kRoundTripRelTol = 1e-13;
  for (const double p : {1e-300, 1e-100, 1e-20, 1e-12, 1e-6, 0.01, 0.07, 0.2, 0.5, 0.8, 0.93, 0.99, 1 - 1e-9}) {
    const double z = standard_normal_quantile(p);
    EXPECT_NEAR(standard_normal_cdf(z), p, kRoundTripRelTol * std::min(p, 1 - p) + 1e-300) << "p = " << p;
  }
}

TEST(StandardNormalQuantile, BatchIsBitForBitTheScalarFunction) {
  // The vectorised batch against the scalar function: every branch (central, intermediate tail,
  // far tail on both sides), the branch boundaries 0.075 / 0.925 and their neighbours, the special
  // values (0, 1, NaN, outside [0, 1]) and every batch length, in every position of the batch.
  std::vector<double> p = {0.5, 0.075, 0.925, std::nextafter(0.075, 0.0), std::nextafter(0.925, 1.0), 1e-300, 1e-20,
                           0.01, 0.3, 0.7, 0.99, 1 - 1e-12, 0.0, 1.0, NAN, -0.1, 1.5, 0x1.0p-54, 1 - 0x1.0p-53};
  const RunRandom rng(3, 5, stream_id("quantile batch"));
  for (std::uint64_t c = 0; c < 2000; ++c) p.push_back(rng.uniform(c));
  for (int n = 0; n <= touchdown::campaigns::kMaxQuantileBatch; ++n) {
    for (std::size_t start = 0; start + static_cast<std::size_t>(n) <= p.size(); start += 7) {
      double z[touchdown::campaigns::kMaxQuantileBatch + 1];
      z[n] = -99.0;
      touchdown::campaigns::standard_normal_quantiles(p.data() + start, z, n);
      for (int i = 0; i < n; ++i) {
        const double want = standard_normal_quantile(p[start + static_cast<std::size_t>(i)]);
        if (std::isnan(want)) {
          EXPECT_TRUE(std::isnan(z[i])) << p[start + static_cast<std::size_t>(i)];
        } else {
          EXPECT_EQ(std::bit_cast<std::uint64_t>(z[i]), std::bit_cast<std::uint64_t>(want))
              << "p = " << p[start + static_cast<std::size_t>(i)] << ", n = " << n;
        }
      }
      EXPECT_EQ(z[n], -99.0) << "wrote past n";
    }
  }
}

TEST(RunRandom, NormalsPassKolmogorovSmirnovAndMomentChecks) {
  constexpr std::size_t kN = 100000;
  const RunRandom rng(7, 11, stream_id("normal"));
  std::vector<double> z(kN);
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    z[i] = rng.normal(i);
    sum += z[i];
    sum2 += z[i] * z[i];
  }
  EXPECT_LT(ks_statistic(z, standard_normal_cdf), ks_critical(kAlpha, kN));
  const double n = static_cast<double>(kN);
  // Mean: standard error 1 / sqrt(n). Variance: standard error sqrt(2 / n) (normal data).
  EXPECT_LT(std::fabs(sum / n), kZ / std::sqrt(n));
  EXPECT_LT(std::fabs(sum2 / n - 1.0), kZ * std::sqrt(2.0 / n));
}

TEST(RunRandom, BernoulliAndIndexFollowTheirProbabilities) {
  constexpr std::size_t kN = 100000;
  const RunRandom rng(3, 1, stream_id("events"));
  constexpr double kP = 0.03;
  std::size_t hits = 0;
  constexpr std::size_t kEngines = 9;
  std::vector<double> count(kEngines, 0.0);
  for (std::size_t i = 0; i < kN; ++i) {
    hits += rng.bernoulli(i, kP) ? 1 : 0;
    const std::size_t e = rng.index(i, kEngines);
    ASSERT_LT(e, kEngines);
    count[e] += 1;
  }
  const double n = static_cast<double>(kN);
  EXPECT_LT(std::fabs(static_cast<double>(hits) / n - kP), kZ * std::sqrt(kP * (1 - kP) / n));
  double chi2 = 0;
  for (const double c : count) chi2 += (c - n / kEngines) * (c - n / kEngines) / (n / kEngines);
  // 8 degrees of freedom: chi-square 0.999 quantile 26.12 (tables, e.g. NIST/SEMATECH e-Handbook 1.3.6.7.4).
  EXPECT_LT(chi2, 26.124);
  EXPECT_FALSE(rng.bernoulli(0, 0.0));
  EXPECT_TRUE(rng.bernoulli(0, 1.0));
  EXPECT_EQ(rng.index(0, 1), 0U);
}

}  // namespace
}  // namespace touchdown::campaigns
