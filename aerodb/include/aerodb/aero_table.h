#pragma once
/// An aerodynamic coefficient table in memory, with fast batched multilinear lookup.
///
/// The table is a tensor grid over (mach, alpha_rad, beta_rad[, altitude_m | reynolds]) holding
/// any subset of the body-axis coefficients of `coefficient_catalogue()` (CA CS CN Cl Cm Cn, the
/// damping derivatives Clp Cmq Cnr and Cmad). Inside, angles are radians; the axis values as the
/// CSV gave them (degrees or radians) are kept for reporting and lossless export.
///
/// Body axes (thesis section 3.1, table 3.1; Stevens, Lewis & Johnson, "Aircraft Control and
/// Simulation", 3rd ed., section 2.3): x_B toward the nose, y_B to the right, z_B completing the
/// right-handed frame. alpha = atan2(w, u), beta = asin(v / V) for the velocity of Bcm relative to
/// the air, (u, v, w) in B components.
///
/// Interpolation is multilinear in every axis that has two or more breakpoints. A 1-point axis is a
/// valid degenerate axis: the table is constant along it, a lookup at any value returns the only
/// value, and such an axis never counts as out of range.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace touchdown::aerodb {

/// What a lookup does with a query outside the table's range along an axis with >= 2 points.
enum class OutOfRange {
  kClamp,  ///< use the edge value (hold the coefficient constant) and count the query as clamped
  kError,  ///< throw WorkError naming the query, the axis, the value and the table range
};

/// Static description of a coefficient the database knows.
struct CoefficientInfo {
  const char* name;         ///< CSV column and HDF5 dataset name, case-sensitive ("Cl" is roll, "CL" lift)
  const char* units;        ///< "1" or "1/rad"
  const char* description;  ///< axis, sign and reference length, for h5dump and `aero info`
  int beta_parity;          ///< +1 even, -1 odd under the mirror beta -> -beta (x_B-z_B plane)
};

/// The body-axis coefficients a table may hold, in canonical order.
std::span<const CoefficientInfo> coefficient_catalogue();
/// Catalogue entry for `name`, or nullptr if it is not a body-axis coefficient name.
const CoefficientInfo* find_coefficient(const std::string& name);

/// One independent variable of the grid.
struct AeroAxis {
  std::string name;                       ///< "mach", "alpha_rad", "beta_rad", "altitude_m" or "reynolds"
  std::string units;                      ///< SI units of `values`: "1", "rad" or "m"
  std::string input_column;               ///< CSV column it was read from, e.g. "alpha_deg"
  std::vector<double> values;             ///< strictly increasing breakpoints, SI (rad for angles)
  std::vector<double> input_values;       ///< the same breakpoints in the CSV's units, as parsed
};

/// Where an input table came from.
struct SourceFile {
  std::string name;    ///< file name as given on the command line
  std::string sha256;  ///< lowercase hex SHA-256 of the file's bytes
  std::string header;  ///< the CSV header line, verbatim
};

/// An informational column kept from the CSV (e.g. velocity_mps), on the same grid.
struct ExtraColumn {
  std::string name;            ///< column name as in the CSV
  std::vector<double> values;  ///< one per grid node, row-major; NaN where a fill made the node
};

/// Metadata stored with the table.
struct AeroMetadata {
  double ref_area_m2 = 0;                      ///< [m^2] reference area S of the coefficients
  double ref_length_m = 0;                     ///< [m] reference length c (pitch moment, q c / 2V)
  double ref_span_m = 0;                       ///< [m] reference span b (roll, yaw moments)
  std::optional<std::array<double, 3>> mrp_B_m;  ///< [m] moment reference point, B components
  std::vector<SourceFile> sources;             ///< input files, in merge order
  std::vector<std::string> fills;              ///< every fill applied, one sentence each
  std::vector<std::string> coefficient_origins;  ///< per coefficient: "input", conversion or fill
  std::vector<ExtraColumn> extra_columns;      ///< informational columns kept (may be empty)
  std::string software_version;                ///< touchdown version that built the table
  std::string git_sha;                         ///< git revision that built the table
  std::string created_utc;                     ///< ISO 8601 creation time
};

/// A validated coefficient table. Construction checks shapes (programmer errors); user input is
/// validated by the CSV builder and the HDF5 reader before they construct one.
class AeroTable {
 public:
  /// Largest number of coefficients a table may hold (size of the catalogue).
  static constexpr std::size_t kMaxCoefficients = 10;

  AeroTable() = default;
  /// `axes`: 3 or 4 axes in order mach, alpha_rad, beta_rad[, altitude_m | reynolds], each with
  /// >= 1 strictly increasing value. `coefficient_names`: catalogue names, no repeats.
  /// `values[c]`: coefficient c over the grid, row-major (last axis fastest), all finite.
  /// Throws std::logic_error (TOUCHDOWN_CHECK) when these preconditions fail.
  AeroTable(std::vector<AeroAxis> axes, std::vector<std::string> coefficient_names,
            const std::vector<std::vector<double>>& values, AeroMetadata metadata);

