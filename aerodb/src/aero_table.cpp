#include "aerodb/aero_table.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/error.h"

namespace touchdown::aerodb {
namespace {

// Signs: body axes x_B forward, y_B right, z_B down (see aero_table.h). Axial force positive aft
// (-x_B), normal force positive up (-z_B), side force positive right (+y_B), moments positive
// about +x_B, +y_B, +z_B (right-hand rule). Parities under the mirror y_B -> -y_B (beta -> -beta):
// forces along y_B and the moment components about x_B and z_B change sign (a moment is a
// pseudovector); rates p and r change sign too, so the damping derivatives are even.
constexpr CoefficientInfo kCatalogue[] = {
    {"CA", "1", "axial force coefficient, body axes, positive toward -x_B (aft); A = q S CA", +1},
    {"CS", "1", "side force coefficient, body axes, positive toward +y_B; S = q S CS", -1},
    {"CN", "1", "normal force coefficient, body axes, positive toward -z_B; N = q S CN", +1},
    {"Cl", "1", "rolling moment coefficient about +x_B at the MRP; l = q S b Cl", -1},
    {"Cm", "1", "pitching moment coefficient about +y_B at the MRP; m = q S c Cm", +1},
    {"Cn", "1", "yawing moment coefficient about +z_B at the MRP; n = q S b Cn", -1},
    {"Clp", "1/rad", "roll damping derivative dCl/d(p b / 2V), p about +x_B", +1},
    {"Cmq", "1/rad", "pitch damping derivative dCm/d(q c / 2V), q about +y_B", +1},
    {"Cnr", "1/rad", "yaw damping derivative dCn/d(r b / 2V), r about +z_B", +1},
    {"Cmad", "1/rad", "pitching moment due to angle-of-attack rate dCm/d(alphadot c / 2V)", +1},
};
static_assert(std::size(kCatalogue) == AeroTable::kMaxCoefficients);

constexpr std::size_t kBlock = 64;  // queries per block: index arrays stay in L1
// Cell fractions within 1e-10 of 0 or 1 snap to it, so that a query at a breakpoint returns the
// node value exactly despite round-off in (x - x0) / dx (at most 1e-10 of a cell: far below any
// table's accuracy).
constexpr double kSnap = 1e-10;
inline double snap(double t) {
  t = t < kSnap ? 0.0 : t;
  return t > 1.0 - kSnap ? 1.0 : t;
}

// Cell index i and fraction t of query x on one interpolating axis (clamped to the axis, NaN to
// cell 0): the one definition the batched kernel and the single-query path share, so both give
// the same bits. `Axis` is AeroTable::AxisIndex (private, hence the template).
template <class Axis>
inline void locate(const Axis& ax, const double* knots, double x, int& i, double& t) {
  const int last_cell = ax.n - 2;
  if (ax.uniform) {
    const double top = static_cast<double>(ax.n - 1);
    double u = (x - ax.first) * ax.inv_step;
    u = u > 0.0 ? u : 0.0;  // also maps NaN to 0, so the index stays valid
    u = u < top ? u : top;
    i = static_cast<int>(u);
    i = i < last_cell ? i : last_cell;
    t = snap(u - static_cast<double>(i));
  } else {
    double xc = x > ax.first ? x : ax.first;
    xc = xc < ax.last ? xc : ax.last;
    if (!ax.bin_start.empty()) {
      const int b = static_cast<int>((xc - ax.first) * ax.inv_bin);
      i = ax.bin_start[static_cast<std::size_t>(b)];
      i += static_cast<int>((i < last_cell) & (xc >= knots[i + 1]));
    } else {
      int lo = 0, hi = last_cell;  // largest i <= last_cell with knots[i] <= xc
      while (lo < hi) {
        const int mid = (lo + hi + 1) / 2;
        if (knots[mid] <= xc) lo = mid; else hi = mid - 1;
      }
      i = lo;
    }
    t = snap((xc - knots[i]) * ax.inv_width[static_cast<std::size_t>(i)]);
  }
}

// locate() for queries x[0..m) of one axis: cell indices i[] and fractions t[]. The same
// operations as locate() for each query, so the same bits; the axis kind is decided once per
// block, so that the uniform and binned loops have no branch and vectorise (gathers for the
// binned axis's tables). Bisection (very uneven axes) stays one query at a time.
template <class Axis>
inline void locate_block(const Axis& ax, const double* knots, const double* x, std::size_t m, int* i, double* t) {
  const int last_cell = ax.n - 2;
  const double first = ax.first, last = ax.last;
  if (ax.uniform) {
    const double top = static_cast<double>(ax.n - 1), inv_step = ax.inv_step;
#pragma omp simd
    for (std::size_t k = 0; k < m; ++k) {
      double u = (x[k] - first) * inv_step;
      u = u > 0.0 ? u : 0.0;
      u = u < top ? u : top;
      int c = static_cast<int>(u);
      c = c < last_cell ? c : last_cell;
      i[k] = c;
      t[k] = snap(u - static_cast<double>(c));
    }
  } else if (!ax.bin_start.empty()) {
    const std::int32_t* bin_start = ax.bin_start.data();
    const double* inv_width = ax.inv_width.data();
    const double inv_bin = ax.inv_bin;
#pragma omp simd
    for (std::size_t k = 0; k < m; ++k) {
      double xc = x[k] > first ? x[k] : first;
      xc = xc < last ? xc : last;
      int c = bin_start[static_cast<int>((xc - first) * inv_bin)];
      c += static_cast<int>((c < last_cell) & (xc >= knots[c + 1]));
      i[k] = c;
      t[k] = snap((xc - knots[c]) * inv_width[c]);
    }
  } else {
    for (std::size_t k = 0; k < m; ++k) locate(ax, knots, x[k], i[k], t[k]);
  }
}

}  // namespace

std::span<const CoefficientInfo> coefficient_catalogue() { return kCatalogue; }

const CoefficientInfo* find_coefficient(const std::string& name) {
  for (const auto& info : kCatalogue)
    if (name == info.name) return &info;
  return nullptr;
}

AeroTable::AeroTable(std::vector<AeroAxis> axes, std::vector<std::string> coefficient_names,
                     const std::vector<std::vector<double>>& values, AeroMetadata metadata)
    : axes_(std::move(axes)), names_(std::move(coefficient_names)), metadata_(std::move(metadata)) {
  TOUCHDOWN_CHECK(axes_.size() == 3 || axes_.size() == 4, axes_.size());
  TOUCHDOWN_CHECK(!names_.empty() && names_.size() <= kMaxCoefficients, names_.size());
  TOUCHDOWN_CHECK(values.size() == names_.size(), values.size(), names_.size());
  n_nodes_ = 1;
  for (const auto& axis : axes_) {
    TOUCHDOWN_CHECK(!axis.values.empty(), axis.name);
    TOUCHDOWN_CHECK(axis.input_values.size() == axis.values.size(), axis.name);
    for (std::size_t i = 1; i < axis.values.size(); ++i)
      TOUCHDOWN_CHECK(axis.values[i] > axis.values[i - 1], axis.name, i);
    n_nodes_ *= axis.values.size();
  }
  for (std::size_t c = 0; c < names_.size(); ++c) {
    TOUCHDOWN_CHECK(find_coefficient(names_[c]) != nullptr, names_[c]);
    for (std::size_t d = 0; d < c; ++d) TOUCHDOWN_CHECK(names_[c] != names_[d], names_[c]);
    TOUCHDOWN_CHECK(values[c].size() == n_nodes_, names_[c], values[c].size(), n_nodes_);
  }
  const std::size_t nc = names_.size();
  data_.resize(n_nodes_ * nc);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t i = 0; i < n_nodes_; ++i) data_[i * nc + c] = values[c][i];

