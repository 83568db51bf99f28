// Multilinear batched lookup: nodes, between nodes, edges, beyond edges, degenerate axes, NaN,
// and agreement with a plain one-query-at-a-time implementation.
#include "aerodb/aero_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/error.h"

namespace touchdown::aerodb {
namespace {

using ::testing::HasSubstr;

// Multilinear interpolation reproduces a function linear in each variable up to round-off of a
// few dozen operations on O(10) values.
constexpr double kInterpTol = 1e-12;

AeroAxis axis(std::string name, std::string units, std::vector<double> v) {
  return AeroAxis{std::move(name), std::move(units), "x", v, v};
}

// f_c(m, a, b) = c + m + 2a - 3b + 0.5 m a b: linear in each variable, so multilinear
// interpolation is exact everywhere inside the grid.
double f(std::size_t c, double m, double a, double b) { return static_cast<double>(c) + m + 2 * a - 3 * b + 0.5 * m * a * b; }

AeroTable make_table(const std::vector<double>& mach, const std::vector<double>& alpha, const std::vector<double>& beta,
                     std::vector<std::string> names = {"CA", "CS", "CN", "Cl", "Cm", "Cn"}) {
  std::vector<std::vector<double>> values(names.size());
  for (std::size_t c = 0; c < names.size(); ++c)
    for (double m : mach)
      for (double a : alpha)
        for (double b : beta) values[c].push_back(f(c, m, a, b));
  return AeroTable({axis("mach", "1", mach), axis("alpha_rad", "rad", alpha), axis("beta_rad", "rad", beta)}, names, values,
                   AeroMetadata{});
}

const std::vector<double> kMachNonUniform = {0, 0.3, 0.6, 0.9, 1.1, 1.5, 2, 3, 5, 8};
const std::vector<double> kAlphaUniform = {0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
const std::vector<double> kBetaUniform = {-0.2, -0.1, 0, 0.1, 0.2};

TEST(AeroTable, IsExactAtGridNodes) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  std::vector<double> v(6);
  std::size_t node = 0;
  for (double m : kMachNonUniform)
    for (double a : kAlphaUniform)
      for (double b : kBetaUniform) {
        EXPECT_EQ(t.lookup_one(m, a, b, v, OutOfRange::kError), 0u);
        for (std::size_t c = 0; c < 6; ++c) {
          EXPECT_EQ(v[c], t.node_value(node, c)) << m << " " << a << " " << b;  // bitwise: the node value itself
          EXPECT_NEAR(v[c], f(c, m, a, b), kInterpTol);
        }
        ++node;
      }
}

TEST(AeroTable, IsLinearBetweenNodesInBatches) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> um(0, 8), ua(0, 3), ub(-0.2, 0.2);
  const std::size_t n = 1000;  // not a multiple of the kernel's block
  std::vector<double> m(n), a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = um(rng), a[i] = ua(rng), b[i] = ub(rng);
  std::vector<std::vector<double>> out(6, std::vector<double>(n));
  std::vector<double*> ptrs;
  for (auto& o : out) ptrs.push_back(o.data());
  EXPECT_EQ(t.lookup(n, m.data(), a.data(), b.data(), nullptr, ptrs, OutOfRange::kError), 0u);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t c = 0; c < 6; ++c) ASSERT_NEAR(out[c][i], f(c, m[i], a[i], b[i]), kInterpTol) << i;
}

