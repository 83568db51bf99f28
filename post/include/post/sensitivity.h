#pragma once
/// Sensitivity ranking of dispersed parameters against an outcome by Spearman rank correlation
/// (issue 6; docs/report_statistics.md). Pure functions over arrays.
///
/// Spearman's rho is Pearson's correlation of the ranks, with tied values given the average of
/// the ranks they span (C. Spearman, 1904, Am. J. Psychol. 15:72-101; tie handling as in
/// M. G. Kendall, "Rank Correlation Methods", 1948, ch. 3). It measures monotone association, so
/// it is invariant to any strictly increasing transform of either variable and does not assume
/// linearity or normality. The confidence interval uses Fisher's z = atanh(rho) with the
/// Spearman-specific variance 1.06 / (n - 3) of E. C. Fieller, H. O. Hartley and E. S. Pearson
/// (1957), "Tests for rank correlation coefficients. I", Biometrika 44:470-481 (valid for
/// |rho| <= 0.8 and n >= 10; wider intervals are conservative approximations beyond that).
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "post/landing_stats.h"

namespace touchdown::post {

/// Ranks 1..n of `values` (all finite), ties given their average rank.
/// Throws std::logic_error on a non-finite value.
std::vector<double> average_ranks(std::span<const double> values);

/// Spearman correlation of one parameter with one outcome.
struct RankCorrelation {
  std::string parameter;               ///< parameter column name (with its unit suffix)
  std::size_t n = 0;                   ///< pairs with both values finite
  std::optional<double> rho;           ///< Spearman's rho in [-1, 1]; null if n < 3 or a column is constant
  std::optional<double> p_value;       ///< two-sided, H0: rho = 0, Fisher z; null if n < 4
  std::optional<Interval> ci95;        ///< 95 % interval on rho, Fisher z; null if n < 4
};

/// Spearman's rho of (x[i], y[i]) over the pairs where both are finite, with the Fisher-z p-value
/// z sqrt((n - 3) / 1.06) and 95 % interval tanh(atanh(rho) -+ 1.959964 sqrt(1.06 / (n - 3))).
/// Precondition x.size() == y.size() (std::logic_error). `parameter` is copied into the result.
RankCorrelation spearman_correlation(std::span<const double> x, std::span<const double> y,
                                     const std::string& parameter = "");

/// A named column of per-run values [n_runs], e.g. a dispersed parameter. The span must outlive
/// the call that reads it.
struct NamedColumn {
  std::string name;                ///< key in summary.json, with its unit suffix (e.g. "wind_speed_mps")
  std::span<const double> values;  ///< [n_runs] values; non-finite entries are missing
};

/// Ranking of every parameter against one outcome.
/// Fewest finite pairs for a parameter to rank among the others (the Fisher-z interval's validity,
/// n >= 10, file comment); parameters with fewer rank after them, still by |rho|.
inline constexpr std::size_t kMinRankedPairs = 10;

struct SensitivityRanking {
  std::string outcome;                   ///< outcome name (with unit suffix, e.g. "miss_distance_m")
  /// sorted by |rho| descending, those with n < kMinRankedPairs after the others; null rho last,
  /// ties by name
  std::vector<RankCorrelation> entries;
  std::vector<std::string> warnings;     ///< e.g. constant columns, too few pairs
};

/// Spearman's rho of each parameter column with `outcome` [n_runs], ranked by |rho|. No
/// multiple-comparison correction is applied (the ranking is descriptive). Precondition: every
/// column has outcome.size() values (std::logic_error).
SensitivityRanking rank_sensitivity(const std::string& outcome_name, std::span<const NamedColumn> parameters,
                                    std::span<const double> outcome);

}  // namespace touchdown::post
