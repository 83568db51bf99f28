#include "core/grid_fins.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string_view>
#include <vector>

#include "aerodb/aero_builder.h"
#include "aerodb/aero_file.h"
#include "common/error.h"
#include "core/simd_math.h"
#include "core/vehicle_config.h"

namespace touchdown::core {
namespace {

using namespace std::string_view_literals;
using Need = TomlReader::Need;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Regularisation of B B^T relative to its trace: keeps the solve finite for fin counts or flow
// conditions without authority on an axis, far below any well-posed solution's precision.
constexpr double kRelativeRegularisation = 1e-9;
// Gauss-Newton iterations of the allocation: the table model is close to linear in the deflection
// (CN ~ sin(a)|cos(a)|), so three steps converge to well below the table's own accuracy from
// any start.
constexpr int kAllocationIterations = 3;
// A lane stops iterating once no fin moved by more than this in a step: Newton's next step is of
// the order of the square of this one, and 0.05 deg is 0.25 % of the default 20 deg travel. Started
// from the previous command (the wanted moment and the flow change little in one GNC period), a
// lane in flight needs 1.2 steps on average (session 12: 3 fixed steps were 5 % of a campaign).
constexpr double kAllocationTolerance_rad = 0.05 * kDegToRad;

// One fin's force along x_B and along its tangential axis e_t, k (CA cos d + CN sin d) and
// k (CN cos d - CA sin d), from its coefficients at the incidence and sin / cos of the deflection
// d; and the derivative of both in d, given the coefficients' slopes in the incidence (which moves
// with d). The loads, the allocation's vectorised pass and moment_from / dmoment_from share these.
inline void fin_force(double k, double ca, double cn, double sn, double cs, double& f_x, double& f_t) {
  f_x = k * (ca * cs + cn * sn);
  f_t = k * (cn * cs - ca * sn);
}
inline void fin_force_slope(double k, double ca, double cn, double dca, double dcn, double sn, double cs, double& df_x,
                            double& df_t) {
  df_x = k * (dca * cs - ca * sn + dcn * sn + cn * cs);
  df_t = k * (dcn * cs - cn * sn - dca * sn - ca * cs);
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

// alpha wrapped into [-pi, pi] for |alpha| < 3 pi: the value std::remainder(alpha, 2 pi) gives
// (a -+ 2 pi is exact there by Sterbenz's lemma, and ties at +-pi stay as remainder leaves them),
// without its library call. Callers pass an atan2 result plus a deflection or a slope step.
double wrap_pi(double a) {
  const double two_pi = 2.0 * kPi;
  return a > kPi ? a - two_pi : (a < -kPi ? a + two_pi : a);
}

}  // namespace

std::string grid_fin_table_problem(const aerodb::AeroTable& table) {
  std::string problem;
  const auto& names = table.coefficient_names();
  const bool exact = names.size() == 2 && table.coefficient_index("CA") >= 0 && table.coefficient_index("CN") >= 0;
  if (!exact) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    problem += "holds the coefficients " + list +
               ": a grid-fin table holds exactly CA and CN (per-fin forces acting at the fin's centre of pressure)";
  }
  const auto& beta = table.axes()[2].values;
  if (!(beta.size() == 1 && beta[0] == 0.0)) {
    problem += std::string(problem.empty() ? "" : "; ") + "has " + std::to_string(beta.size()) +
               " beta values: a grid-fin table has the single beta = 0 (the model uses the incidence about the hinge only)";
  }
  if (table.has_fourth_axis()) {
    problem += std::string(problem.empty() ? "" : "; ") + "has a fourth axis '" + table.axes()[3].name +
               "': a grid-fin table is over Mach and incidence only";
  }
  return problem;
}

GridFinConfig parse_grid_fins(const toml::table& table, const std::string& prefix, const std::filesystem::path& base_dir,
                              TomlReader& reader) {
  static constexpr std::array kAllowed = {"database"sv,      "count"sv,           "first_azimuth_deg"sv, "x_cp_m"sv,
                                          "r_cp_m"sv,        "area_m2"sv,         "body_radius_m"sv,     "deflection_max_deg"sv,
                                          "rate_max_dps"sv,  "time_constant_s"sv, "deploy_time_s"sv};
  reader.reject_unknown_keys(table, prefix, kAllowed);
  const auto req = Need::required;
  const auto opt = Need::optional;
  GridFinConfig c;
  auto positive = [&](double& field, std::string_view key, std::string_view expected, const char* what, double scale) {
    if (const auto v = reader.number(table, prefix, key, req, expected)) {
      if (reader.require(*v > 0, table, prefix, key, what)) field = *v * scale;
    }
  };
  if (const auto n = reader.number(table, prefix, "count", opt, "number of grid fins")) {
    if (reader.require(*n >= 1 && *n <= kMaxGridFins && std::floor(*n) == *n, table, prefix, "count",
                       "a whole number in [1, " + std::to_string(kMaxGridFins) + "]"))
      c.count = static_cast<int>(*n);
  }
  if (const auto a = reader.number(table, prefix, "first_azimuth_deg", opt, "azimuth of fin 1 in deg from +y_B toward +z_B"))
    c.first_azimuth_rad = *a * kDegToRad;
  if (const auto x = reader.number(table, prefix, "x_cp_m", req, "body x of the fins' centre of pressure in m")) c.x_cp_m = *x;
  positive(c.r_cp_m, "r_cp_m", "radius of the fins' centre of pressure in m", "> 0 m", 1.0);
  if (const auto d = reader.number(table, prefix, "deflection_max_deg", req, "deflection limit in deg")) {
    if (reader.require(*d > 0 && *d <= 45, table, prefix, "deflection_max_deg",
                       "in (0, 45] deg (the table model's validity, docs/models/grid_fins.md)"))
      c.deflection_max_rad = *d * kDegToRad;
  }
  positive(c.rate_max_radps, "rate_max_dps", "deflection rate limit in deg/s", "> 0 deg/s", kDegToRad);
  positive(c.time_constant_s, "time_constant_s", "actuator lag in s", "> 0 s", 1.0);
  positive(c.deploy_time_s, "deploy_time_s", "time from stowed to deployed in s", "> 0 s", 1.0);
  if (const auto a = reader.number(table, prefix, "body_radius_m", req, "body radius for the crossflow upwash in m (0: none)")) {
    if (reader.require(*a >= 0 && *a < c.r_cp_m, table, prefix, "body_radius_m",
                       ">= 0 m and < r_cp_m = " + format_number(c.r_cp_m) + " m (the fins stand outside the body)"))
      c.body_radius_m = *a;
  }
  const auto area = reader.number(table, prefix, "area_m2", opt, "reference area per fin in m^2");
  if (area) reader.require(*area > 0, table, prefix, "area_m2", "> 0 m^2");

  const auto path = reader.string(table, prefix, "database", req, "a grid-fin coefficient table path (.csv or .h5)");
  if (path) {
    std::filesystem::path resolved = *path;
    if (resolved.is_relative()) resolved = base_dir / resolved;
    const std::string name = "'" + resolved.string() + "'";
    const toml::node* node = table.get("database");
    const std::string key = TomlReader::join(prefix, "database");
    try {
      auto t = std::make_shared<aerodb::AeroTable>(
          resolved.extension() == ".csv" ? aerodb::build_aero_table(aerodb::read_csv_inputs({resolved}), aerodb::BuildOptions{})
                                         : aerodb::read_aero_db(resolved));
      const std::string problem = grid_fin_table_problem(*t);
      if (!problem.empty()) {
        reader.add(node, key + " = " + TomlReader::render(*node), name + " " + problem);
      } else {
        c.table = std::move(t);
        c.table_path = resolved.string();
        c.area_m2 = c.table->metadata().ref_area_m2;
      }
    } catch (const InputError& e) {
      reader.add(node, key + " = " + TomlReader::render(*node), "cannot use " + name + ": " + e.what());
    }
  }
  if (area && *area > 0) c.area_m2 = *area;
  return c;
}

GridFins::GridFins(GridFinConfig config, int n_lanes)
    : config_(std::move(config)),
      state_(n_lanes, kNumFields * std::max(config_.count, 1)),
      lane_(n_lanes, kNumLaneCols),
      scratch_(n_lanes, kNumScratch) {
  const GridFinConfig& c = config_;
  TOUCHDOWN_CHECK(c.count >= 1 && c.count <= kMaxGridFins, c.count);
  TOUCHDOWN_CHECK(c.r_cp_m > 0 && c.area_m2 > 0 && c.deflection_max_rad > 0 && c.rate_max_radps > 0 &&
                      c.time_constant_s > 0 && c.deploy_time_s > 0 && std::isfinite(c.x_cp_m) &&
                      std::isfinite(c.first_azimuth_rad),
                  c.r_cp_m, c.area_m2, c.deflection_max_rad, c.rate_max_radps, c.time_constant_s, c.deploy_time_s,
                  c.x_cp_m, c.first_azimuth_rad);
  TOUCHDOWN_CHECK(c.body_radius_m >= 0 && c.body_radius_m < c.r_cp_m, c.body_radius_m, c.r_cp_m);
  TOUCHDOWN_CHECK(c.table != nullptr);
  for (int i = 0; i < lane_.n_padded(); ++i) {
    lane_.at(kCoefficientScale, i) = 1.0;
    lane_.at(kTimeConstantScale, i) = 1.0;
  }
  const std::string problem = grid_fin_table_problem(*c.table);
  TOUCHDOWN_CHECK(problem.empty(), problem);
  i_ca_ = c.table->coefficient_index("CA");
  i_cn_ = c.table->coefficient_index("CN");
  for (int k = 0; k < c.count; ++k) {  // the same std::cos / std::sin values fin_flow computed per call
    const double phi = c.azimuth_rad(k);
    cos_azimuth_[static_cast<std::size_t>(k)] = std::cos(phi);
    sin_azimuth_[static_cast<std::size_t>(k)] = std::sin(phi);
  }
  // Slender-body crossflow about a circular cylinder (Nielsen, Missile Aerodynamics, 1960, ch. 5):
  // v_theta = -W sin(theta) (1 + a^2/r^2), v_r = W cos(theta) (1 - a^2/r^2).
  const double ratio2 = (c.body_radius_m / c.r_cp_m) * (c.body_radius_m / c.r_cp_m);
  upwash_tangential_ = 1 + ratio2;
  upwash_radial_ = 1 - ratio2;
}

void GridFins::set_state(int lane, double deployed_fraction, const double* deflection_rad) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && deployed_fraction >= 0 && deployed_fraction <= 1, lane,
                  deployed_fraction);
  lane_.col(kDeployed)[lane] = deployed_fraction;
  lane_.col(kDeployCommand)[lane] = deployed_fraction > 0.5 ? 1.0 : 0.0;
  const double dmax = config_.deflection_max_rad;
  for (int k = 0; k < n_fins(); ++k) {
    const double d = std::clamp(deflection_rad ? deflection_rad[k] : 0.0, -dmax, dmax);
    col(kDeflection, k)[lane] = d;
    col(kCommand, k)[lane] = d;
  }
}