TEST(AeroTable, SlopeAlongEachAxisIsTheCellsDerivativeAndTheValuesAreLookups) {
  // f is linear in each variable, so inside a cell the interpolant's derivative along an axis is
  // f's: df/dmach = 1 + a b / 2, df/dalpha = 2 + m b / 2, df/dbeta = -3 + m a / 2.
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> um(0, 8), ua(0, 3), ub(-0.2, 0.2);
  const std::size_t n = 300;  // more than one kernel block
  std::vector<double> m(n), a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = um(rng), a[i] = ua(rng), b[i] = ub(rng);
  auto columns = [&](std::vector<std::vector<double>>& store) {
    store.assign(6, std::vector<double>(n));
    std::vector<double*> ptrs;
    for (auto& o : store) ptrs.push_back(o.data());
    return ptrs;
  };
  std::vector<std::vector<double>> plain, values, slopes;
  const auto p_plain = columns(plain);
  ASSERT_EQ(t.lookup(n, m.data(), a.data(), b.data(), nullptr, p_plain, OutOfRange::kError), 0u);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto p_values = columns(values);
    const auto p_slopes = columns(slopes);
    ASSERT_EQ(t.lookup_with_slope(n, m.data(), a.data(), b.data(), nullptr, axis, p_values, p_slopes, OutOfRange::kError), 0u);
    for (std::size_t i = 0; i < n; ++i) {
      const double want = axis == 0 ? 1 + 0.5 * a[i] * b[i] : axis == 1 ? 2 + 0.5 * m[i] * b[i] : -3 + 0.5 * m[i] * a[i];
      for (std::size_t c = 0; c < 6; ++c) {
        ASSERT_EQ(values[c][i], plain[c][i]) << "axis " << axis << " query " << i;
        ASSERT_NEAR(slopes[c][i], want, 1e-9) << "axis " << axis << " query " << i;
      }
    }
  }
}

TEST(AeroTable, SlopeIsZeroWhereClampedOrDegenerateAndNanForNan) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform, {"CN"});
  const std::vector<double> m = {1, 1, -1, 1}, a = {4, -1, 1, std::nan("")}, b = {0, 0, 0, 0};
  std::vector<double> v(4), d(4);
  std::vector<double*> pv{v.data()}, pd{d.data()};
  EXPECT_EQ(t.lookup_with_slope(4, m.data(), a.data(), b.data(), nullptr, 1, pv, pd, OutOfRange::kClamp), 3u);
  EXPECT_EQ(d[0], 0.0);                         // alpha above the range: flat
  EXPECT_EQ(d[1], 0.0);                         // below it
  EXPECT_NEAR(d[2], 2 + 0.5 * 0 * 0, 1e-9);     // clamped in Mach only: the alpha slope at Mach 0
  EXPECT_TRUE(std::isnan(v[3]) && std::isnan(d[3]));
  // A one-point axis: the table is constant along it.
  const AeroTable flat = make_table({0.3, 0.6}, {0.0}, {0.0}, {"CA"});
  const double m_in = 0.45, a_any = 2.0, b_any = -1.0;
  EXPECT_EQ(flat.lookup_with_slope(1, &m_in, &a_any, &b_any, nullptr, 1, pv, pd, OutOfRange::kError), 0u);
  EXPECT_NEAR(v[0], 0.5 * (f(0, 0.3, 0, 0) + f(0, 0.6, 0, 0)), kInterpTol);
  EXPECT_EQ(d[0], 0.0);
  // Between breakpoints of a table that is not multilinear: the cell's secant.
  const AeroTable kink({axis("mach", "1", {0.0, 1.0}), axis("alpha_rad", "rad", {0.0, 1.0, 3.0}), axis("beta_rad", "rad", {0.0})},
                       {"CN"}, {{0.0, 1.0, 5.0, 0.0, 1.0, 5.0}}, AeroMetadata{});
  const double mm[3] = {0.5, 0.5, 0.5}, aa[3] = {0.25, 1.0, 2.0}, bb[3] = {0, 0, 0};
  EXPECT_EQ(kink.lookup_with_slope(3, mm, aa, bb, nullptr, 1, pv, pd, OutOfRange::kError), 0u);
  EXPECT_DOUBLE_EQ(d[0], 1.0);
  EXPECT_DOUBLE_EQ(d[1], 2.0);  // at the breakpoint: the cell above it
  EXPECT_DOUBLE_EQ(d[2], 2.0);
}