  // Strides in data_ and the search structures of the axes that interpolate.
  std::size_t stride = nc;
  std::vector<std::size_t> strides(axes_.size());
  for (std::size_t a = axes_.size(); a-- > 0;) {
    strides[a] = stride;
    stride *= axes_[a].values.size();
  }
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    const auto& x = axes_[a].values;
    if (x.size() < 2) continue;
    AxisIndex ax;
    ax.n = static_cast<int>(x.size());
    ax.first = x.front();
    ax.last = x.back();
    ax.stride = strides[a];
    ax.source_axis = a;
    const double step = (ax.last - ax.first) / static_cast<double>(x.size() - 1);
    // Uniform if every breakpoint sits on first + i * step to 1e-12 of the range (round-off of
    // decimal breakpoints such as 0.1 steps).
    ax.uniform = true;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (std::abs(x[i] - (ax.first + static_cast<double>(i) * step)) > 1e-12 * (ax.last - ax.first)) ax.uniform = false;
    ax.inv_step = 1.0 / step;
    ax.inv_width.resize(x.size() - 1);
    double min_width = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < x.size(); ++i) {
      ax.inv_width[i] = 1.0 / (x[i + 1] - x[i]);
      min_width = std::min(min_width, x[i + 1] - x[i]);
    }
    if (!ax.uniform) {
      // Bins of half the smallest cell width: a bin holds at most one breakpoint, so the bin's
      // first cell plus one comparison finds the cell. Very uneven axes fall back to bisection.
      const double bins = std::ceil((ax.last - ax.first) / (0.5 * min_width)) + 1;
      if (bins <= 32768) {
        const auto n_bins = static_cast<std::size_t>(bins);
        ax.inv_bin = (static_cast<double>(n_bins) - 1) / (ax.last - ax.first);
        ax.bin_start.resize(n_bins);
        for (std::size_t b = 0; b < n_bins; ++b) {
          const double lo = ax.first + static_cast<double>(b) / ax.inv_bin;
          std::int32_t i = 0;
          while (i + 2 < ax.n && x[static_cast<std::size_t>(i) + 1] <= lo) ++i;
          ax.bin_start[b] = i;
        }
      }
    }
    active_.push_back(std::move(ax));
  }
}

