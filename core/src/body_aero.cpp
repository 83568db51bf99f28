#include "core/body_aero.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>

#include "core/simd_math.h"

namespace touchdown::core {

using Vec3 = Eigen::Vector3d;

BodyCoefficients body_coefficients(const aerodb::AeroTable& table) {
  return {table.coefficient_index("CA"), table.coefficient_index("CN"), table.coefficient_index("Cm")};
}

namespace {

// The stiffness's finite difference: the total angles of attack 0.03 rad either side (within
// [0, pi]), and the slope from the coefficients there (both functions below: the same operations).
constexpr double kStiffnessStep_rad = 0.03;
inline double stiffness_lo(double alpha_t_rad) { return std::max(alpha_t_rad - kStiffnessStep_rad, 0.0); }
inline double stiffness_hi(double alpha_t_rad) { return std::min(alpha_t_rad + kStiffnessStep_rad, std::numbers::pi); }
inline double stiffness_from(const aerodb::AeroMetadata& md, double cn_lo, double cm_lo_table, double cn_hi,
                             double cm_hi_table, double alpha_t_rad, double qbar_pa, double cg_x_m) {
  const double arm = (*md.mrp_B_m)[0] - cg_x_m;
  const double cm_lo = cm_lo_table + cn_lo * arm / md.ref_length_m;
  const double cm_hi = cm_hi_table + cn_hi * arm / md.ref_length_m;
  return qbar_pa * md.ref_area_m2 * md.ref_length_m * (cm_hi - cm_lo) / (stiffness_hi(alpha_t_rad) - stiffness_lo(alpha_t_rad));
}

}  // namespace

double aero_stiffness_nmprad(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach,
                             double alpha_t_rad, double qbar_pa, double cg_x_m) {
  const aerodb::AeroMetadata& md = table.metadata();
  const int i_cn = ix.cn;
  const int i_cm = ix.cm;
  if (i_cn < 0 || i_cm < 0 || !md.mrp_B_m) return 0.0;
  std::array<double, aerodb::AeroTable::kMaxCoefficients> a{}, b{};
  table.lookup_one(mach, stiffness_lo(alpha_t_rad), 0.0, std::span<double>(a.data(), table.n_coefficients()),
                   aerodb::OutOfRange::kClamp);
  table.lookup_one(mach, stiffness_hi(alpha_t_rad), 0.0, std::span<double>(b.data(), table.n_coefficients()),
                   aerodb::OutOfRange::kClamp);
  const auto cn = static_cast<std::size_t>(i_cn), cm = static_cast<std::size_t>(i_cm);
  return stiffness_from(md, a[cn], a[cm], b[cn], b[cm], alpha_t_rad, qbar_pa, cg_x_m);
}

void aero_stiffnesses_nmprad(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                             const double* mach, const double* alpha_t_rad, const double* qbar_pa, const double* cg_x_m,
                             double* out, BodyAeroScratch& s) {
  const aerodb::AeroMetadata& md = table.metadata();
  s.lanes.clear();
  for (int i = 0; i < n; ++i)
    if (on[i]) s.lanes.push_back(i);
  const std::size_t m = s.lanes.size();
  if (m == 0) return;
  if (ix.cn < 0 || ix.cm < 0 || !md.mrp_B_m) {
    for (const int i : s.lanes) out[i] = 0.0;
    return;
  }
  for (auto* v : {&s.mach, &s.alpha, &s.zero, &s.sin_phi}) v->resize(m);  // sin_phi: the upper angles here
  const std::size_t n_coef = table.n_coefficients();
  std::array<double*, aerodb::AeroTable::kMaxCoefficients> lo{}, hi{};
  for (std::size_t c = 0; c < n_coef; ++c) {
    s.coef[c].resize(m);
    s.coef_hi[c].resize(m);
    lo[c] = s.coef[c].data();
    hi[c] = s.coef_hi[c].data();
  }
  for (std::size_t j = 0; j < m; ++j) {
    const int i = s.lanes[j];
    s.mach[j] = mach[i];
    s.alpha[j] = stiffness_lo(alpha_t_rad[i]);
    s.sin_phi[j] = stiffness_hi(alpha_t_rad[i]);
    s.zero[j] = 0.0;
  }
  table.lookup(m, s.mach.data(), s.alpha.data(), s.zero.data(), s.zero.data(), std::span<double* const>(lo.data(), n_coef),
               aerodb::OutOfRange::kClamp);
  table.lookup(m, s.mach.data(), s.sin_phi.data(), s.zero.data(), s.zero.data(), std::span<double* const>(hi.data(), n_coef),
               aerodb::OutOfRange::kClamp);
  const auto cn = static_cast<std::size_t>(ix.cn), cm = static_cast<std::size_t>(ix.cm);
  for (std::size_t j = 0; j < m; ++j) {
    const int i = s.lanes[j];
    out[i] = stiffness_from(md, s.coef[cn][j], s.coef[cm][j], s.coef_hi[cn][j], s.coef_hi[cm][j], alpha_t_rad[i],
                            qbar_pa[i], cg_x_m[i]);
  }
}

namespace {

/// The total angle of attack of `v_air_B` and the crossflow's direction.
struct PlaneGeometry {
  double alpha_t = 0, sin_phi = 0, cos_phi = 1;
};
// sqrt(vy^2 + vz^2) and simd_math's atan2 (within 2 ulp of std::atan2) since session 23, so the
// lanes' loop vectorises; libm's hypot and atan2 before (airspeeds are far from overflow). The sum
// of squares is an explicit FMA, so the vector loop and the one-lane functions fuse it alike.
inline PlaneGeometry plane_geometry(double vx, double vy, double vz) {
  PlaneGeometry g;
  const double cross = std::sqrt(std::fma(vy, vy, vz * vz));
  g.alpha_t = simd_math::atan2(cross, vx);
  g.sin_phi = cross > 1e-9 ? vy / cross : 0.0;
  g.cos_phi = cross > 1e-9 ? vz / cross : 1.0;
  return g;
}

/// The table's coefficients at the total angle of attack of `v_air_B` and the crossflow's
/// direction: what both the force and the moment resolve into body axes (one lookup).
struct PlaneTerms {
  double qs = 0, ca = 0, cn = 0, cm = 0, sin_phi = 0, cos_phi = 1;
};
PlaneTerms plane_terms(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach, const Vec3& v_air_B,
                       double qbar_pa) {
  PlaneTerms p;
  const PlaneGeometry g = plane_geometry(v_air_B.x(), v_air_B.y(), v_air_B.z());
  p.sin_phi = g.sin_phi;
  p.cos_phi = g.cos_phi;
  std::array<double, aerodb::AeroTable::kMaxCoefficients> c{};
  table.lookup_one(mach, g.alpha_t, 0.0, std::span<double>(c.data(), table.n_coefficients()), aerodb::OutOfRange::kClamp);
  p.ca = c[static_cast<std::size_t>(ix.ca)];
  p.cn = c[static_cast<std::size_t>(ix.cn)];
  p.cm = ix.cm >= 0 ? c[static_cast<std::size_t>(ix.cm)] : 0.0;
  p.qs = qbar_pa * table.metadata().ref_area_m2;
  return p;
}

/// The side force against the crossflow, as RigidBodyDynamics resolves it (C_S = -C_N sin(phi)).
/// Until session 13 the GNC had +q S C_N sin(phi) here: the feedforward's normal-force transfer
/// had the wrong sign for a crossflow along y_B.
Vec3 plane_force(const PlaneTerms& p) {
  return Vec3(-p.qs * p.ca, -p.qs * p.cn * p.sin_phi, -p.qs * p.cn * p.cos_phi);
}

/// The moment about the CG of the terms `p` (both moment functions below: the same operations).
inline Vec3 plane_moment(const PlaneTerms& p, const aerodb::AeroMetadata& md, const Vec3& cg_B_m) {
  const Vec3 m_mrp(0.0, p.qs * md.ref_length_m * p.cm * p.cos_phi, -p.qs * md.ref_span_m * p.cm * p.sin_phi);
  const Vec3 arm = Vec3((*md.mrp_B_m)[0], (*md.mrp_B_m)[1], (*md.mrp_B_m)[2]) - cg_B_m;
  return m_mrp + arm.cross(plane_force(p));
}

}  // namespace

Vec3 body_aero_moment_B_nm(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach, const Vec3& v_air_B,
                           double qbar_pa, const Vec3& cg_B_m) {
  const aerodb::AeroMetadata& md = table.metadata();
  if (ix.ca < 0 || ix.cn < 0 || ix.cm < 0 || !md.mrp_B_m || v_air_B.norm() < 1.0 || qbar_pa <= 0.0) return Vec3::Zero();
  return plane_moment(plane_terms(table, ix, mach, v_air_B, qbar_pa), md, cg_B_m);
}

namespace {

// The plane terms of the lanes i < n with on[i], a speed of at least 1 m/s and dynamic pressure,
// with one batched lookup (the bits of lookup_one): `emit(i, terms)` for each.
template <typename Emit>
void plane_terms_lanes(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                       const double* mach, const std::array<const double*, 3>& v_air_B_mps, const double* qbar_pa,
                       BodyAeroScratch& s, Emit emit) {
  auto v_at = [&](int i) { return Vec3(v_air_B_mps[0][i], v_air_B_mps[1][i], v_air_B_mps[2][i]); };
  // The lanes with loads, and their geometry (plane_geometry, as the one-lane functions).
  s.lanes.clear();
  for (int i = 0; i < n; ++i)
    if (on[i] && !(v_at(i).norm() < 1.0) && qbar_pa[i] > 0.0) s.lanes.push_back(i);
  const std::size_t m = s.lanes.size();
  if (m == 0) return;
  for (auto* v : {&s.mach, &s.alpha, &s.zero, &s.sin_phi, &s.cos_phi}) v->resize(m);
  const std::size_t n_coef = table.n_coefficients();
  std::array<double*, aerodb::AeroTable::kMaxCoefficients> out{};
  for (std::size_t c = 0; c < n_coef; ++c) {
    s.coef[c].resize(m);
    out[c] = s.coef[c].data();
  }
  {
    const int* __restrict lanes = s.lanes.data();
    const double* __restrict vx = v_air_B_mps[0];
    const double* __restrict vy = v_air_B_mps[1];
    const double* __restrict vz = v_air_B_mps[2];
    double* __restrict q_mach = s.mach.data();
    double* __restrict q_alpha = s.alpha.data();
    double* __restrict q_zero = s.zero.data();
    double* __restrict q_sin = s.sin_phi.data();
    double* __restrict q_cos = s.cos_phi.data();
#pragma omp simd
    for (std::size_t j = 0; j < m; ++j) {
      const int i = lanes[j];
      const PlaneGeometry g = plane_geometry(vx[i], vy[i], vz[i]);
      q_mach[j] = mach[i];
      q_alpha[j] = g.alpha_t;
      q_zero[j] = 0.0;
      q_sin[j] = g.sin_phi;
      q_cos[j] = g.cos_phi;
    }
  }
  table.lookup(m, s.mach.data(), s.alpha.data(), s.zero.data(), s.zero.data(), std::span<double* const>(out.data(), n_coef),
               aerodb::OutOfRange::kClamp);
  const double* ca = s.coef[static_cast<std::size_t>(ix.ca)].data();
  const double* cn = s.coef[static_cast<std::size_t>(ix.cn)].data();
  const double* cm = ix.cm >= 0 ? s.coef[static_cast<std::size_t>(ix.cm)].data() : nullptr;
  for (std::size_t j = 0; j < m; ++j) {
    const int i = s.lanes[j];
    PlaneTerms p;
    p.sin_phi = s.sin_phi[j];
    p.cos_phi = s.cos_phi[j];
    p.ca = ca[j];
    p.cn = cn[j];
    p.cm = cm ? cm[j] : 0.0;
    p.qs = qbar_pa[i] * table.metadata().ref_area_m2;
    emit(i, p);
  }
}

}  // namespace

void body_aero_moments_B_nm(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                            const double* mach, const std::array<const double*, 3>& v_air_B_mps, const double* qbar_pa,
                            const std::array<const double*, 3>& cg_B_m, const std::array<double*, 3>& moment_B_nm,
                            BodyAeroScratch& s) {
  for (std::size_t a = 0; a < 3; ++a) std::fill(moment_B_nm[a], moment_B_nm[a] + std::max(n, 0), 0.0);
  const aerodb::AeroMetadata& md = table.metadata();
  if (ix.ca < 0 || ix.cn < 0 || ix.cm < 0 || !md.mrp_B_m || n <= 0) return;
  plane_terms_lanes(table, ix, n, on, mach, v_air_B_mps, qbar_pa, s, [&](int i, const PlaneTerms& p) {
    const Vec3 mo = plane_moment(p, md, Vec3(cg_B_m[0][i], cg_B_m[1][i], cg_B_m[2][i]));
    for (int a = 0; a < 3; ++a) moment_B_nm[static_cast<std::size_t>(a)][i] = mo[a];
  });
}

void body_aero_forces_B_n(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                          const double* mach, const std::array<const double*, 3>& v_air_B_mps, const double* qbar_pa,
                          const std::array<double*, 3>& force_B_n, BodyAeroScratch& s) {
  for (std::size_t a = 0; a < 3; ++a) std::fill(force_B_n[a], force_B_n[a] + std::max(n, 0), 0.0);
  if (ix.ca < 0 || ix.cn < 0 || n <= 0) return;
  plane_terms_lanes(table, ix, n, on, mach, v_air_B_mps, qbar_pa, s, [&](int i, const PlaneTerms& p) {
    const Vec3 f = plane_force(p);
    for (int a = 0; a < 3; ++a) force_B_n[static_cast<std::size_t>(a)][i] = f[a];
  });
}

Vec3 body_aero_force_B_n(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach, const Vec3& v_air_B,
                         double qbar_pa) {
  if (ix.ca < 0 || ix.cn < 0 || v_air_B.norm() < 1.0 || qbar_pa <= 0.0) return Vec3::Zero();
  return plane_force(plane_terms(table, ix, mach, v_air_B, qbar_pa));
}

}  // namespace touchdown::core
