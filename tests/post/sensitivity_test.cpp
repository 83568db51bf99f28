// Tests of post/sensitivity.h: average ranks, Spearman's rho against hand computations (with
// ties), invariance under monotone transforms, independent and correlated normal samples against
// their known population values with tolerances from the sampling distribution, ranking order.
#include "post/sensitivity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace touchdown::post {
namespace {

class NormalSource {  // Box-Muller over std::mt19937_64 (portable sequence)
 public:
  explicit NormalSource(std::uint64_t seed) : rng_(seed) {}
  double normal() {
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 rng_;
};

TEST(AverageRanks, TiesShareTheMeanOfTheirRanks) {
  const std::vector<double> x = {10.0, 20.0, 20.0, 5.0, 20.0, 7.0};
  // Sorted: 5 (1), 7 (2), 10 (3), 20 20 20 (4, 5, 6 -> 5).
  EXPECT_EQ(average_ranks(x), (std::vector<double>{3.0, 5.0, 5.0, 1.0, 5.0, 2.0}));
  EXPECT_THROW(average_ranks(std::vector<double>{1.0, std::numeric_limits<double>::quiet_NaN()}), std::logic_error);
}

TEST(SpearmanCorrelation, MatchesHandComputationWithTies) {
  // x ranks (1, 2.5, 2.5, 4, 5), y ranks (2, 1, 4, 3, 5), mean rank 3:
  // sum dx dy = 2 + 1 - 0.5 + 0 + 4 = 6.5, sum dx^2 = 9.5, sum dy^2 = 10,
  // rho = 6.5 / sqrt(95) = 0.66688593... (the no-ties shortcut 1 - 6 sum d^2 / (n (n^2 - 1)) would
  // give 0.675, so this checks that ties use Pearson-on-ranks).
  const std::vector<double> x = {1.0, 2.0, 2.0, 3.0, 4.0};
  const std::vector<double> y = {2.0, 1.0, 4.0, 3.0, 5.0};
  const RankCorrelation r = spearman_correlation(x, y, "x");
  ASSERT_TRUE(r.rho.has_value());
  constexpr double kTol = 1e-14;  // exact arithmetic on small integers and halves
  EXPECT_NEAR(*r.rho, 6.5 / std::sqrt(95.0), kTol);
  EXPECT_EQ(r.n, 5u);
  EXPECT_EQ(r.parameter, "x");
  // Fisher z with Fieller-Hartley-Pearson variance 1.06 / (n - 3).
  const double z = std::atanh(6.5 / std::sqrt(95.0));
  const double se = std::sqrt(1.06 / 2.0);
  ASSERT_TRUE(r.ci95.has_value() && r.p_value.has_value());
  EXPECT_NEAR(r.ci95->lower, std::tanh(z - 1.959963984540054 * se), 1e-12);
  EXPECT_NEAR(r.ci95->upper, std::tanh(z + 1.959963984540054 * se), 1e-12);
  EXPECT_NEAR(*r.p_value, std::erfc(z / se / std::sqrt(2.0)), 1e-12);
}

TEST(SpearmanCorrelation, MatchesTheNoTiesFormulaWithoutTies) {
  // Without ties rho = 1 - 6 sum d^2 / (n (n^2 - 1)) (Spearman 1904). d = (0, -2, 1, 1, 0, 0):
  // sum d^2 = 6, n = 6: rho = 1 - 36 / 210 = 0.828571...
  const std::vector<double> x = {1.1, 2.2, 3.3, 4.4, 5.5, 6.6};
  const std::vector<double> y = {0.1, 3.0, 1.0, 2.0, 8.0, 9.0};
  const RankCorrelation r = spearman_correlation(x, y);
  EXPECT_NEAR(*r.rho, 1.0 - 36.0 / 210.0, 1e-14);
}

TEST(SpearmanCorrelation, IsInvariantUnderMonotoneTransforms) {
  NormalSource source(3);
  std::vector<double> x, y, x_t, y_t;
  for (int i = 0; i < 300; ++i) {
    x.push_back(source.normal());
    y.push_back(x.back() + source.normal());
    x_t.push_back(std::exp(3.0 * x.back()));         // increasing
    y_t.push_back(-std::pow(y.back(), 3.0) - 1.0);  // decreasing: sign flips
  }
  const double rho = *spearman_correlation(x, y).rho;
  EXPECT_EQ(*spearman_correlation(x_t, y).rho, rho);  // same ranks, bit-identical
  EXPECT_EQ(*spearman_correlation(x_t, y_t).rho, -rho);
}

TEST(SpearmanCorrelation, IndependentColumnsAreNearZeroWithinTheirInterval) {
  constexpr std::size_t kN = 2000;
  NormalSource source(5);
  int ci_misses = 0;
  for (int column = 0; column < 20; ++column) {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < kN; ++i) {
      x.push_back(source.normal());
      y.push_back(source.normal());
    }
    const RankCorrelation r = spearman_correlation(x, y);
    // Under independence rho_s has sd 1 / sqrt(n - 1) (Kendall 1948): 4 sd bound.
    EXPECT_LT(std::fabs(*r.rho), 4.0 / std::sqrt(kN - 1.0));
    if (!(r.ci95->lower <= 0.0 && 0.0 <= r.ci95->upper)) ++ci_misses;
    EXPECT_GT(*r.p_value, 0.0);
    EXPECT_LE(*r.p_value, 1.0);
  }
  // 20 independent 95 % intervals: misses ~ Binomial(20, 0.05), P(misses >= 5) = 0.003.
  EXPECT_LE(ci_misses, 4);
}

TEST(SpearmanCorrelation, CorrelatedNormalsMatchThePopulationValue) {
  // For a bivariate normal with Pearson correlation r, rho_s = (6 / pi) asin(r / 2)
  // (K. Pearson, 1907; Kendall 1948, ch. 10). r = 0.6: rho_s = 0.58207.
  constexpr std::size_t kN = 3000;
  const double r = 0.6;
  NormalSource source(7);
  std::vector<double> x, y;
  for (std::size_t i = 0; i < kN; ++i) {
    const double z1 = source.normal(), z2 = source.normal();
    x.push_back(z1);
    y.push_back(r * z1 + std::sqrt(1.0 - r * r) * z2);
  }
  const RankCorrelation result = spearman_correlation(x, y);
  const double rho_population = 6.0 / std::numbers::pi * std::asin(r / 2.0);
  EXPECT_LT(result.ci95->lower, rho_population);
  EXPECT_GT(result.ci95->upper, rho_population);
  EXPECT_LT(*result.p_value, 1e-100);
}

TEST(SpearmanCorrelation, MissingAndDegenerateInputsGiveNulls) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const RankCorrelation few = spearman_correlation(std::vector<double>{1.0, nan, 3.0}, std::vector<double>{1.0, 2.0, nan});
  EXPECT_EQ(few.n, 1u);
  EXPECT_FALSE(few.rho.has_value());
  const RankCorrelation constant = spearman_correlation(std::vector<double>{2.0, 2.0, 2.0, 2.0, 2.0},
                                                        std::vector<double>{1.0, 2.0, 3.0, 4.0, 5.0});
  EXPECT_FALSE(constant.rho.has_value());
  const RankCorrelation three = spearman_correlation(std::vector<double>{1.0, 2.0, 3.0}, std::vector<double>{3.0, 1.0, 2.0});
  ASSERT_TRUE(three.rho.has_value());
  EXPECT_NEAR(*three.rho, -0.5, 1e-15);
  EXPECT_FALSE(three.p_value.has_value());  // Fisher z needs n >= 4
  const RankCorrelation perfect = spearman_correlation(std::vector<double>{1, 2, 3, 4, 5}, std::vector<double>{2, 4, 6, 8, 10});
  EXPECT_EQ(*perfect.rho, 1.0);
  EXPECT_EQ(*perfect.p_value, 0.0);
  EXPECT_EQ(perfect.ci95->lower, 1.0);
  EXPECT_THROW(spearman_correlation(std::vector<double>{1.0}, std::vector<double>{1.0, 2.0}), std::logic_error);
}