int AeroTable::coefficient_index(const std::string& name) const {
  for (std::size_t c = 0; c < names_.size(); ++c)
    if (names_[c] == name) return static_cast<int>(c);
  return -1;
}

std::vector<double> AeroTable::coefficient_values(std::size_t i_coef) const {
  TOUCHDOWN_CHECK(i_coef < names_.size(), i_coef);
  std::vector<double> out(n_nodes_);
  for (std::size_t i = 0; i < n_nodes_; ++i) out[i] = data_[i * names_.size() + i_coef];
  return out;
}

void AeroTable::throw_out_of_range(std::size_t i_query, std::size_t axis, double value) const {
  const AeroAxis& a = axes_[axis];
  std::ostringstream msg;
  msg.precision(10);
  msg << label_ << ": aero lookup query " << i_query << ": " << a.name << " = " << value;
  const bool angle = a.units == "rad";
  if (angle && std::isfinite(value)) msg << " (" << value * 180.0 / std::numbers::pi << " deg)";
  if (std::isnan(value)) {
    msg << " is not a number";
  } else {
    msg << " is outside the table range [" << a.values.front() << ", " << a.values.back() << "]";
    if (a.units != "1") msg << " " << a.units;
    if (angle)
      msg << " ([" << a.values.front() * 180.0 / std::numbers::pi << ", " << a.values.back() * 180.0 / std::numbers::pi
          << "] deg)";
  }
  msg << " and the out-of-range policy is 'error'";
  throw WorkError(msg.str());
}

