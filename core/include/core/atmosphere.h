#pragma once
/// U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335; "US76" below), geometric
/// altitude -5 km .. 1000 km, and a fast tabulated version for the simulator hot path.
///
/// - Below 86 km: the seven geopotential layers of the standard's Table 4 (hydrostatic equation in
///   geopotential height H = r0 Z / (r0 + Z)); temperature is the molecular-scale temperature TM,
///   converted to kinetic temperature T = TM * M/M0 between 80 and 86 km with Table 8.
/// - 86 .. 1000 km: the four temperature segments of the standard (eqs. 25-31) and the number
///   densities of N2, O, O2, Ar, He (eqs. 32-38, from 86 km) and H (eq. 39, from 150 km) obtained
///   by numerical integration of the diffusion/hydrostatic equations; P = n k T.
/// - Speed of sound: defined by the standard only up to 86 km (eq. 50). Above 86 km this code
///   reports the extension sqrt(gamma R* T / M) with the local mean molar mass, flagged
///   `speed_of_sound_defined = false`.
/// Details, constants and accuracy: docs/models/atmosphere.md.
#include <cmath>
#include <cstddef>
#include <vector>

#include "core/simd_math.h"

namespace touchdown::core {

/// Atmospheric state at one geometric altitude.
struct AtmosphereSample {
  double temperature_kelvin;      ///< [K] kinetic temperature
  double pressure_pa;             ///< [Pa]
  double density_kgpm3;           ///< [kg/m^3]
  double speed_of_sound_mps;      ///< [m/s] (extension above 86 km, see speed_of_sound_defined)
  double mean_molar_mass_kgpmol;  ///< [kg/mol]
  bool speed_of_sound_defined;    ///< false above 86 km, where US76 does not define it
};

/// [m] Lower end of the US76 tables (geometric altitude).
inline constexpr double kUs76MinAltitude_m = -5000.0;
/// [m] Upper end of the US76 model (geometric altitude).
inline constexpr double kUs76MaxAltitude_m = 1000.0e3;
/// [m] Geometric altitude where US76 changes from the geopotential layers to the diffusive model.
inline constexpr double kUs76DiffusiveBase_m = 86.0e3;
/// [m] Effective Earth radius r0 of US76 (Table 2), relates geometric and geopotential altitude.
inline constexpr double kUs76EarthRadius_m = 6356766.0;

/// [m'] US76 geopotential height H = r0 Z / (r0 + Z) (eq. 18) of geometric altitude Z [m].
inline double us76_geopotential_height_m(double altitude_m) {
  return kUs76EarthRadius_m * altitude_m / (kUs76EarthRadius_m + altitude_m);
}

/// Exact US76 at geometric altitude [m]: analytic below 86 km; above, number densities from the
/// cached integration of the standard's diffusion equations (built once, thread-safe).
/// Throws std::out_of_range outside [kUs76MinAltitude_m, kUs76MaxAltitude_m] or for NaN.
AtmosphereSample us76(double altitude_m);

/// Number densities of the six species of the US76 upper model (standard's Table VIII).
struct Us76NumberDensities {
  double n2_pm3;  ///< [m^-3] molecular nitrogen
  double o_pm3;   ///< [m^-3] atomic oxygen
  double o2_pm3;  ///< [m^-3] molecular oxygen
  double ar_pm3;  ///< [m^-3] argon
  double he_pm3;  ///< [m^-3] helium
  double h_pm3;   ///< [m^-3] atomic hydrogen (0 below 150 km, where US76 does not compute it)
};
/// Number densities of the US76 upper model at geometric altitude `altitude_m` [m] in
/// [86 km, 1000 km]. Throws std::out_of_range outside that range or for NaN.
Us76NumberDensities us76_number_densities(double altitude_m);

/// Non-owning, trivially copyable view of a Us76Table (pointers to its node arrays and the grid
/// bookkeeping). For `#pragma omp simd` loops over lanes copy it into a local before the loop
/// (`const Us76TableView atm = us76_table().view();`): its members are then loop-invariant
/// registers and the loop vectorises with g++ 12 when the kernel's translation unit is built with
/// -ffast-math (glibc declares its vector exp only under __FAST_MATH__; checked with
/// -fopt-info-vec: 512-bit vectors). Without it the two exp calls keep the loop scalar; everything
/// else in eval() is select/convert/gather code that vectorises. Valid while the table
/// lives (the process-wide us76_table() lives until exit).
struct Us76TableView {
  const double* temperature_kelvin;  ///< [K] node values
  const double* speed_of_sound_mps;  ///< [m/s] node values
  const double* log_pressure;        ///< ln(p / 1 Pa) node values
  const double* log_density;         ///< ln(rho / 1 kg/m^3) node values
  double seg0_last_cell, seg1_last_cell, seg2_last_cell;  ///< last cell index of each segment
  double seg1_offset, seg2_offset;                        ///< node index of each segment's start