void GridFins::advance(double dt_s) {
  TOUCHDOWN_CHECK(dt_s >= 0, dt_s);
  const int n = n_padded();
  const double step = dt_s / config_.deploy_time_s;
  const double* __restrict cmd = lane_.col(kDeployCommand);
  double* __restrict s = lane_.col(kDeployed);
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const double target = cmd[i] > 0.5 ? 1.0 : 0.0;
    s[i] += std::clamp(target - s[i], -step, step);
  }
  const double dmax = config_.deflection_max_rad, tau = config_.time_constant_s, rate = config_.rate_max_radps;
  const double* __restrict tau_scale = lane_.col(kTimeConstantScale);
  for (int k = 0; k < n_fins(); ++k) {
    const double* __restrict u = col(kCommand, k);
    double* __restrict d = col(kDeflection, k);
    // tau * 1.0 is exact: default lanes give the values of the unscaled lag bit for bit. A fin at
    // rest with a zero command (stowed, or a finished lane) stays there without the exp: the lag
    // step returns its target exactly then, signed zeros included.
    for (int i = 0; i < n; ++i) {
      const double target = std::clamp(u[i], -dmax, dmax);
      d[i] = d[i] == 0.0 && target == 0.0 ? target : rate_limited_lag_step(d[i], target, tau * tau_scale[i], rate, dt_s);
    }
  }
}

