// The GNC's model of the body's aerodynamic force and moment (core/body_aero.h): an axisymmetric
// body's loads turn with the crossflow about x_B, and the side force is resolved as the dynamics
// resolves it (C_S = -C_N sin(phi)).
#include "core/body_aero.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <span>
#include <vector>

#include "core/vehicle_config.h"

namespace touchdown::core {
namespace {

using Vec3 = Eigen::Vector3d;

const VehicleConfig& booster() {
  static const VehicleConfig v =
      load_vehicle(std::filesystem::path(TOUCHDOWN_SOURCE_DIR) / "data/vehicles/booster.toml");
  return v;
}

/// The rotation by `angle` about x_B.
Vec3 about_x(const Vec3& v, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {v.x(), c * v.y() - s * v.z(), s * v.y() + c * v.z()};
}

/// Lanes of airflows for the batched functions' tests: lane i at total angle of attack pi i/(n-1)
/// (engine first to nose first), its crossflow turned by phi_step i about x_B, speed speed0 +
/// speed_step i, Mach 0.1 + mach_step i, dynamic pressure qbar_scale (i + 1)^2; all lanes on.
struct LaneAirflows {
  std::array<std::vector<double>, 3> v_air_B;
  std::vector<double> mach, qbar;
  std::vector<std::uint8_t> on;
};
LaneAirflows lane_airflows(int n, double phi_step, double speed0, double speed_step, double mach_step, double qbar_scale) {
  LaneAirflows a;
  for (auto& c : a.v_air_B) c.assign(static_cast<std::size_t>(n), 0.0);
  a.mach.assign(static_cast<std::size_t>(n), 0.0);
  a.qbar.assign(static_cast<std::size_t>(n), 0.0);
  a.on.assign(static_cast<std::size_t>(n), 1);
  for (int i = 0; i < n; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    const double alpha = std::numbers::pi * i / (n - 1), phi = phi_step * i, speed = speed0 + speed_step * i;
    a.v_air_B[0][u] = speed * std::cos(alpha);
    a.v_air_B[1][u] = speed * std::sin(alpha) * std::sin(phi);
    a.v_air_B[2][u] = speed * std::sin(alpha) * std::cos(phi);
    a.mach[u] = 0.1 + mach_step * i;
    a.qbar[u] = qbar_scale * (i + 1) * (i + 1);
  }
  return a;
}

TEST(BodyAero, LoadsTurnWithTheCrossflowAboutTheBodyAxis) {
  // Engine first at 250 m/s with 20 m/s of crossflow, its plane turned about x_B in 30 deg steps:
  // the force and the moment about a CG on the axis turn with it (the session-12 model had the
  // side force's sign flipped, so its loads for a crossflow along y_B were not the loads along z_B
  // turned by 90 deg: the feedforward pushed the wrong way in that plane).
  const VehicleConfig& v = booster();
  const BodyCoefficients ix = body_coefficients(*v.aero_table);
  ASSERT_GE(ix.cn, 0);
  const Vec3 cg(16.0, 0.0, 0.0);
  const double rho = 1.0, mach = 0.75;
  const Vec3 v0(-250.0, 0.0, 20.0);
  const double qbar = 0.5 * rho * v0.squaredNorm();
  const Vec3 f0 = body_aero_force_B_n(*v.aero_table, ix, mach, v0, qbar);
  const Vec3 m0 = body_aero_moment_B_nm(*v.aero_table, ix, mach, v0, qbar, cg);
  ASSERT_GT(std::fabs(f0.z()), 1e3);   // a normal force of kN
  ASSERT_GT(std::fabs(m0.y()), 1e4);   // and a pitching moment of tens of kN m
  for (int k = 1; k < 12; ++k) {
    const double angle = k * std::numbers::pi / 6.0;
    const Vec3 vk = about_x(v0, angle);
    const Vec3 fk = body_aero_force_B_n(*v.aero_table, ix, mach, vk, qbar);
    const Vec3 mk = body_aero_moment_B_nm(*v.aero_table, ix, mach, vk, qbar, cg);
    EXPECT_LT((fk - about_x(f0, angle)).norm(), 1e-9 * f0.norm()) << "crossflow turned by " << 30 * k << " deg";
    EXPECT_LT((mk - about_x(m0, angle)).norm(), 1e-9 * m0.norm()) << "crossflow turned by " << 30 * k << " deg";
  }
}

TEST(BodyAero, TheSideForceIsResolvedAsInTheDynamics) {
  // A pure crossflow along +y_B: C_S = -C_N (sin(phi) = 1), the force -q S C_N along y_B.
  const VehicleConfig& v = booster();
  const BodyCoefficients ix = body_coefficients(*v.aero_table);
  const Vec3 v_air(-250.0, 20.0, 0.0);
  const double qbar = 0.5 * v_air.squaredNorm(), mach = 0.75;
  std::array<double, aerodb::AeroTable::kMaxCoefficients> c{};
  const double alpha_t = std::atan2(20.0, -250.0);
  v.aero_table->lookup_one(mach, alpha_t, 0.0, std::span<double>(c.data(), v.aero_table->n_coefficients()),
                           aerodb::OutOfRange::kClamp);
  const double qs = qbar * v.aero_table->metadata().ref_area_m2;
  const Vec3 f = body_aero_force_B_n(*v.aero_table, ix, mach, v_air, qbar);
  EXPECT_NEAR(f.y(), -qs * c[static_cast<std::size_t>(ix.cn)], 1e-9 * qs);
  EXPECT_NEAR(f.z(), 0.0, 1e-9 * qs);
  EXPECT_NEAR(f.x(), -qs * c[static_cast<std::size_t>(ix.ca)], 1e-9 * qs);
}

TEST(BodyAero, TheBatchedMomentIsTheOneLaneMomentBitForBit) {
  // 61 lanes (not a multiple of any vector width) of airflows from engine first to nose first, Mach
  // 0.1-9 (past the table's end: clamped), crossflow in every plane, CGs off the axis; some lanes
  // off, below 1 m/s or without dynamic pressure (zero, as the one-lane function). The GNC's
  // feedforward takes the batch; the one-lane function is the model the holdable cone's table is
  // checked against (Mission.TheHoldableConesTableIsTheBodyMomentModel).
  const VehicleConfig& v = booster();
  const BodyCoefficients ix = body_coefficients(*v.aero_table);
  constexpr int kN = 61;
  LaneAirflows air = lane_airflows(kN, 0.7, 40.0, 37.0, 0.15, 50.0);
  auto& vb = air.v_air_B;
  auto& mach = air.mach;
  auto& qbar = air.qbar;
  auto& on = air.on;
  std::array<std::vector<double>, 3> cg, mo;
  for (auto* a : {&cg, &mo})
    for (auto& c : *a) c.assign(kN, 0.0);
  for (int i = 0; i < kN; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    cg[0][u] = 14.0 + 0.1 * i;
    cg[1][u] = 0.01 * std::sin(i);
    cg[2][u] = -0.01 * std::cos(i);
  }
  on[3] = on[40] = 0;
  vb[0][7] = 0.5, vb[1][7] = vb[2][7] = 0.0;  // below 1 m/s
  qbar[11] = 0.0;
  BodyAeroScratch scratch;
  body_aero_moments_B_nm(*v.aero_table, ix, kN, on.data(), mach.data(), {vb[0].data(), vb[1].data(), vb[2].data()},
                         qbar.data(), {cg[0].data(), cg[1].data(), cg[2].data()}, {mo[0].data(), mo[1].data(), mo[2].data()},
                         scratch);
  int nonzero = 0;
  for (int i = 0; i < kN; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    const Vec3 one = on[u] ? body_aero_moment_B_nm(*v.aero_table, ix, mach[u], Vec3(vb[0][u], vb[1][u], vb[2][u]),
                                                   qbar[u], Vec3(cg[0][u], cg[1][u], cg[2][u]))
                           : Vec3::Zero();
    for (int a = 0; a < 3; ++a) EXPECT_EQ(mo[static_cast<std::size_t>(a)][u], one[a]) << "lane " << i << ", axis " << a;
    nonzero += one.norm() > 0.0 ? 1 : 0;
  }
  EXPECT_EQ(nonzero, kN - 4);  // all but the lanes off, slow or without dynamic pressure
}

TEST(BodyAero, TheBatchedForceIsTheOneLaneForceBitForBit) {
  // As the moment above: 37 lanes over every airflow angle and Mach 0.1-9, two lanes off and one
  // below 1 m/s (the in-flight wind estimate takes the batch).
  const VehicleConfig& v = booster();
  const BodyCoefficients ix = body_coefficients(*v.aero_table);
  constexpr int kN = 37;
  LaneAirflows air = lane_airflows(kN, 1.3, 25.0, 41.0, 0.24, 80.0);
  auto& vb = air.v_air_B;
  auto& on = air.on;
  const auto& mach = air.mach;
  const auto& qbar = air.qbar;
  std::array<std::vector<double>, 3> fo;
  for (auto& c : fo) c.assign(kN, 0.0);
  on[2] = on[20] = 0;
  vb[0][9] = -0.7, vb[1][9] = vb[2][9] = 0.0;
  BodyAeroScratch scratch;
  body_aero_forces_B_n(*v.aero_table, ix, kN, on.data(), mach.data(), {vb[0].data(), vb[1].data(), vb[2].data()},
                       qbar.data(), {fo[0].data(), fo[1].data(), fo[2].data()}, scratch);
  int nonzero = 0;
  for (int i = 0; i < kN; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    const Vec3 one = on[u] ? body_aero_force_B_n(*v.aero_table, ix, mach[u], Vec3(vb[0][u], vb[1][u], vb[2][u]), qbar[u])
                           : Vec3::Zero();
    for (int a = 0; a < 3; ++a) EXPECT_EQ(fo[static_cast<std::size_t>(a)][u], one[a]) << "lane " << i << ", axis " << a;
    nonzero += one.norm() > 0.0 ? 1 : 0;
  }
  EXPECT_EQ(nonzero, kN - 3);
}

TEST(BodyAero, TheBatchedStiffnessIsTheOneLaneStiffnessBitForBit) {
  // 45 lanes of total angles of attack over [0, pi] (the ends clamp the finite difference), Mach
  // 0.1-9 (past the table: clamped), CGs along the body; lanes not due are not written.
  const VehicleConfig& v = booster();
  const BodyCoefficients ix = body_coefficients(*v.aero_table);
  constexpr int kN = 45;
  std::vector<double> mach(kN), alpha(kN), qbar(kN), cg_x(kN), out(kN, -7.0);
  std::vector<std::uint8_t> due(kN, 1);
  for (int i = 0; i < kN; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    alpha[u] = std::numbers::pi * i / (kN - 1);
    mach[u] = 0.1 + 0.2 * i;
    qbar[u] = 1.0 + 300.0 * i;
    cg_x[u] = 12.0 + 0.2 * i;
  }
  due[5] = due[30] = 0;
  BodyAeroScratch scratch;
  aero_stiffnesses_nmprad(*v.aero_table, ix, kN, due.data(), mach.data(), alpha.data(), qbar.data(), cg_x.data(),
                          out.data(), scratch);
  int nonzero = 0;
  for (int i = 0; i < kN; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    if (!due[u]) {
      EXPECT_EQ(out[u], -7.0) << "lane " << i;
      continue;
    }
    const double one = aero_stiffness_nmprad(*v.aero_table, ix, mach[u], alpha[u], qbar[u], cg_x[u]);
    EXPECT_EQ(out[u], one) << "lane " << i;
    nonzero += one != 0.0 ? 1 : 0;
  }
  EXPECT_GT(nonzero, kN / 2);
}

}  // namespace
}  // namespace touchdown::core