  /// See Us76Table::eval().
  void eval(double altitude_m, double& temperature_kelvin_out, double& pressure_pa, double& density_kgpm3,
            double& speed_of_sound_mps_out) const;
};

/// Fast tabulated US76 for the simulator hot path: built once from us76(); evaluation is inline
/// and branch-free (piecewise-uniform grid, index computed arithmetically, altitude clamped to
/// [kUs76MinAltitude_m, kUs76MaxAltitude_m]), so that it vectorises inside `#pragma omp simd`
/// loops over lanes.
///
/// Grid (docs/models/atmosphere.md): below 86 km uniform in geopotential height (step 100 m', so
/// that every layer base of Table 4 is a node and T is exact between nodes); 86-150 km uniform in
/// geometric altitude, step 100 m; 150-1000 km, step 500 m. T and a are interpolated linearly,
/// ln p and ln rho linearly. Accuracy against us76() (bounds checked by a dense sweep in
/// tests/core/atmosphere_test.cpp; measured maxima in brackets): below 86 km relative error
/// <= 1e-5 in pressure and density [5.9e-6, 4.8e-6], <= 1e-6 in temperature and speed of sound
/// [5.3e-7, 2.8e-7]; 86-1000 km <= 5e-5 in pressure, density, temperature and speed of sound
/// [1.8e-5, 2.8e-5, 3.3e-5]. 3,243 nodes x 4 doubles = 101 KiB.
class Us76Table {
 public:
  /// Builds the table from us76() (a few milliseconds).
  Us76Table();

  /// All outputs at once for one geometric altitude [m] (clamped to the table's range; a NaN or
  /// infinite altitude gives NaN outputs, never an out-of-bounds read).
  /// Outputs: kinetic temperature [K], pressure [Pa], density [kg/m^3], speed of sound [m/s] (the
  /// above-86-km extension of us76() there).
  void eval(double altitude_m, double& temperature_kelvin, double& pressure_pa, double& density_kgpm3,
            double& speed_of_sound_mps) const {
    view().eval(altitude_m, temperature_kelvin, pressure_pa, density_kgpm3, speed_of_sound_mps);
  }

  /// View for vectorised loops (see Us76TableView).
  Us76TableView view() const {
    return {temperature_kelvin_.data(), speed_of_sound_mps_.data(), log_pressure_.data(), log_density_.data(),
            seg0_last_cell_, seg1_last_cell_, seg2_last_cell_, seg1_offset_, seg2_offset_};
  }

  /// Number of grid nodes (all segments).
  std::size_t size() const { return temperature_kelvin_.size(); }
  /// [bytes] Memory held by the node arrays.
  std::size_t bytes() const { return 4 * size() * sizeof(double); }

  // Grid layout (public so that tests and docs can refer to it).
  static constexpr double kSeg0Start_m = -5100.0;  ///< [m'] geopotential, below H(-5 km) = -5003.9 m'
  static constexpr double kSeg0Step_m = 100.0;     ///< [m'] geopotential step below 86 km
  static constexpr double kSeg0End_m = 84900.0;    ///< [m'] first node at or above H(86 km) = 84852 m'
  static constexpr double kSeg1Step_m = 100.0;     ///< [m] geometric step 86-150 km
  static constexpr double kSeg2Start_m = 150.0e3;  ///< [m] geometric
  static constexpr double kSeg2Step_m = 500.0;     ///< [m] geometric step 150-1000 km