TEST(RankSensitivity, OrdersByAbsoluteRhoWithNullsLast) {
  constexpr std::size_t kN = 1000;
  NormalSource source(9);
  std::vector<double> wind_mps, thrust_n, noise, constant(kN, 1.0), miss_m;
  for (std::size_t i = 0; i < kN; ++i) {
    wind_mps.push_back(source.normal());
    thrust_n.push_back(source.normal());
    noise.push_back(source.normal());
    miss_m.push_back(3.0 * wind_mps.back() - 1.0 * thrust_n.back() + 0.5 * source.normal());
  }
  const std::vector<NamedColumn> parameters = {
      {"noise", noise}, {"constant_kg", constant}, {"thrust_n", thrust_n}, {"wind_speed_mps", wind_mps}};
  const SensitivityRanking ranking = rank_sensitivity("miss_distance_m", parameters, miss_m);
  EXPECT_EQ(ranking.outcome, "miss_distance_m");
  ASSERT_EQ(ranking.entries.size(), 4u);
  EXPECT_EQ(ranking.entries[0].parameter, "wind_speed_mps");
  EXPECT_GT(*ranking.entries[0].rho, 0.8);
  EXPECT_EQ(ranking.entries[1].parameter, "thrust_n");
  EXPECT_LT(*ranking.entries[1].rho, -0.2);  // negative driver ranks by |rho|
  EXPECT_EQ(ranking.entries[2].parameter, "noise");
  EXPECT_EQ(ranking.entries[3].parameter, "constant_kg");
  EXPECT_FALSE(ranking.entries[3].rho.has_value());
  ASSERT_EQ(ranking.warnings.size(), 1u);
  EXPECT_NE(ranking.warnings[0].find("constant_kg"), std::string::npos);
  const std::vector<double> short_outcome(kN - 1, 0.0);
  EXPECT_THROW(rank_sensitivity("x", parameters, short_outcome), std::logic_error);
}