void GridFins::add_loads(const std::array<const double*, 3>& v_air_B_mps, const double* density_kgpm3, const double* mach,
                         const CgArrays& cg, const BodyLoadsView& out, const std::array<const double*, 3>& w_B_radps) {
  const int n = out.n;
  TOUCHDOWN_CHECK(n <= n_padded(), n, n_padded());
  const bool rates = w_B_radps[0] != nullptr;
  TOUCHDOWN_CHECK(rates == (w_B_radps[1] != nullptr) && rates == (w_B_radps[2] != nullptr));
  const double* zero = scratch_.col(kZero);  // zero-initialised, never written
  const double* __restrict wx = rates ? w_B_radps[0] : zero;
  const double* __restrict wy = rates ? w_B_radps[1] : zero;
  const double* __restrict wz = rates ? w_B_radps[2] : zero;
  const double* __restrict vax = v_air_B_mps[0];
  const double* __restrict vay = v_air_B_mps[1];
  const double* __restrict vaz = v_air_B_mps[2];
  const double* __restrict rho = density_kgpm3;
  const double* __restrict deployed = lane_.col(kDeployed);
  // Stowed fins give zero loads: with every lane's fins stowed (the ascent and the flip) the
  // call adds nothing, so it returns before the flow, the incidences and the table lookups.
  bool any_deployed = false;
  for (int i = 0; i < n; ++i) any_deployed = any_deployed || deployed[i] != 0.0;
  if (!any_deployed) return;
  const double* __restrict coef_scale = lane_.col(kCoefficientScale);
  const double* __restrict cgx = cg[0];
  const double* __restrict cgy = cg[1];
  const double* __restrict cgz = cg[2];
  double* __restrict vx = scratch_.col(kVx);
  double* __restrict vt = scratch_.col(kVt);
  double* __restrict kq = scratch_.col(kQ);
  double* __restrict alpha = scratch_.col(kAlpha);
  double* __restrict cd = scratch_.col(kCos);
  double* __restrict sd = scratch_.col(kSin);
  double* __restrict ca = scratch_.col(kCa);
  double* __restrict cn = scratch_.col(kCn);
  double* __restrict fx = out.force_B_n[0];
  double* __restrict fy = out.force_B_n[1];
  double* __restrict fz = out.force_B_n[2];
  double* __restrict mx = out.moment_B_nm[0];
  double* __restrict my = out.moment_B_nm[1];
  double* __restrict mz = out.moment_B_nm[2];
  std::array<double*, 2> coefficients{};
  coefficients[static_cast<std::size_t>(i_ca_)] = ca;
  coefficients[static_cast<std::size_t>(i_cn_)] = cn;
  const double half_area = 0.5 * config_.area_m2;
  const double kt = upwash_tangential_;
  const double x_cp = config_.x_cp_m, r_cp = config_.r_cp_m;

  for (int k = 0; k < n_fins(); ++k) {
    const double phi = config_.azimuth_rad(k);
    const double cphi = std::cos(phi), sphi = std::sin(phi);
    const double px = x_cp, py = r_cp * cphi, pz = r_cp * sphi;
    // Local flow: velocity of the fin relative to the air, crossflow upwash on the non-roll part.
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double rx = px - cgx[i], ry = py - cgy[i], rz = pz - cgz[i];
      const double vfx = vax[i] + wy[i] * rz - wz[i] * ry;
      const double cy = vay[i] + wz[i] * rx;  // crossflow without the roll-rate part
      const double cz = vaz[i] - wy[i] * rx;
      const double roll_t = wx[i] * (ry * cphi + rz * sphi);  // (w_x x_B x r) . e_t
      vx[i] = vfx;
      vt[i] = kt * (-cy * sphi + cz * cphi) + roll_t;
      kq[i] = deployed[i] * coef_scale[i] * half_area * rho[i] * (vfx * vfx + vt[i] * vt[i]);
    }
    // simd_math's sincos and atan2 are inline arithmetic, not library calls (glibc's are scalar
    // calls, and so is Eigen 3.4's ArrayXd::sin/cos for double); g++ 12 does not vectorise this
    // loop yet because of atan2 (see simd_math.h).
    const double* __restrict deflection = col(kDeflection, k);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      simd_math::sincos(deflection[i], sd[i], cd[i]);
      const double u = -cd[i] * vx[i] + sd[i] * vt[i];
      const double w = -sd[i] * vx[i] - cd[i] * vt[i];
      alpha[i] = simd_math::atan2(w, u);
    }
    clamped_queries_ += static_cast<long>(config_.table->lookup(static_cast<std::size_t>(n), mach, alpha, zero, nullptr,
                                                                 coefficients, aerodb::OutOfRange::kClamp));
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      double f_x, f_t;
      fin_force(kq[i], ca[i], cn[i], sd[i], cd[i], f_x, f_t);
      const double f_y = -f_t * sphi, f_z = f_t * cphi;
      const double rx = px - cgx[i], ry = py - cgy[i], rz = pz - cgz[i];
      fx[i] += f_x;
      fy[i] += f_y;
      fz[i] += f_z;
      mx[i] += ry * f_z - rz * f_y;
      my[i] += rz * f_x - rx * f_z;
      mz[i] += rx * f_y - ry * f_x;
    }
  }
}

