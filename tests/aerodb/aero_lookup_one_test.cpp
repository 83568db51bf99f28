// AeroTable::lookup_one has its own single-query path (the GNC calls it thousands of times per
// step); it must give the batched lookup's bits, clamp counts and errors for every axis layout.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "aerodb/aero_table.h"
#include "common/error.h"

namespace touchdown::aerodb {
namespace {

AeroAxis axis(std::string name, std::string units, std::vector<double> v) {
  return AeroAxis{std::move(name), std::move(units), "x", v, v};
}

// A table with random node values; `n_points` per axis (1 = the axis does not interpolate).
// Non-uniform axes get uneven spacing, so both index searches (uniform, binned) are exercised.
AeroTable random_table(const std::vector<int>& n_points, bool uniform, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), step(0.2, 1.0);
  const char* names[] = {"mach", "alpha_rad", "beta_rad", "altitude_m"};
  const char* units[] = {"1", "rad", "rad", "m"};
  std::vector<AeroAxis> axes;
  std::size_t n_nodes = 1;
  for (std::size_t a = 0; a < n_points.size(); ++a) {
    std::vector<double> v;
    double x = a == 0 ? 0.0 : -1.0;
    for (int i = 0; i < n_points[a]; ++i) {
      v.push_back(n_points[a] == 1 ? 0.0 : x);
      x += uniform ? 0.5 : step(gen);
    }
    n_nodes *= v.size();
    axes.push_back(axis(names[a], units[a], v));
  }
  const std::vector<std::string> coefficients = {"CA", "CN", "Cm"};
  std::vector<std::vector<double>> values(coefficients.size(), std::vector<double>(n_nodes));
  for (auto& c : values)
    for (double& v : c) v = u(gen);
  return AeroTable(std::move(axes), coefficients, values, AeroMetadata{});
}

TEST(AeroLookupOne, MatchesTheBatchedLookupBitForBitOnEveryAxisLayout) {
  std::mt19937_64 gen(5);
  const std::vector<std::vector<int>> layouts = {{1, 1, 1}, {5, 1, 1}, {1, 7, 1},    {6, 9, 1},
                                                 {4, 5, 3}, {3, 4, 1, 5}, {4, 3, 2, 3}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& layout : layouts) {
    for (bool uniform : {true, false}) {
      const AeroTable t = random_table(layout, uniform, gen);
      // Queries inside, on and beyond the grid, and NaN now and then.
      std::uniform_real_distribution<double> q(-2.0, 8.0);
      constexpr std::size_t kN = 300;
      std::vector<double> in[4];
      for (auto& v : in) {
        v.resize(kN);
        for (std::size_t i = 0; i < kN; ++i) v[i] = i % 37 == 5 ? nan : q(gen);
      }
      for (std::size_t a = 0; a < layout.size(); ++a)  // exact breakpoints too
        for (std::size_t i = 0; i < kN; i += 11) in[a][i] = t.axes()[a].values[i % t.axes()[a].values.size()];
      std::vector<std::vector<double>> batch(3, std::vector<double>(kN));
      std::vector<double*> out = {batch[0].data(), batch[1].data(), batch[2].data()};
      const std::size_t clamped_batch = t.lookup(kN, in[0].data(), in[1].data(), in[2].data(),
                                                 layout.size() == 4 ? in[3].data() : nullptr, out, OutOfRange::kClamp);
      std::size_t clamped_one = 0;
      for (std::size_t i = 0; i < kN; ++i) {
        std::vector<double> v(3);
        clamped_one += t.lookup_one(in[0][i], in[1][i], in[2][i], v, OutOfRange::kClamp, in[3][i]);
        for (std::size_t c = 0; c < 3; ++c)
          ASSERT_EQ(std::bit_cast<std::uint64_t>(v[c]), std::bit_cast<std::uint64_t>(batch[c][i]))
              << "layout size " << layout.size() << " uniform " << uniform << " query " << i << " coefficient " << c;
      }
      EXPECT_EQ(clamped_one, clamped_batch);
      bool interpolates = false;
      for (int n_points : layout) interpolates = interpolates || n_points > 1;
      if (interpolates) {
        EXPECT_GT(clamped_batch, 0u);  // the queries reach beyond the grid
      }
    }
  }
}

TEST(AeroLookupOne, ErrorPolicyThrowsForTheSameQueriesAsTheBatchedLookup) {
  std::mt19937_64 gen(9);
  const AeroTable t = random_table({5, 6, 1}, false, gen);
  const double hi_mach = t.axes()[0].values.back();
  std::vector<double> v(3);
  EXPECT_NO_THROW(t.lookup_one(hi_mach, 0.0, 0.0, v, OutOfRange::kError));
  EXPECT_THROW(t.lookup_one(std::nextafter(hi_mach, 1e9), 0.0, 0.0, v, OutOfRange::kError), WorkError);
  EXPECT_THROW(t.lookup_one(1.0, std::numeric_limits<double>::quiet_NaN(), 0.0, v, OutOfRange::kError), WorkError);
  // The axis that does not interpolate (beta, one point) is never out of range.
  EXPECT_NO_THROW(t.lookup_one(1.0, 0.0, 5.0, v, OutOfRange::kError));
}

}  // namespace
}  // namespace touchdown::aerodb