TEST(AeroTable, HoldsEdgeValueBeyondTheGridAndCountsClampedQueries) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  const std::vector<double> m = {-1, 9, 1, 1, 1}, a = {1, 1, 4, 1, 1}, b = {0, 0, 0, 0.5, 0.1};
  std::vector<std::vector<double>> out(6, std::vector<double>(5));
  std::vector<double*> ptrs;
  for (auto& o : out) ptrs.push_back(o.data());
  EXPECT_EQ(t.lookup(5, m.data(), a.data(), b.data(), nullptr, ptrs, OutOfRange::kClamp), 4u);
  EXPECT_NEAR(out[0][0], f(0, 0, 1, 0), kInterpTol);    // below first Mach breakpoint: Mach 0 values
  EXPECT_NEAR(out[2][1], f(2, 8, 1, 0), kInterpTol);    // above last Mach breakpoint
  EXPECT_NEAR(out[0][2], f(0, 1, 3, 0), kInterpTol);    // alpha above range
  EXPECT_NEAR(out[5][3], f(5, 1, 1, 0.2), kInterpTol);  // beta above range
  EXPECT_NEAR(out[1][4], f(1, 1, 1, 0.1), kInterpTol);  // inside: not clamped
}

TEST(AeroTable, ErrorPolicyNamesQueryAxisAndRange) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  std::vector<double> v(6);
  EXPECT_NO_THROW(t.lookup_one(8, 3, 0.2, v, OutOfRange::kError));  // the edge itself is inside
  try {
    t.lookup_one(1, 3.5, 0, v, OutOfRange::kError);
    FAIL();
  } catch (const WorkError& e) {
    EXPECT_THAT(e.what(), HasSubstr("aero lookup query 0: alpha_rad = 3.5 (200.5352283 deg) is outside the table range [0, 3] rad"));
    EXPECT_THAT(e.what(), HasSubstr("the out-of-range policy is 'error'"));
  }
  const std::vector<double> m(100, 1.0), a(100, 1.0);
  std::vector<double> b(100, 0.0);
  b[77] = -0.3;
  std::vector<std::vector<double>> out(6, std::vector<double>(100));
  std::vector<double*> ptrs;
  for (auto& o : out) ptrs.push_back(o.data());
  EXPECT_THROW(
      {
        try {
          t.lookup(100, m.data(), a.data(), b.data(), nullptr, ptrs, OutOfRange::kError);
        } catch (const WorkError& e) {
          EXPECT_THAT(e.what(), HasSubstr("query 77: beta_rad = -0.3"));
          throw;
        }
      },
      WorkError);
}

TEST(AeroTable, NanQueryGivesNanUnderClampAndThrowsUnderError) {
  const AeroTable t = make_table(kMachNonUniform, kAlphaUniform, kBetaUniform);
  std::vector<double> v(6);
  EXPECT_EQ(t.lookup_one(1, std::nan(""), 0, v, OutOfRange::kClamp), 0u);
  for (double x : v) EXPECT_TRUE(std::isnan(x));
  EXPECT_THROW(t.lookup_one(std::nan(""), 1, 0, v, OutOfRange::kError), WorkError);
}

TEST(AeroTable, OnePointAxisIsConstantAndNeverOutOfRange) {
  const AeroTable t = make_table({0.3, 0.6}, {0.0}, {0.0}, {"CA"});
  std::vector<double> v(1);
  EXPECT_EQ(t.lookup_one(0.45, 2.0, -1.0, v, OutOfRange::kError), 0u);
  EXPECT_NEAR(v[0], 0.5 * (f(0, 0.3, 0, 0) + f(0, 0.6, 0, 0)), kInterpTol);
  const AeroTable single = make_table({1.0}, {0.0}, {0.0}, {"CA"});
  EXPECT_EQ(single.lookup_one(5, 1, 1, v, OutOfRange::kError), 0u);
  EXPECT_EQ(v[0], f(0, 1, 0, 0));
}

TEST(AeroTable, FourthAxisInterpolates) {
  const std::vector<double> alt = {0, 10000, 30000};
  std::vector<std::vector<double>> values(1);
  for (double m : {0.5, 1.5})
    for (double a : {0.0, 1.0})
      for (double b : {0.0})
        for (double h : alt) values[0].push_back(m + a + b + 1e-4 * h);
  const AeroTable t({axis("mach", "1", {0.5, 1.5}), axis("alpha_rad", "rad", {0, 1}), axis("beta_rad", "rad", {0}),
                     axis("altitude_m", "m", alt)},
                    {"CA"}, values, AeroMetadata{});
  std::vector<double> v(1);
  t.lookup_one(1.0, 0.5, 0, v, OutOfRange::kError, 20000);
  EXPECT_NEAR(v[0], 1.0 + 0.5 + 2.0, kInterpTol);
}