GridFins::FinFlow GridFins::fin_flow(int fin, int lane, const CgArrays& cg, const std::array<const double*, 3>& v_air_B_mps,
                                     const double* density_kgpm3, const double* mach,
                                     const std::array<const double*, 3>& w_B_radps) const {
  const double cphi = cos_azimuth_[static_cast<std::size_t>(fin)], sphi = sin_azimuth_[static_cast<std::size_t>(fin)];
  const Eigen::Vector3d p(config_.x_cp_m, config_.r_cp_m * cphi, config_.r_cp_m * sphi);
  FinFlow f;
  f.r = p - Eigen::Vector3d(cg[0][lane], cg[1][lane], cg[2][lane]);
  f.e_t = Eigen::Vector3d(0.0, -sphi, cphi);
  const Eigen::Vector3d w = w_B_radps[0] ? Eigen::Vector3d(w_B_radps[0][lane], w_B_radps[1][lane], w_B_radps[2][lane])
                                         : Eigen::Vector3d::Zero();
  const Eigen::Vector3d v = Eigen::Vector3d(v_air_B_mps[0][lane], v_air_B_mps[1][lane], v_air_B_mps[2][lane]) + w.cross(f.r);
  const Eigen::Vector3d roll = Eigen::Vector3d(w.x(), 0.0, 0.0).cross(f.r);
  f.v_x = v.x();
  f.v_t = upwash_tangential_ * (v - roll).dot(f.e_t) + roll.dot(f.e_t);
  f.k = lane_.col(kDeployed)[lane] * lane_.col(kCoefficientScale)[lane] * 0.5 * config_.area_m2 * density_kgpm3[lane] *
        (f.v_x * f.v_x + f.v_t * f.v_t);
  f.mach = mach[lane];
  return f;
}

Eigen::Vector3d GridFins::moment_from(const FinFlow& f, double delta, double ca, double cn) {
  double sn, cs;
  simd_math::sincos(delta, sn, cs);
  double f_x, f_t;
  fin_force(f.k, ca, cn, sn, cs, f_x, f_t);
  const Eigen::Vector3d force = Eigen::Vector3d(f_x, 0.0, 0.0) + f_t * f.e_t;
  return f.r.cross(force);
}

Eigen::Vector3d GridFins::dmoment_from(const FinFlow& f, double delta, double ca, double cn, double dca, double dcn) {
  double sn, cs;
  simd_math::sincos(delta, sn, cs);
  double df_x, df_t;
  fin_force_slope(f.k, ca, cn, dca, dcn, sn, cs, df_x, df_t);
  return f.r.cross(Eigen::Vector3d(df_x, 0.0, 0.0) + df_t * f.e_t);
}

void GridFins::GncScratch::reserve_queries(std::size_t n) {
  if (q_alpha.size() >= n) return;
  for (auto* v : {&q_mach, &q_alpha, &q_beta, &q_ca, &q_cn, &q_dca, &q_dcn}) v->assign(n, 0.0);
}

void GridFins::lookup_queries(GncScratch& s, std::size_t n) const {
  if (n == 0) return;
  std::array<double*, 2> out{};
  out[static_cast<std::size_t>(i_ca_)] = s.q_ca.data();
  out[static_cast<std::size_t>(i_cn_)] = s.q_cn.data();
  config_.table->lookup(n, s.q_mach.data(), s.q_alpha.data(), s.q_beta.data(), nullptr, out, aerodb::OutOfRange::kClamp);
}

void GridFins::lookup_queries_with_slope(GncScratch& s, std::size_t n) const {
  if (n == 0) return;
  std::array<double*, 2> out{}, slope{};
  out[static_cast<std::size_t>(i_ca_)] = s.q_ca.data();
  out[static_cast<std::size_t>(i_cn_)] = s.q_cn.data();
  slope[static_cast<std::size_t>(i_ca_)] = s.q_dca.data();
  slope[static_cast<std::size_t>(i_cn_)] = s.q_dcn.data();
  constexpr std::size_t kAlphaAxis = 1;
  config_.table->lookup_with_slope(n, s.q_mach.data(), s.q_alpha.data(), s.q_beta.data(), nullptr, kAlphaAxis, out,
                                   slope, aerodb::OutOfRange::kClamp);
}

namespace {

// The lanes of [0, n) whose mask entry is non-zero (all without a mask).
void active_lanes(int n, const std::uint8_t* lane_mask, std::vector<int>& lanes) {
  lanes.clear();
  for (int i = 0; i < n; ++i)
    if (!lane_mask || lane_mask[i]) lanes.push_back(i);
}

}  // namespace