  const std::vector<AeroAxis>& axes() const { return axes_; }
  const std::vector<std::string>& coefficient_names() const { return names_; }
  const AeroMetadata& metadata() const { return metadata_; }
  AeroMetadata& metadata() { return metadata_; }
  /// Index of `name` in coefficient_names(), or -1.
  int coefficient_index(const std::string& name) const;
  std::size_t n_coefficients() const { return names_.size(); }
  /// Number of grid nodes (product of the axis sizes).
  std::size_t n_nodes() const { return n_nodes_; }
  /// Coefficient `i_coef` at grid node `i_node` (row-major node index).
  double node_value(std::size_t i_node, std::size_t i_coef) const { return data_[i_node * names_.size() + i_coef]; }
  /// Coefficient `i_coef` over all nodes, row-major (HDF5 layout).
  std::vector<double> coefficient_values(std::size_t i_coef) const;
  /// True if the table has a fourth axis (altitude_m or reynolds).
  bool has_fourth_axis() const { return axes_.size() == 4; }
  /// Name of the source, for error messages ("booster.h5", or "(built from CSV)").
  void set_label(std::string label) { label_ = std::move(label); }
  const std::string& label() const { return label_; }

  /// Evaluates every coefficient of the table for `n` queries given as separate arrays
  /// (structure of arrays): mach[n] [-], alpha_rad[n] [rad], beta_rad[n] [rad], and fourth[n]
  /// (altitude [m] or Reynolds number [-], per the table's fourth axis; may be nullptr when the
  /// table has 3 axes). `out[i_coef]` points to n doubles receiving coefficient i_coef in
  /// coefficient_names() order; out.size() must equal n_coefficients().
  ///
  /// A NaN input gives NaN outputs for that query (so a diverging run stays detectable) under
  /// kClamp, and a WorkError under kError. Returns the number of queries clamped on at least one
  /// axis (always 0 under kError). Throws WorkError under kError for the first query outside the
  /// range of an axis with >= 2 points, and std::logic_error if fourth is needed but nullptr.
  /// Thread-safe (const, no shared mutable state); allocation-free.
  std::size_t lookup(std::size_t n, const double* mach, const double* alpha_rad, const double* beta_rad,
                     const double* fourth, std::span<double* const> out, OutOfRange policy) const;

  /// lookup() plus the interpolant's derivative along one axis: `slope_out[i_coef]` receives, for
  /// each query, d(coefficient) / d(axis `slope_axis`: 0 mach, 1 alpha_rad, 2 beta_rad, 3 fourth)
  /// in coefficient per axis unit, the slope of the query's cell (at a breakpoint, the cell above
  /// it); 0 where the query is clamped on that axis or the axis is degenerate, NaN where an input
  /// is NaN. The values are the bits of lookup(). The multilinear interpolant is continuous but its
  /// slope jumps at breakpoints: a consumer that needs a smooth Jacobian must allow for that.
  std::size_t lookup_with_slope(std::size_t n, const double* mach, const double* alpha_rad, const double* beta_rad,
                                const double* fourth, std::size_t slope_axis, std::span<double* const> out,
                                std::span<double* const> slope_out, OutOfRange policy) const;

  /// One query; `out` receives n_coefficients() values in coefficient_names() order. `fourth` is
  /// the altitude [m] or Reynolds number for a 4-axis table (ignored otherwise). Returns 1 if the
  /// query was clamped, else 0. Throws as lookup().
  std::size_t lookup_one(double mach, double alpha_rad, double beta_rad, std::span<double> out,
                         OutOfRange policy, double fourth = 0.0) const;

 private:
  /// Precomputed per-axis search data for the lookup kernel.
  struct AxisIndex {
    double first = 0, last = 0;   ///< range of the axis
    double inv_step = 0;          ///< uniform axes: 1 / spacing
    bool uniform = false;
    double inv_bin = 0;           ///< non-uniform axes: 1 / bin width of `bin_start`
    std::vector<std::int32_t> bin_start;  ///< non-uniform: first cell index of each bin
    std::vector<double> inv_width;        ///< non-uniform: 1 / (x[i+1] - x[i])
    std::size_t stride = 0;       ///< distance between neighbouring nodes in data_ (doubles)
    std::size_t source_axis = 0;  ///< which axis (0..3) this active axis is
    int n = 0;
  };
  template <int kActive, bool kSlope>
  std::size_t lookup_kernel(std::size_t n, const double* const* inputs, std::span<double* const> out,
                            OutOfRange policy, int slope_active, std::span<double* const> slope_out) const;
  template <int kActive>
  std::size_t lookup_one_kernel(const double* const* inputs, std::span<double> out, OutOfRange policy) const;
  [[noreturn]] void throw_out_of_range(std::size_t i_query, std::size_t axis, double value) const;

  std::vector<AeroAxis> axes_;
  std::vector<std::string> names_;
  std::vector<double> data_;  // interleaved: data_[i_node * n_coef + i_coef]
  std::vector<AxisIndex> active_;  // axes with >= 2 points
  std::size_t n_nodes_ = 0;
  AeroMetadata metadata_;
  std::string label_ = "(aero table)";
};

}  // namespace touchdown::aerodb