TEST(RankSensitivity, ParametersWithFewPairsRankAfterTheRest) {
  // A parameter drawn only in a few runs (NaN elsewhere) can show |rho| = 1 by chance: it ranks
  // after every parameter with at least kMinRankedPairs pairs.
  constexpr std::size_t kN = 200;
  NormalSource source(4);
  std::vector<double> wind_mps, rare_s(kN, std::numeric_limits<double>::quiet_NaN()), miss_m;
  for (std::size_t i = 0; i < kN; ++i) {
    wind_mps.push_back(source.normal());
    miss_m.push_back(wind_mps.back() + 2.0 * source.normal());  // rho ~ 0.45
  }
  for (std::size_t i = 0; i < 5; ++i) rare_s[i] = miss_m[i];  // perfectly monotone on 5 runs
  const std::vector<NamedColumn> parameters = {{"rare_s", rare_s}, {"wind_speed_mps", wind_mps}};
  const SensitivityRanking ranking = rank_sensitivity("miss_distance_m", parameters, miss_m);
  ASSERT_EQ(ranking.entries.size(), 2u);
  EXPECT_EQ(ranking.entries[0].parameter, "wind_speed_mps");
  EXPECT_EQ(ranking.entries[1].parameter, "rare_s");
  EXPECT_EQ(ranking.entries[1].n, 5u);
  EXPECT_NEAR(*ranking.entries[1].rho, 1.0, 1e-12);
  EXPECT_LT(std::fabs(*ranking.entries[0].rho), 0.9);
}

}  // namespace
}  // namespace touchdown::post