// allocate() and control_authority() below gather every pass's table lookups over the active lanes
// into one batched call (one query at a time, the lookups were ~70 % of their cost: up to 124 per
// lane per GNC step). control_authority() runs its algebra lane by lane; allocate() (session 14)
// runs it in fin-major arrays over the lanes still iterating, one loop over the lanes per pass
// (the moments and their derivatives vectorised with simd_math's sincos), with the 3x3 solve by
// Cholesky in closed form instead of Eigen's LDLT: about 2-3 % of a campaign's CPU; records change
// by rounding, the landing counts at five seeds do not. A lane's results depend only on its own
// inputs (tests/core/grid_fins_test.cpp checks each lane of a mixed, masked batch against a batch
// of that lane alone, bit for bit). The batched lookup returns the bits of the
// one-query lookup; against the former one-function-per-query code the moments differ in the last
// bits (the compiler contracts the split arithmetic differently): 2000 runs at seeds 606 and 707
// land the same counts (docs/campaign_runner.md, session 10).
void GridFins::allocate(const CgArrays& cg, const std::array<const double*, 3>& moment_des_B_nm,
                        const std::array<const double*, 3>& v_air_B_mps, const double* density_kgpm3, const double* mach,
                        const std::array<double*, 3>& moment_achieved_B_nm, const std::array<const double*, 3>& w_B_radps,
                        const std::uint8_t* lane_mask) {
  const int nf = n_fins();
  const auto unf = static_cast<std::size_t>(nf);
  const bool want_achieved = moment_achieved_B_nm[0] || moment_achieved_B_nm[1] || moment_achieved_B_nm[2];
  const double dmax = config_.deflection_max_rad;
  GncScratch& s = gnc_;
  for (int i = 0; i < n_padded(); ++i) {
    if (lane_mask && !lane_mask[i]) {
      for (int k = 0; k < nf; ++k) col(kCommand, k)[i] = 0.0;
      for (std::size_t a = 0; a < 3; ++a)
        if (moment_achieved_B_nm[a] != nullptr) moment_achieved_B_nm[a][i] = 0.0;
    }
  }
  active_lanes(n_padded(), lane_mask, s.lanes);
  const std::size_t nl = s.lanes.size();
  if (nl == 0) return;
  s.flow.resize(nl * unf);
  s.alpha0.resize(nl * unf);
  s.work.resize(nl * unf);  // deflections
  s.flag.assign(nl, 1);     // still iterating
  s.reserve_queries(nl * unf);
  double* delta = s.work.data();
  for (std::size_t l = 0; l < nl; ++l) {
    const int i = s.lanes[l];
    for (int k = 0; k < nf; ++k) {
      const std::size_t j = l * unf + static_cast<std::size_t>(k);
      s.flow[j] = fin_flow(k, i, cg, v_air_B_mps, density_kgpm3, mach, w_B_radps);
      s.alpha0[j] = simd_math::atan2(-s.flow[j].v_t, -s.flow[j].v_x);
      delta[j] = std::clamp(col(kCommand, k)[i], -dmax, dmax);  // warm start: the last command
    }
  }
  // Per-fin geometry that does not depend on the lane: the fin's tangential axis (0, -sin, cos).
  std::array<double, kMaxGridFins> e_ty{}, e_tz{};
  for (std::size_t k = 0; k < unf; ++k) e_ty[k] = -sin_azimuth_[k], e_tz[k] = cos_azimuth_[k];
  for (int iter = 0; iter < kAllocationIterations; ++iter) {
    // Queries: incidence at the current deflection (coefficients and their slopes), lanes still
    // iterating (slot j of this pass: the j-th such lane).
    s.iter_lanes.clear();
    for (std::size_t l = 0; l < nl; ++l)
      if (s.flag[l]) s.iter_lanes.push_back(l);
    const std::size_t nj = s.iter_lanes.size();
    if (nj == 0) break;
    for (std::size_t j = 0; j < nj; ++j) {
      const std::size_t l = s.iter_lanes[j];
      for (std::size_t k = 0; k < unf; ++k) {
        s.q_alpha[j * unf + k] = wrap_pi(s.alpha0[l * unf + k] + delta[l * unf + k]);
        s.q_mach[j * unf + k] = s.flow[l * unf + k].mach;
      }
    }
    lookup_queries_with_slope(s, nj * unf);
    // The lane algebra in fin-major, slot-minor arrays, each pass a loop over the slots
    // (vectorised; a slot's values depend only on its own lane).
    AllocationScratch& a = s.alloc;
    a.resize(nj, unf);
    for (std::size_t k = 0; k < unf; ++k)
      for (std::size_t j = 0; j < nj; ++j) {
        const std::size_t l = s.iter_lanes[j];
        const FinFlow& f = s.flow[l * unf + k];
        const std::size_t q = j * unf + k;
        double* at = a.fin(k);
        at[AllocationScratch::kD * nj + j] = delta[l * unf + k];
        at[AllocationScratch::kKq * nj + j] = f.k;
        at[AllocationScratch::kRx * nj + j] = f.r.x();
        at[AllocationScratch::kRy * nj + j] = f.r.y();
        at[AllocationScratch::kRz * nj + j] = f.r.z();
        at[AllocationScratch::kCa * nj + j] = s.q_ca[q];
        at[AllocationScratch::kCn * nj + j] = s.q_cn[q];
        at[AllocationScratch::kDca * nj + j] = s.q_dca[q];
        at[AllocationScratch::kDcn * nj + j] = s.q_dcn[q];
      }
    double* __restrict m0x = a.lane(AllocationScratch::kM0x);
    double* __restrict m0y = a.lane(AllocationScratch::kM0y);
    double* __restrict m0z = a.lane(AllocationScratch::kM0z);
    double* __restrict s11 = a.lane(AllocationScratch::kS11);
    double* __restrict s12 = a.lane(AllocationScratch::kS12);
    double* __restrict s13 = a.lane(AllocationScratch::kS13);
    double* __restrict s22 = a.lane(AllocationScratch::kS22);
    double* __restrict s23 = a.lane(AllocationScratch::kS23);
    double* __restrict s33 = a.lane(AllocationScratch::kS33);
    for (double* v : {m0x, m0y, m0z, s11, s12, s13, s22, s23, s33}) std::fill(v, v + nj, 0.0);
    // Affine model about the current deflections: M ~ m0 + sum_k b_k delta_k, and B B^T.
    for (std::size_t k = 0; k < unf; ++k) {
      double* at = a.fin(k);
      const double* __restrict d = at + AllocationScratch::kD * nj;
      const double* __restrict kq = at + AllocationScratch::kKq * nj;
      const double* __restrict rx = at + AllocationScratch::kRx * nj;
      const double* __restrict ry = at + AllocationScratch::kRy * nj;
      const double* __restrict rz = at + AllocationScratch::kRz * nj;
      const double* __restrict ca = at + AllocationScratch::kCa * nj;
      const double* __restrict cn = at + AllocationScratch::kCn * nj;
      const double* __restrict dca = at + AllocationScratch::kDca * nj;
      const double* __restrict dcn = at + AllocationScratch::kDcn * nj;
      double* __restrict bx = at + AllocationScratch::kBx * nj;
      double* __restrict by = at + AllocationScratch::kBy * nj;
      double* __restrict bz = at + AllocationScratch::kBz * nj;
      const double ety = e_ty[k], etz = e_tz[k];
#pragma omp simd
      for (std::size_t j = 0; j < nj; ++j) {
        double sn, cs;
        simd_math::sincos(d[j], sn, cs);
        // The fin's force (x_B and e_t) and its derivative in the deflection (moment_from,
        // dmoment_from), as moments r x F about the CG.
        double f_x, f_t, df_x, df_t;
        fin_force(kq[j], ca[j], cn[j], sn, cs, f_x, f_t);
        fin_force_slope(kq[j], ca[j], cn[j], dca[j], dcn[j], sn, cs, df_x, df_t);
        const double fy = f_t * ety, fz = f_t * etz, dfy = df_t * ety, dfz = df_t * etz;
        const double mx = ry[j] * fz - rz[j] * fy, my = rz[j] * f_x - rx[j] * fz, mz = rx[j] * fy - ry[j] * f_x;
        const double b_x = ry[j] * dfz - rz[j] * dfy, b_y = rz[j] * df_x - rx[j] * dfz, b_z = rx[j] * dfy - ry[j] * df_x;
        bx[j] = b_x;
        by[j] = b_y;
        bz[j] = b_z;
        m0x[j] += mx - b_x * d[j];
        m0y[j] += my - b_y * d[j];
        m0z[j] += mz - b_z * d[j];
        s11[j] += b_x * b_x;
        s12[j] += b_x * b_y;
        s13[j] += b_x * b_z;
        s22[j] += b_y * b_y;
        s23[j] += b_y * b_z;
        s33[j] += b_z * b_z;
      }
    }
    // Minimum-norm solutions y = (B B^T + lambda I)^-1 rhs for the pitch/yaw and the roll parts
    // (Cholesky of the regularised 3x3; lambda = kRelativeRegularisation trace keeps it positive
    // definite where a direction has no authority).
    double* __restrict pyx = a.lane(AllocationScratch::kPyx);
    double* __restrict pyy = a.lane(AllocationScratch::kPyy);
    double* __restrict pyz = a.lane(AllocationScratch::kPyz);
    double* __restrict rlx = a.lane(AllocationScratch::kRlx);
    double* __restrict rly = a.lane(AllocationScratch::kRly);
    double* __restrict rlz = a.lane(AllocationScratch::kRlz);
    double* __restrict ok = a.lane(AllocationScratch::kOk);
    double* __restrict scale_py = a.lane(AllocationScratch::kScalePy);
    double* __restrict scale_roll = a.lane(AllocationScratch::kScaleRoll);
    double* __restrict moved = a.lane(AllocationScratch::kMoved);
    std::array<const double*, 3> des{};
    for (std::size_t c = 0; c < 3; ++c) des[c] = moment_des_B_nm[c];
    for (std::size_t j = 0; j < nj; ++j) {  // the desired moments, gathered
      const int i = s.lanes[s.iter_lanes[j]];
      a.lane(AllocationScratch::kDesX)[j] = des[0][i];
      a.lane(AllocationScratch::kDesY)[j] = des[1][i];
      a.lane(AllocationScratch::kDesZ)[j] = des[2][i];
    }
    const double* __restrict dx_ = a.lane(AllocationScratch::kDesX);
    const double* __restrict dy_ = a.lane(AllocationScratch::kDesY);
    const double* __restrict dz_ = a.lane(AllocationScratch::kDesZ);
#pragma omp simd
    for (std::size_t j = 0; j < nj; ++j) {
      const double trace = s11[j] + s22[j] + s33[j];
      // No authority (stowed, no flow) or a bad input: zero deflections.
      const bool good = (trace > 0.0) & (trace < std::numeric_limits<double>::infinity());
      const double reg = kRelativeRegularisation * (good ? trace : 1.0);
      const double a11 = (good ? s11[j] : 1.0) + reg, a22 = (good ? s22[j] : 1.0) + reg, a33 = (good ? s33[j] : 1.0) + reg;
      const double a12 = good ? s12[j] : 0.0, a13 = good ? s13[j] : 0.0, a23 = good ? s23[j] : 0.0;
      const double l11 = std::sqrt(a11);
      const double l21 = a12 / l11, l31 = a13 / l11;
      const double l22 = std::sqrt(simd_math::max_num(a22 - l21 * l21, reg));
      const double l32 = (a23 - l31 * l21) / l22;
      const double l33 = std::sqrt(simd_math::max_num(a33 - l31 * l31 - l32 * l32, reg));
      const double e_x = dx_[j] - m0x[j], e_y = dy_[j] - m0y[j], e_z = dz_[j] - m0z[j];
      // L z = rhs, then L^T y = z, for rhs = (0, e_y, e_z) and (e_x, 0, 0).
      const double z1 = 0.0, z2 = e_y / l22, z3 = (e_z - l32 * z2) / l33;
      pyz[j] = z3 / l33;
      pyy[j] = (z2 - l32 * pyz[j]) / l22;
      pyx[j] = (z1 - l21 * pyy[j] - l31 * pyz[j]) / l11;
      const double w1 = e_x / l11, w2 = -l21 * w1 / l22, w3 = (-l31 * w1 - l32 * w2) / l33;
      rlz[j] = w3 / l33;
      rly[j] = (w2 - l32 * rlz[j]) / l22;
      rlx[j] = (w1 - l21 * rly[j] - l31 * rlz[j]) / l11;
      ok[j] = good ? 1.0 : 0.0;
      scale_py[j] = 1.0;
      scale_roll[j] = 1.0;
      moved[j] = 0.0;
    }
    // Pitch/yaw first: scale its pattern into the limits; roll gets the remaining travel.
    for (std::size_t k = 0; k < unf; ++k) {
      double* at = a.fin(k);
      const double* __restrict bx = at + AllocationScratch::kBx * nj;
      const double* __restrict by = at + AllocationScratch::kBy * nj;
      const double* __restrict bz = at + AllocationScratch::kBz * nj;
      double* __restrict upy = at + AllocationScratch::kUpy * nj;
      double* __restrict url = at + AllocationScratch::kUroll * nj;
#pragma omp simd
      for (std::size_t j = 0; j < nj; ++j) {
        upy[j] = bx[j] * pyx[j] + by[j] * pyy[j] + bz[j] * pyz[j];
        url[j] = bx[j] * rlx[j] + by[j] * rly[j] + bz[j] * rlz[j];
        const double mag = std::fabs(upy[j]);
        scale_py[j] = mag > dmax ? simd_math::min_num(scale_py[j], dmax / mag) : scale_py[j];
      }
    }
    for (std::size_t k = 0; k < unf; ++k) {
      double* at = a.fin(k);
      const double* __restrict upy = at + AllocationScratch::kUpy * nj;
      const double* __restrict url = at + AllocationScratch::kUroll * nj;
#pragma omp simd
      for (std::size_t j = 0; j < nj; ++j) {
        const double room = dmax - std::copysign(1.0, url[j]) * scale_py[j] * upy[j];
        const double r = simd_math::max_num(0.0, room / std::fabs(url[j]));
        scale_roll[j] = url[j] != 0.0 ? simd_math::min_num(scale_roll[j], r) : scale_roll[j];
      }
    }
    for (std::size_t k = 0; k < unf; ++k) {
      double* at = a.fin(k);
      double* __restrict d = at + AllocationScratch::kD * nj;
      const double* __restrict upy = at + AllocationScratch::kUpy * nj;
      const double* __restrict url = at + AllocationScratch::kUroll * nj;
#pragma omp simd
      for (std::size_t j = 0; j < nj; ++j) {
        const double next = std::clamp(scale_py[j] * upy[j] + scale_roll[j] * url[j], -dmax, dmax);
        const double step = ok[j] != 0.0 ? next : 0.0;
        moved[j] = simd_math::max_num(moved[j], std::fabs(step - d[j]));
        d[j] = step;
      }
    }
    for (std::size_t j = 0; j < nj; ++j) {
      const std::size_t l = s.iter_lanes[j];
      for (std::size_t k = 0; k < unf; ++k) delta[l * unf + k] = a.fin(k)[AllocationScratch::kD * nj + j];
      if (ok[j] == 0.0 || moved[j] < kAllocationTolerance_rad) s.flag[l] = 0;
    }
  }
  for (std::size_t l = 0; l < nl; ++l)
    for (int k = 0; k < nf; ++k) col(kCommand, k)[s.lanes[l]] = delta[l * unf + static_cast<std::size_t>(k)];
  if (!want_achieved) return;
  for (std::size_t j = 0; j < nl * unf; ++j) {
    s.q_alpha[j] = wrap_pi(s.alpha0[j] + delta[j]);
    s.q_mach[j] = s.flow[j].mach;
  }
  lookup_queries(s, nl * unf);
  for (std::size_t l = 0; l < nl; ++l) {
    Eigen::Vector3d achieved = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < unf; ++k) {
      const std::size_t j = l * unf + k;
      achieved += moment_from(s.flow[j], delta[j], s.q_ca[j], s.q_cn[j]);
    }
    for (std::size_t a = 0; a < 3; ++a)
      if (moment_achieved_B_nm[a] != nullptr) moment_achieved_B_nm[a][s.lanes[l]] = achieved(static_cast<int>(a));
  }
}