// Plain reference: per coefficient, std::upper_bound on each axis, trilinear by hand.
double reference(const AeroTable& t, std::size_t c, double m, double a, double b) {
  double q[3] = {m, a, b};
  std::size_t i[3];
  double w[3];
  for (int d = 0; d < 3; ++d) {
    const auto& x = t.axes()[static_cast<std::size_t>(d)].values;
    const double xc = std::clamp(q[d], x.front(), x.back());
    if (x.size() == 1) {
      i[d] = 0;
      w[d] = 0;
      continue;
    }
    std::size_t k = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), xc) - x.begin());
    k = std::clamp<std::size_t>(k, 1, x.size() - 1) - 1;
    i[d] = k;
    w[d] = (xc - x[k]) / (x[k + 1] - x[k]);
  }
  const std::size_t nb = t.axes()[2].values.size(), na = t.axes()[1].values.size();
  double sum = 0;
  for (int corner = 0; corner < 8; ++corner) {
    std::size_t idx[3];
    double weight = 1;
    bool skip = false;
    for (int d = 0; d < 3; ++d) {
      const bool up = (corner >> d) & 1;
      if (up && t.axes()[static_cast<std::size_t>(d)].values.size() == 1) skip = true;
      idx[d] = i[d] + (up ? 1 : 0);
      weight *= up ? w[d] : 1 - w[d];
    }
    if (skip) continue;
    sum += weight * t.node_value((idx[0] * na + idx[1]) * nb + idx[2], c);
  }
  return sum;
}

TEST(AeroTable, AgreesWithPlainImplementationOnRandomTable) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<double> mach = {0, 0.2, 0.25, 0.9, 1.0, 1.05, 1.2, 2, 4, 8};  // very uneven
  std::vector<double> alpha;
  for (int i = 0; i <= 36; ++i) alpha.push_back(i * 5 * std::numbers::pi / 180);
  const std::vector<double> beta = {-0.1, 0.0, 0.1};
  std::vector<std::vector<double>> values(6, std::vector<double>(mach.size() * alpha.size() * beta.size()));
  for (auto& col : values)
    for (double& v : col) v = u(rng);
  const AeroTable t({axis("mach", "1", mach), axis("alpha_rad", "rad", alpha), axis("beta_rad", "rad", beta)},
                    {"CA", "CS", "CN", "Cl", "Cm", "Cn"}, values, AeroMetadata{});
  std::uniform_real_distribution<double> um(-0.5, 9), ua(-0.2, 3.4), ub(-0.15, 0.15);
  const std::size_t n = 3000;
  std::vector<double> m(n), a(n), b(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = um(rng), a[i] = ua(rng), b[i] = ub(rng);
  m[0] = 1.05;  // exactly on breakpoints
  a[0] = alpha[7];
  std::vector<std::vector<double>> out(6, std::vector<double>(n));
  std::vector<double*> ptrs;
  for (auto& o : out) ptrs.push_back(o.data());
  const std::size_t n_clamped = t.lookup(n, m.data(), a.data(), b.data(), nullptr, ptrs, OutOfRange::kClamp);
  std::size_t expected_clamped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    expected_clamped += (m[i] < 0 || m[i] > 8 || a[i] < 0 || a[i] > alpha.back() || std::abs(b[i]) > 0.1) ? 1 : 0;
    for (std::size_t c = 0; c < 6; ++c) ASSERT_NEAR(out[c][i], reference(t, c, m[i], a[i], b[i]), kInterpTol) << i;
  }
  EXPECT_EQ(n_clamped, expected_clamped);
}

TEST(AeroTable, CatalogueParitiesFollowMirrorSymmetry) {
  EXPECT_EQ(find_coefficient("CS")->beta_parity, -1);
  EXPECT_EQ(find_coefficient("Cl")->beta_parity, -1);
  EXPECT_EQ(find_coefficient("Cn")->beta_parity, -1);
  EXPECT_EQ(find_coefficient("Cm")->beta_parity, +1);
  EXPECT_EQ(find_coefficient("Cnr")->beta_parity, +1);
  EXPECT_EQ(find_coefficient("CL"), nullptr);  // lift is input-only (wind axes)
}

}  // namespace
}  // namespace touchdown::aerodb