template <int kActive, bool kSlope>
std::size_t AeroTable::lookup_kernel(std::size_t n, const double* const* inputs, std::span<double* const> out,
                                     OutOfRange policy, int slope_active, std::span<double* const> slope_out) const {
  constexpr int kCorners = 1 << kActive;
  const std::size_t nc = names_.size();
  const double* data = data_.data();
  std::size_t n_clamped = 0;
  // Per block: cell index and fraction of every active axis, then one pass that gathers the
  // 2^kActive corners once for all coefficients (they are interleaved per node). With kSlope, the
  // same corners also give the interpolant's derivative along active axis `slope_active`: the
  // weights' derivatives (the other axes' weights, signed, over the cell's width), zero where
  // the query is clamped on that axis (the clamped interpolant is flat there). The values are
  // the same operations in the same order either way.
  alignas(64) std::size_t base[kBlock];
  alignas(64) int cell[kBlock];
  alignas(64) double frac[kActive > 0 ? kActive : 1][kBlock];
  alignas(64) double slope_scale[kSlope ? kBlock : 1];
  alignas(64) unsigned char flag_out[kBlock];
  alignas(64) unsigned char flag_nan[kBlock];
  for (std::size_t q0 = 0; q0 < n; q0 += kBlock) {
    const std::size_t m = std::min(kBlock, n - q0);
    for (std::size_t k = 0; k < m; ++k) {
      base[k] = 0;
      flag_out[k] = 0;
      flag_nan[k] = 0;
    }
    for (int a = 0; a < kActive; ++a) {
      const AxisIndex& ax = active_[static_cast<std::size_t>(a)];
      const double* x_in = inputs[ax.source_axis] + q0;
      const double* knots = axes_[ax.source_axis].values.data();
      double* t_out = frac[a];
      locate_block(ax, knots, x_in, m, cell, t_out);
      const std::size_t stride = ax.stride;
      const double first = ax.first, last = ax.last;
      for (std::size_t k = 0; k < m; ++k) {
        const double x = x_in[k];
        base[k] += static_cast<std::size_t>(cell[k]) * stride;
        flag_out[k] |= static_cast<unsigned char>((x < first) | (x > last));
        flag_nan[k] |= static_cast<unsigned char>(x != x);
      }
      if constexpr (kSlope) {
        if (a == slope_active) {
          for (std::size_t k = 0; k < m; ++k) {
            const double x = x_in[k];
            const double inv_w = ax.uniform ? ax.inv_step : ax.inv_width[static_cast<std::size_t>(cell[k])];
            slope_scale[k] = (x < first) | (x > last) ? 0.0 : inv_w;
          }
        }
      }
    }
    unsigned any = 0;
    for (std::size_t k = 0; k < m; ++k) any |= flag_out[k] | flag_nan[k];
    if (any) {
      if (policy == OutOfRange::kError) {
        for (std::size_t k = 0; k < m; ++k) {
          if (!(flag_out[k] | flag_nan[k])) continue;
          for (const auto& ax : active_) {
            const double x = inputs[ax.source_axis][q0 + k];
            if (x != x || x < ax.first || x > ax.last) throw_out_of_range(q0 + k, ax.source_axis, x);
          }
        }
      }
      for (std::size_t k = 0; k < m; ++k) n_clamped += static_cast<std::size_t>(flag_out[k] & !flag_nan[k]);
    }
    for (std::size_t k = 0; k < m; ++k) {
      double w[kCorners];
      std::size_t off[kCorners];
      for (int corner = 0; corner < kCorners; ++corner) {
        double weight = 1.0;
        std::size_t o = base[k];
        for (int a = 0; a < kActive; ++a) {
          const double t = frac[a][k];
          const bool upper = (corner >> a) & 1;
          weight *= upper ? t : 1.0 - t;
          o += upper ? active_[static_cast<std::size_t>(a)].stride : 0;
        }
        w[corner] = weight;
        off[corner] = o;
      }
      if (flag_nan[k]) {
        for (std::size_t c = 0; c < nc; ++c) out[c][q0 + k] = std::numeric_limits<double>::quiet_NaN();
        if constexpr (kSlope)
          for (std::size_t c = 0; c < nc; ++c) slope_out[c][q0 + k] = std::numeric_limits<double>::quiet_NaN();
      } else {
        // Per coefficient, the corners summed in order from 0 (the accumulator stays in a
        // register; the same operations in the same order as lookup_one_kernel below).
        for (std::size_t c = 0; c < nc; ++c) {
          double acc = 0.0;
          for (int corner = 0; corner < kCorners; ++corner) acc += w[corner] * data[off[corner] + c];
          out[c][q0 + k] = acc;
        }
        if constexpr (kSlope) {
          double dw[kCorners];
          for (int corner = 0; corner < kCorners; ++corner) {
            double weight = slope_scale[k];
            for (int a = 0; a < kActive; ++a) {
              const double t = frac[a][k];
              const bool upper = (corner >> a) & 1;
              weight *= a == slope_active ? (upper ? 1.0 : -1.0) : (upper ? t : 1.0 - t);
            }
            dw[corner] = weight;
          }
          for (std::size_t c = 0; c < nc; ++c) {
            double acc = 0.0;
            for (int corner = 0; corner < kCorners; ++corner) acc += dw[corner] * data[off[corner] + c];
            slope_out[c][q0 + k] = acc;
          }
        }
      }
    }
  }
  return n_clamped;
}

template <int kActive>
std::size_t AeroTable::lookup_one_kernel(const double* const* inputs, std::span<double> out, OutOfRange policy) const {
  // lookup_kernel for one query without its block machinery (the GNC's allocation and predictor
  // call this thousands of times per step); the same locate, weights and sums, so the same bits.
  constexpr int kCorners = 1 << kActive;
  const std::size_t nc = names_.size();
  std::size_t base = 0;
  double frac[kActive > 0 ? kActive : 1];
  bool outside = false, nan = false;
  for (int a = 0; a < kActive; ++a) {
    const AxisIndex& ax = active_[static_cast<std::size_t>(a)];
    const double x = *inputs[ax.source_axis];
    int i;
    locate(ax, axes_[ax.source_axis].values.data(), x, i, frac[a]);
    base += static_cast<std::size_t>(i) * ax.stride;
    outside = outside || x < ax.first || x > ax.last;
    nan = nan || x != x;
  }
  if ((outside || nan) && policy == OutOfRange::kError) {
    for (const auto& ax : active_) {
      const double x = *inputs[ax.source_axis];
      if (x != x || x < ax.first || x > ax.last) throw_out_of_range(0, ax.source_axis, x);
    }
  }
  if (nan) {
    for (std::size_t c = 0; c < nc; ++c) out[c] = std::numeric_limits<double>::quiet_NaN();
    return 0;
  }
  double w[kCorners];
  std::size_t off[kCorners];
  for (int corner = 0; corner < kCorners; ++corner) {
    double weight = 1.0;
    std::size_t o = base;
    for (int a = 0; a < kActive; ++a) {
      const double t = frac[a];
      const bool upper = (corner >> a) & 1;
      weight *= upper ? t : 1.0 - t;
      o += upper ? active_[static_cast<std::size_t>(a)].stride : 0;
    }
    w[corner] = weight;
    off[corner] = o;
  }
  const double* data = data_.data();
  for (std::size_t c = 0; c < nc; ++c) {
    double acc = 0.0;
    for (int corner = 0; corner < kCorners; ++corner) acc += w[corner] * data[off[corner] + c];
    out[c] = acc;
  }
  return outside ? 1 : 0;
}