void GridFins::control_authority(const CgArrays& cg, const std::array<const double*, 3>& v_air_B_mps,
                                 const double* density_kgpm3, const double* mach, double* max_moment_yz_nm,
                                 double* max_moment_x_nm, const std::array<const double*, 3>& w_B_radps,
                                 const std::uint8_t* lane_mask) const {
  TOUCHDOWN_CHECK(max_moment_yz_nm != nullptr);
  const int nf = n_fins();
  const auto unf = static_cast<std::size_t>(nf);
  const double dmax = config_.deflection_max_rad;
  // Pitch/yaw directions sampled over half a turn (the capacity is symmetric under M -> -M): the
  // X layout's capacity region is a diamond, smallest along the diagonals, and other layouts have
  // their own weakest directions; 8 samples find it within cos(11.25 deg) = 0.98. Axis kDirections
  // is roll.
  constexpr int kDirections = 8;
  constexpr std::size_t kAxes = kDirections + 1;
  static const std::array<Eigen::Vector3d, kAxes> kAxis = [] {
    std::array<Eigen::Vector3d, kAxes> axes;
    for (std::size_t a = 0; a < kDirections; ++a) {
      const double theta = kPi * static_cast<double>(a) / kDirections;
      axes[a] = Eigen::Vector3d(0.0, std::cos(theta), std::sin(theta));
    }
    axes[kDirections] = Eigen::Vector3d::UnitX();
    return axes;
  }();
  GncScratch& s = gnc_;
  for (int i = 0; i < n_padded(); ++i) {
    max_moment_yz_nm[i] = 0.0;
    if (max_moment_x_nm) max_moment_x_nm[i] = 0.0;
  }
  active_lanes(n_padded(), lane_mask, s.lanes);
  const std::size_t nl = s.lanes.size();
  if (nl == 0) return;
  s.flow.resize(nl * unf);
  s.alpha0.resize(nl * unf);
  s.work.resize(nl * kAxes * unf);  // saturated pattern per lane slot, axis and fin
  s.flag.assign(nl * kAxes, 0);     // per lane slot and axis: the pattern exists (largest > 0)
  s.reserve_queries(nl * unf * 2 * kAxes);
  // Pass 1: flows; the incidence at zero deflection (coefficients and their slopes).
  for (std::size_t l = 0; l < nl; ++l) {
    for (std::size_t k = 0; k < unf; ++k) {
      const std::size_t j = l * unf + k;
      s.flow[j] = fin_flow(static_cast<int>(k), s.lanes[l], cg, v_air_B_mps, density_kgpm3, mach, w_B_radps);
      s.alpha0[j] = simd_math::atan2(-s.flow[j].v_t, -s.flow[j].v_x);
      s.q_alpha[j] = wrap_pi(s.alpha0[j] + 0.0);
      s.q_mach[j] = s.flow[j].mach;
    }
  }
  lookup_queries_with_slope(s, nl * unf);
  // Pass 2: per lane the effectiveness b_k, and per axis the saturated minimum-norm pattern.
  std::array<Eigen::Vector3d, kMaxGridFins> b;
  for (std::size_t l = 0; l < nl; ++l) {
    Eigen::Matrix3d bbt = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < unf; ++k) {
      const std::size_t q = l * unf + k;
      b[k] = dmoment_from(s.flow[q], 0.0, s.q_ca[q], s.q_cn[q], s.q_dca[q], s.q_dcn[q]);
      bbt += b[k] * b[k].transpose();
    }
    const double trace = bbt.trace();
    if (!(trace > 0) || !std::isfinite(trace)) continue;  // no authority: every axis flagged 0
    bbt.diagonal().array() += kRelativeRegularisation * trace;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(bbt);
    for (std::size_t a = 0; a < kAxes; ++a) {
      const Eigen::Vector3d y = ldlt.solve(kAxis[a]);
      std::array<double, kMaxGridFins> u{};
      double largest = 0;
      for (std::size_t k = 0; k < unf; ++k) {
        u[k] = b[k].dot(y);
        largest = std::max(largest, std::fabs(u[k]));
      }
      if (!(largest > 0)) continue;
      s.flag[l * kAxes + a] = 1;
      for (std::size_t k = 0; k < unf; ++k) s.work[(l * kAxes + a) * unf + k] = dmax * u[k] / largest;
    }
  }
  // Pass 3: the table-model moments at each pattern and its negative (moment_from for every query
  // in one vectorised loop since session 18; one call per query before).
  std::size_t nq = 0;
  for (auto* v : {&s.q_d, &s.q_kq, &s.q_rx, &s.q_ry, &s.q_rz, &s.q_ety, &s.q_etz, &s.q_mx, &s.q_my, &s.q_mz})
    if (v->size() < s.q_alpha.size()) v->resize(s.q_alpha.size());
  for (std::size_t la = 0; la < nl * kAxes; ++la) {
    if (!s.flag[la]) continue;
    const std::size_t l = la / kAxes;
    for (std::size_t k = 0; k < unf; ++k) {
      const double d = s.work[la * unf + k];
      const std::size_t j = l * unf + k;
      const FinFlow& f = s.flow[j];
      s.q_alpha[nq] = wrap_pi(s.alpha0[j] + d);
      s.q_alpha[nq + 1] = wrap_pi(s.alpha0[j] + -d);
      s.q_mach[nq] = s.q_mach[nq + 1] = f.mach;
      s.q_d[nq] = d;
      s.q_d[nq + 1] = -d;
      for (std::size_t u = nq; u < nq + 2; ++u) {
        s.q_kq[u] = f.k;
        s.q_rx[u] = f.r.x();
        s.q_ry[u] = f.r.y();
        s.q_rz[u] = f.r.z();
        s.q_ety[u] = f.e_t.y();
        s.q_etz[u] = f.e_t.z();
      }
      nq += 2;
    }
  }
  lookup_queries(s, nq);
  {
    const double* __restrict qd = s.q_d.data();
    const double* __restrict kq = s.q_kq.data();
    const double* __restrict rx = s.q_rx.data();
    const double* __restrict ry = s.q_ry.data();
    const double* __restrict rz = s.q_rz.data();
    const double* __restrict ety = s.q_ety.data();
    const double* __restrict etz = s.q_etz.data();
    const double* __restrict ca = s.q_ca.data();
    const double* __restrict cn = s.q_cn.data();
    double* __restrict mx = s.q_mx.data();
    double* __restrict my = s.q_my.data();
    double* __restrict mz = s.q_mz.data();
#pragma omp simd
    for (std::size_t j = 0; j < nq; ++j) {  // moment_from: r x F, F = f_x x_B + f_t e_t
      double sn, cs, f_x, f_t;
      simd_math::sincos(qd[j], sn, cs);
      fin_force(kq[j], ca[j], cn[j], sn, cs, f_x, f_t);
      const double fy = f_t * ety[j], fz = f_t * etz[j];
      mx[j] = ry[j] * fz - rz[j] * fy;
      my[j] = rz[j] * f_x - rx[j] * fz;
      mz[j] = rx[j] * fy - ry[j] * f_x;
    }
  }
  std::size_t q = 0;
  for (std::size_t l = 0; l < nl; ++l) {
    // A lane without authority (no pattern on any axis) keeps the zeros written above.
    bool any = false;
    for (std::size_t a = 0; a < kAxes; ++a) any = any || s.flag[l * kAxes + a];
    double yz = std::numeric_limits<double>::infinity(), roll = 0.0;
    for (std::size_t a = 0; a < kAxes; ++a) {
      double capacity = 0.0;
      if (s.flag[l * kAxes + a]) {
        Eigen::Vector3d plus = Eigen::Vector3d::Zero(), minus = Eigen::Vector3d::Zero();
        for (std::size_t k = 0; k < unf; ++k, q += 2) {
          plus += Eigen::Vector3d(s.q_mx[q], s.q_my[q], s.q_mz[q]);
          minus += Eigen::Vector3d(s.q_mx[q + 1], s.q_my[q + 1], s.q_mz[q + 1]);
        }
        capacity = std::fabs((plus - minus).dot(kAxis[a])) / 2;
      }
      if (a < kDirections) yz = std::min(yz, capacity);
      else roll = capacity;
    }
    const int i = s.lanes[l];
    max_moment_yz_nm[i] = any ? yz : 0.0;
    if (max_moment_x_nm) max_moment_x_nm[i] = any ? roll : 0.0;
  }
}

}  // namespace touchdown::core
