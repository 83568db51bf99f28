#include "post/sensitivity.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/error.h"

namespace touchdown::post {
namespace {

// Variance factor of atanh(rho_s) for Spearman's rho (Fieller, Hartley and Pearson 1957).
constexpr double kSpearmanFisherVariance = 1.06;

}  // namespace

std::vector<double> average_ranks(std::span<const double> values) {
  const std::size_t n = values.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = 0; i < n; ++i) TOUCHDOWN_CHECK(std::isfinite(values[i]), "value", i, "=", values[i]);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(n);
  std::size_t start = 0;
  while (start < n) {
    std::size_t end = start + 1;
    while (end < n && values[order[end]] == values[order[start]]) ++end;
    // Positions start..end-1 hold ranks start+1..end: their average is (start + 1 + end) / 2.
    const double rank = 0.5 * static_cast<double>(start + 1 + end);
    for (std::size_t k = start; k < end; ++k) ranks[order[k]] = rank;
    start = end;
  }
  return ranks;
}

RankCorrelation spearman_correlation(std::span<const double> x, std::span<const double> y,
                                     const std::string& parameter) {
  TOUCHDOWN_CHECK(x.size() == y.size(), x.size(), y.size());
  RankCorrelation result;
  result.parameter = parameter;
  std::vector<double> xs, ys;
  xs.reserve(x.size());
  ys.reserve(y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      xs.push_back(x[i]);
      ys.push_back(y[i]);
    }
  }
  result.n = xs.size();
  if (result.n < 3) return result;
  const std::vector<double> rx = average_ranks(xs);
  const std::vector<double> ry = average_ranks(ys);
  // Mean rank is (n + 1) / 2 exactly, with or without ties.
  const double mean_rank = 0.5 * static_cast<double>(result.n + 1);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < result.n; ++i) {
    const double dx = rx[i] - mean_rank;
    const double dy = ry[i] - mean_rank;
    sxy += dx * dy;
    sxx += dx * dx;
    syy += dy * dy;
  }
  if (sxx == 0.0 || syy == 0.0) return result;  // a constant column: rho undefined
  const double rho = std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
  result.rho = rho;
  if (result.n < 4) return result;
  const double se = std::sqrt(kSpearmanFisherVariance / static_cast<double>(result.n - 3));
  const double z = std::atanh(rho);  // +-inf for |rho| = 1: p = 0, interval [rho, rho]
  result.p_value = std::erfc(std::fabs(z) / se / std::sqrt(2.0));
  const double z_crit = normal_quantile(0.975);
  result.ci95 = Interval{std::tanh(z - z_crit * se), std::tanh(z + z_crit * se)};
  return result;
}

SensitivityRanking rank_sensitivity(const std::string& outcome_name, std::span<const NamedColumn> parameters,
                                    std::span<const double> outcome) {
  SensitivityRanking ranking;
  ranking.outcome = outcome_name;
  for (const NamedColumn& column : parameters) {
    TOUCHDOWN_CHECK(column.values.size() == outcome.size(), column.name, column.values.size(), outcome.size());
    RankCorrelation entry = spearman_correlation(column.values, outcome, column.name);
    if (!entry.rho) {
      ranking.warnings.push_back("sensitivity of " + outcome_name + " to " + column.name + ": " +
                                 (entry.n < 3 ? std::to_string(entry.n) + " finite pair(s), need 3"
                                              : std::string("a column is constant")) +
                                 ", so rho is null");
    }
    ranking.entries.push_back(std::move(entry));
  }
  // Parameters with fewer than kMinRankedPairs finite pairs (e.g. the start of a second GNSS
  // outage, drawn only in the few runs that have one) rank after the rest: with four pairs a rho
  // of 0.8 means nothing, and it headed the ranking of a 200-run campaign.
  const auto reliable = [](const RankCorrelation& e) { return e.n >= kMinRankedPairs; };
  std::stable_sort(ranking.entries.begin(), ranking.entries.end(),
                   [&](const RankCorrelation& a, const RankCorrelation& b) {
                     if (a.rho.has_value() != b.rho.has_value()) return a.rho.has_value();
                     if (reliable(a) != reliable(b)) return reliable(a);
                     if (a.rho && std::fabs(*a.rho) != std::fabs(*b.rho)) return std::fabs(*a.rho) > std::fabs(*b.rho);
                     return a.parameter < b.parameter;
                   });
  return ranking;
}

}  // namespace touchdown::post