  static constexpr double kSeg0InvStep = 1.0 / kSeg0Step_m;  ///< [1/m']
  static constexpr double kSeg1InvStep = 1.0 / kSeg1Step_m;  ///< [1/m]
  static constexpr double kSeg2InvStep = 1.0 / kSeg2Step_m;  ///< [1/m]

 private:
  double seg0_last_cell_ = 0.0, seg1_last_cell_ = 0.0, seg2_last_cell_ = 0.0;
  double seg1_offset_ = 0.0, seg2_offset_ = 0.0;  // index of each segment's first node
  std::vector<double> temperature_kelvin_;        // [K]
  std::vector<double> speed_of_sound_mps_;        // [m/s]
  std::vector<double> log_pressure_;              // ln(p / 1 Pa)
  std::vector<double> log_density_;               // ln(rho / 1 kg/m^3)
};

inline void Us76TableView::eval(double altitude_m, double& temperature_kelvin_out, double& pressure_pa,
                                double& density_kgpm3, double& speed_of_sound_mps_out) const {
  using T = Us76Table;
  // Clamp with selects (std::fmin/fmax do not vectorise under g++ 12); NaN maps to the lower end
  // here so that the index stays in bounds, and is propagated to the outputs by nan_guard below.
  const double z_lo_m = altitude_m >= kUs76MinAltitude_m ? altitude_m : kUs76MinAltitude_m;
  const double z_m = z_lo_m <= kUs76MaxAltitude_m ? z_lo_m : kUs76MaxAltitude_m;
  const double nan_guard = altitude_m - altitude_m;  // 0, or NaN for a NaN or infinite altitude
  const double h_m = us76_geopotential_height_m(z_m);
  // Segment selection by selects, not branches: 0 below 86 km (coordinate H), 1 to 150 km, 2 above.
  const bool above_86 = z_m > kUs76DiffusiveBase_m;
  const bool above_150 = z_m >= T::kSeg2Start_m;
  const double coord = above_86 ? z_m : h_m;
  const double x0 = above_150 ? T::kSeg2Start_m : (above_86 ? kUs76DiffusiveBase_m : T::kSeg0Start_m);
  const double inv_step = above_150 ? T::kSeg2InvStep : (above_86 ? T::kSeg1InvStep : T::kSeg0InvStep);
  const double last_cell = above_150 ? seg2_last_cell : (above_86 ? seg1_last_cell : seg0_last_cell);
  const double offset = above_150 ? seg2_offset : (above_86 ? seg1_offset : 0.0);
  const double u = (coord - x0) * inv_step;
  // u >= 0 for every clamped altitude (each segment starts at or below its first altitude), so
  // truncation is floor; it vectorises, std::floor does not without -fno-trapping-math.
  const double cell_trunc = static_cast<double>(static_cast<int>(u));
  const double cell = cell_trunc < last_cell ? cell_trunc : last_cell;
  const double f = u - cell + nan_guard;
  const int i = static_cast<int>(cell + offset);
  const double* t = temperature_kelvin;
  const double* a = speed_of_sound_mps;
  const double* lp = log_pressure;
  const double* lr = log_density;
  temperature_kelvin_out = t[i] + f * (t[i + 1] - t[i]);
  speed_of_sound_mps_out = a[i] + f * (a[i + 1] - a[i]);
  // simd_math::exp (within 2 ulp of libm) is inline arithmetic, so the derivative's lane loop that
  // evaluates the table vectorises; glibc's exp is a scalar call.
  pressure_pa = simd_math::exp(lp[i] + f * (lp[i + 1] - lp[i]));
  density_kgpm3 = simd_math::exp(lr[i] + f * (lr[i + 1] - lr[i]));
}

/// Process-wide table, built on first use (thread-safe static).
const Us76Table& us76_table();

}  // namespace touchdown::core