std::size_t AeroTable::lookup(std::size_t n, const double* mach, const double* alpha_rad, const double* beta_rad,
                              const double* fourth, std::span<double* const> out, OutOfRange policy) const {
  TOUCHDOWN_CHECK(!names_.empty(), "lookup on an empty AeroTable");
  TOUCHDOWN_CHECK(out.size() == names_.size(), out.size(), names_.size());
  TOUCHDOWN_CHECK(!has_fourth_axis() || fourth != nullptr, "table has axis", axes_.back().name, "but fourth is null");
  const double* inputs[4] = {mach, alpha_rad, beta_rad, fourth};
  switch (active_.size()) {
    case 0: return lookup_kernel<0, false>(n, inputs, out, policy, -1, {});
    case 1: return lookup_kernel<1, false>(n, inputs, out, policy, -1, {});
    case 2: return lookup_kernel<2, false>(n, inputs, out, policy, -1, {});
    case 3: return lookup_kernel<3, false>(n, inputs, out, policy, -1, {});
    default: return lookup_kernel<4, false>(n, inputs, out, policy, -1, {});
  }
}

std::size_t AeroTable::lookup_with_slope(std::size_t n, const double* mach, const double* alpha_rad,
                                         const double* beta_rad, const double* fourth, std::size_t slope_axis,
                                         std::span<double* const> out, std::span<double* const> slope_out,
                                         OutOfRange policy) const {
  TOUCHDOWN_CHECK(!names_.empty(), "lookup on an empty AeroTable");
  TOUCHDOWN_CHECK(out.size() == names_.size(), out.size(), names_.size());
  TOUCHDOWN_CHECK(slope_out.size() == names_.size(), slope_out.size(), names_.size());
  TOUCHDOWN_CHECK(slope_axis < axes_.size(), slope_axis, axes_.size());
  TOUCHDOWN_CHECK(!has_fourth_axis() || fourth != nullptr, "table has axis", axes_.back().name, "but fourth is null");
  int slope_active = -1;
  for (std::size_t a = 0; a < active_.size(); ++a)
    if (active_[a].source_axis == slope_axis) slope_active = static_cast<int>(a);
  const double* inputs[4] = {mach, alpha_rad, beta_rad, fourth};
  if (slope_active < 0) {  // a degenerate axis: the table is constant along it
    for (std::size_t c = 0; c < names_.size(); ++c) std::fill(slope_out[c], slope_out[c] + n, 0.0);
    return lookup(n, mach, alpha_rad, beta_rad, fourth, out, policy);
  }
  switch (active_.size()) {
    case 1: return lookup_kernel<1, true>(n, inputs, out, policy, slope_active, slope_out);
    case 2: return lookup_kernel<2, true>(n, inputs, out, policy, slope_active, slope_out);
    case 3: return lookup_kernel<3, true>(n, inputs, out, policy, slope_active, slope_out);
    default: return lookup_kernel<4, true>(n, inputs, out, policy, slope_active, slope_out);
  }
}

std::size_t AeroTable::lookup_one(double mach, double alpha_rad, double beta_rad, std::span<double> out,
                                  OutOfRange policy, double fourth) const {
  TOUCHDOWN_CHECK(!names_.empty(), "lookup on an empty AeroTable");
  TOUCHDOWN_CHECK(out.size() == names_.size(), out.size(), names_.size());
  const double* inputs[4] = {&mach, &alpha_rad, &beta_rad, &fourth};
  switch (active_.size()) {
    case 0: return lookup_one_kernel<0>(inputs, out, policy);
    case 1: return lookup_one_kernel<1>(inputs, out, policy);
    case 2: return lookup_one_kernel<2>(inputs, out, policy);
    case 3: return lookup_one_kernel<3>(inputs, out, policy);
    default: return lookup_one_kernel<4>(inputs, out, policy);
  }
}

}  // namespace touchdown::aerodb
