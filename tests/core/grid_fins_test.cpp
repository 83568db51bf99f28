#include "core/grid_fins.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "aerodb/aero_builder.h"
#include "core/vehicle_config.h"

namespace touchdown::core {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::filesystem::path kSource = TOUCHDOWN_SOURCE_DIR;

// Loads are sums of a few products of O(1e4) N and O(10) m from the same table values: rounding only.
constexpr double kLoadRelTol = 1e-12;
// The allocation iterates to the table model's fixed point; its prediction must match the desired
// moment (feasible case) and add_loads() at the commanded deflections to this fraction of |M|.
constexpr double kAllocationRelTol = 2e-3;

std::shared_ptr<const aerodb::AeroTable> shipped_table() {
  static const auto table = std::make_shared<const aerodb::AeroTable>(aerodb::build_aero_table(
      aerodb::read_csv_inputs({kSource / "data/aero/grid_fins.csv"}), aerodb::BuildOptions{}));
  return table;
}

GridFinConfig default_config() {
  GridFinConfig c;
  c.table = shipped_table();
  return c;
}

// Per-lane inputs of one flight condition in every (padded) lane.
struct Flow {
  std::vector<double> vx, vy, vz, rho, mach, cgx, cgy, cgz, wx, wy, wz;
  Flow(int n, Eigen::Vector3d v_air, double density, double mach_number, Eigen::Vector3d cg = {15.0, 0.0, 0.0},
       Eigen::Vector3d w = Eigen::Vector3d::Zero())
      : vx(n, v_air.x()), vy(n, v_air.y()), vz(n, v_air.z()), rho(n, density), mach(n, mach_number), cgx(n, cg.x()),
        cgy(n, cg.y()), cgz(n, cg.z()), wx(n, w.x()), wy(n, w.y()), wz(n, w.z()) {}
  std::array<const double*, 3> v() const { return {vx.data(), vy.data(), vz.data()}; }
  std::array<const double*, 3> w() const { return {wx.data(), wy.data(), wz.data()}; }
  CgArrays cg() const { return {cgx.data(), cgy.data(), cgz.data()}; }
};

struct Loads {
  BodyLoads loads;
  explicit Loads(int n) : loads(n) { loads.zero(); }
  Eigen::Vector3d force(int i = 0) const {
    const BodyLoadsView v = loads.view();
    return {v.force_B_n[0][i], v.force_B_n[1][i], v.force_B_n[2][i]};
  }
  Eigen::Vector3d moment(int i = 0) const {
    const BodyLoadsView v = loads.view();
    return {v.moment_B_nm[0][i], v.moment_B_nm[1][i], v.moment_B_nm[2][i]};
  }
};

Loads loads_of(GridFins& fins, const Flow& f, bool with_rates = false) {
  Loads l(fins.n_lanes());
  if (with_rates) {
    fins.add_loads(f.v(), f.rho.data(), f.mach.data(), f.cg(), l.loads.view(), f.w());
  } else {
    fins.add_loads(f.v(), f.rho.data(), f.mach.data(), f.cg(), l.loads.view());
  }
  return l;
}

void deploy_with(GridFins& fins, const std::vector<double>& deflection_rad, double fraction = 1.0) {
  for (int i = 0; i < fins.n_padded(); ++i) fins.set_state(i, fraction, deflection_rad.data());
}

std::array<double, 2> table_ca_cn(double mach, double alpha_rad) {
  std::array<double, 2> out{};
  shipped_table()->lookup_one(mach, alpha_rad, 0.0, out, aerodb::OutOfRange::kError);
  return out;  // CA, CN (the table's order)
}

TEST(GridFins, EachFinsDeflectionGivesTheDocumentedForceAndMomentSigns) {
  // Descent engine first at Mach 0.6, rho 0.6: v_air_B = (-200, 0, 0), CG on the axis at 15 m.
  const double v = 200.0, rho = 0.6, mach = 0.6, delta = 5.0 * kDeg;
  const Flow flow(kLaneAlign, {-v, 0.0, 0.0}, rho, mach);
  const auto c = table_ca_cn(mach, delta);  // no crossflow: alpha = delta
  ASSERT_GT(c[1], 0.0);
  for (int k = 0; k < 4; ++k) {
    GridFins fins(default_config(), 1);
    std::vector<double> d(4, 0.0);
    d[static_cast<std::size_t>(k)] = delta;
    deploy_with(fins, d);
    const Loads l = loads_of(fins, flow);
    const double phi = (45.0 + 90.0 * k) * kDeg;
    EXPECT_NEAR(fins.config().azimuth_rad(k), phi, 1e-15);
    const double kq = 1.8 * 0.5 * rho * v * v;
    const double f_x = kq * (c[0] * std::cos(delta) + c[1] * std::sin(delta));
    const double f_t = kq * (c[1] * std::cos(delta) - c[0] * std::sin(delta));
    const Eigen::Vector3d e_r(0.0, std::cos(phi), std::sin(phi)), e_t(0.0, -std::sin(phi), std::cos(phi));
    const Eigen::Vector3d force = f_x * Eigen::Vector3d::UnitX() + f_t * e_t;
    const Eigen::Vector3d r = Eigen::Vector3d(38.0 - 15.0, 0.0, 0.0) + 2.75 * e_r;
    const Eigen::Vector3d expected = r.cross(force);
    // The three undeflected fins add their drag along +x_B, each with its own small moment.
    Eigen::Vector3d others_force = Eigen::Vector3d::Zero(), others_moment = Eigen::Vector3d::Zero();
    const auto c0 = table_ca_cn(mach, 0.0);
    for (int j = 0; j < 4; ++j) {
      if (j == k) continue;
      const double pj = (45.0 + 90.0 * j) * kDeg;
      const Eigen::Vector3d fj(kq * c0[0], 0.0, 0.0);
      others_force += fj;
      others_moment += (Eigen::Vector3d(23.0, 2.75 * std::cos(pj), 2.75 * std::sin(pj))).cross(fj);
    }
    EXPECT_NEAR((l.force() - force - others_force).norm(), 0.0, kLoadRelTol * force.norm()) << k;
    EXPECT_NEAR((l.moment() - expected - others_moment).norm(), 0.0, kLoadRelTol * expected.norm()) << k;
    // Signs the allocation relies on: +roll for every fin; pitch/yaw -(x_cp - x_cg) (cos phi, sin phi).
    const Eigen::Vector3d m = expected;
    EXPECT_GT(m.x(), 0.0) << k;
    EXPECT_EQ(std::signbit(m.y()), std::cos(phi) > 0) << k;
    EXPECT_EQ(std::signbit(m.z()), std::sin(phi) > 0) << k;
    EXPECT_GT(force.dot(e_t), 0.0) << k;  // a positive deflection pushes the fin along +e_t
  }
}

TEST(GridFins, StowedFinsGiveNoLoadsAndAddLoadsAddsToWhatIsThere) {
  GridFins fins(default_config(), 2);
  deploy_with(fins, {0.1, -0.2, 0.3, 0.05}, 0.0);
  const Flow flow(fins.n_padded(), {-300.0, 20.0, -10.0}, 0.4, 0.9);
  Loads l(fins.n_lanes());
  const BodyLoadsView view = l.loads.view();
  view.force_B_n[1][1] = 7.0;
  view.moment_B_nm[2][1] = -3.0;
  fins.add_loads(flow.v(), flow.rho.data(), flow.mach.data(), flow.cg(), view);
  EXPECT_EQ(l.force(0), Eigen::Vector3d::Zero());
  EXPECT_EQ(l.moment(0), Eigen::Vector3d::Zero());
  EXPECT_EQ(l.force(1), Eigen::Vector3d(0.0, 7.0, 0.0));
  EXPECT_EQ(l.moment(1), Eigen::Vector3d(0.0, 0.0, -3.0));
}

TEST(GridFins, LoadsScaleWithDynamicPressureAndDeployedFraction) {
  GridFins fins(default_config(), 1);
  const std::vector<double> d = {4 * kDeg, -2 * kDeg, 7 * kDeg, 1 * kDeg};
  deploy_with(fins, d);
  const Eigen::Vector3d v(-250.0, 12.0, -8.0);
  const Loads base = loads_of(fins, Flow(fins.n_padded(), v, 0.5, 0.8));
  // Same Mach (coefficients) and flow angles: density x2 and speed x3 give qbar x2 and x9.
  const Loads dense = loads_of(fins, Flow(fins.n_padded(), v, 1.0, 0.8));
  const Loads fast = loads_of(fins, Flow(fins.n_padded(), 3.0 * v, 0.5, 0.8));
  EXPECT_NEAR((dense.force() - 2 * base.force()).norm(), 0.0, kLoadRelTol * dense.force().norm());
  EXPECT_NEAR((fast.moment() - 9 * base.moment()).norm(), 0.0, kLoadRelTol * fast.moment().norm());
  // Deployment from stowed at 1 / deploy_time_s: after 0.6 s of 2 s the fraction is 0.3.
  GridFins unfolding(default_config(), 1);
  deploy_with(unfolding, d, 0.0);
  unfolding.deploy_command()[0] = 1.0;
  unfolding.advance(0.6);
  EXPECT_NEAR(unfolding.deployed_fraction()[0], 0.3, 1e-15);
  const Loads partial = loads_of(unfolding, Flow(unfolding.n_padded(), v, 0.5, 0.8));
  EXPECT_NEAR((partial.force() - 0.3 * base.force()).norm(), 0.0, kLoadRelTol * base.force().norm());
  EXPECT_NEAR((partial.moment() - 0.3 * base.moment()).norm(), 0.0, kLoadRelTol * base.moment().norm());
  // The per-lane coefficient scale (a campaign dispersion) scales the loads, and the control
  // authority the allocation sees, by the same factor.
  GridFins scaled(default_config(), 1);
  deploy_with(scaled, d);
  scaled.coefficient_scale()[0] = 1.15;
  const Loads more = loads_of(scaled, Flow(scaled.n_padded(), v, 0.5, 0.8));
  EXPECT_NEAR((more.force() - 1.15 * base.force()).norm(), 0.0, kLoadRelTol * more.force().norm());
  EXPECT_NEAR((more.moment() - 1.15 * base.moment()).norm(), 0.0, kLoadRelTol * more.moment().norm());
}

TEST(GridFins, DeploymentIsAConstantRateRampBothWays) {
  GridFins fins(default_config(), 1);
  fins.deploy_command()[0] = 1.0;
  for (int s = 0; s < 10; ++s) fins.advance(0.1);  // 1 s of 2
  EXPECT_NEAR(fins.deployed_fraction()[0], 0.5, 1e-12);
  fins.advance(5.0);
  EXPECT_EQ(fins.deployed_fraction()[0], 1.0);  // held at fully deployed
  fins.deploy_command()[0] = 0.0;
  fins.advance(0.5);
  EXPECT_NEAR(fins.deployed_fraction()[0], 0.75, 1e-12);
}

TEST(GridFins, ActuatorIsARateLimitedLagClampedToTheDeflectionLimit) {
  GridFins fins(default_config(), 1);
  deploy_with(fins, {0, 0, 0, 0});
  // Step of 10 deg, rate 40 deg/s, tau 0.05 s: saturated while the error exceeds rate*tau = 2 deg,
  // i.e. for 0.2 s, so after 0.1 s the fin has ramped 4 deg; then exponential.
  fins.deflection_command_rad(0)[0] = 10 * kDeg;
  fins.deflection_command_rad(1)[0] = 35 * kDeg;  // beyond the 20 deg limit
  fins.advance(0.1);
  EXPECT_NEAR(fins.deflection_rad(0)[0], 4 * kDeg, 1e-12);
  fins.advance(0.15);  // t = 0.25 s: 0.05 s into the linear regime, error 2 deg * exp(-1)
  EXPECT_NEAR(fins.deflection_rad(0)[0], 10 * kDeg - 2 * kDeg * std::exp(-1.0), 1e-12);
  for (int s = 0; s < 200; ++s) fins.advance(0.01);
  EXPECT_NEAR(fins.deflection_rad(0)[0], 10 * kDeg, 1e-12);
  EXPECT_NEAR(fins.deflection_rad(1)[0], 20 * kDeg, 1e-12);
  // Exact for held commands: one step of 0.3 s equals 30 steps of 0.01 s.
  GridFins a(default_config(), 1), b(default_config(), 1);
  a.deflection_command_rad(2)[0] = b.deflection_command_rad(2)[0] = -12 * kDeg;
  a.advance(0.3);
  for (int s = 0; s < 30; ++s) b.advance(0.01);
  EXPECT_NEAR(a.deflection_rad(2)[0], b.deflection_rad(2)[0], 1e-14);
  EXPECT_NEAR(a.deflection_rad(2)[0], rate_limited_lag_step(0.0, -12 * kDeg, 0.05, 40 * kDeg, 0.3), 1e-15);
}

TEST(GridFins, UndeflectedFinsAboveTheCgStabiliseAndDampLikeTailFeathers) {
  GridFins fins(default_config(), 1);
  deploy_with(fins, {0, 0, 0, 0});
  // Air-relative velocity with a +z component: the restoring moment turns -x_B toward the velocity,
  // i.e. positive about y_B; with the body upwash the fins' normal force is (1 + a^2/r^2) larger.
  const Loads l = loads_of(fins, Flow(fins.n_padded(), {-200.0, 0.0, 6.0}, 0.6, 0.6));
  EXPECT_GT(l.moment().y(), 0.0);
  EXPECT_LT(l.force().z(), 0.0);
  EXPECT_NEAR(l.moment().x(), 0.0, 1e-9 * l.moment().norm());
  EXPECT_NEAR(l.moment().z(), 0.0, 1e-9 * l.moment().norm());
  GridFinConfig bare = default_config();
  bare.body_radius_m = 0.0;
  GridFins no_upwash(bare, 1);
  deploy_with(no_upwash, {0, 0, 0, 0});
  const Loads lb = loads_of(no_upwash, Flow(no_upwash.n_padded(), {-200.0, 0.0, 6.0}, 0.6, 0.6));
  const double k_t = 1 + std::pow(1.83 / 2.75, 2);
  // Linear range (1.2 deg of crossflow): the ratio of the lateral forces is the upwash factor.
  constexpr double kLinearityTol = 0.01;  // sin(a)|cos(a)| and table interpolation over 0-2 deg
  EXPECT_NEAR(l.force().z() / lb.force().z(), k_t, kLinearityTol * k_t);
  // A pitch rate moves the fins (above the CG) along -z: the force is +z, the moment opposes the rate.
  const Loads lr = loads_of(fins, Flow(fins.n_padded(), {-200.0, 0.0, 0.0}, 0.6, 0.6, {15.0, 0.0, 0.0}, {0.0, 0.1, 0.0}),
                            true);
  EXPECT_GT(lr.force().z(), 0.0);
  EXPECT_LT(lr.moment().y(), 0.0);
  // A roll rate: each fin moves along +e_t at p r_cp; the rolling moment opposes it (no upwash on it).
  const Loads lp = loads_of(fins, Flow(fins.n_padded(), {-200.0, 0.0, 0.0}, 0.6, 0.6, {15.0, 0.0, 0.0}, {0.2, 0.0, 0.0}),
                            true);
  EXPECT_LT(lp.moment().x(), 0.0);
  const Loads lpb =
      loads_of(no_upwash, Flow(no_upwash.n_padded(), {-200.0, 0.0, 0.0}, 0.6, 0.6, {15.0, 0.0, 0.0}, {0.2, 0.0, 0.0}), true);
  EXPECT_NEAR(lp.moment().x(), lpb.moment().x(), 1e-9 * std::fabs(lpb.moment().x()));
}

// A subsonic descent condition (by default with a small crossflow, whose static fin moment the
// allocation trims), CG at 15 m, fins deployed and undeflected.
struct Scenario {
  Eigen::Vector3d v_air;
  GridFins fins{default_config(), 3};
  Flow flow;
  std::vector<double> mx, my, mz, ax, ay, az, yz, x;
  explicit Scenario(Eigen::Vector3d v = {-200.0, 4.0, -3.0})
      : v_air(v), flow(fins.n_padded(), v, 0.6, 0.6), mx(static_cast<std::size_t>(fins.n_padded())), my(mx.size()),
        mz(mx.size()), ax(mx.size()), ay(mx.size()), az(mx.size()), yz(mx.size()), x(mx.size()) {
    deploy_with(fins, {0, 0, 0, 0});
    fins.control_authority(flow.cg(), flow.v(), flow.rho.data(), flow.mach.data(), yz.data(), x.data());
  }
  void allocate(const Eigen::Vector3d& m) {
    std::fill(mx.begin(), mx.end(), m.x());
    std::fill(my.begin(), my.end(), m.y());
    std::fill(mz.begin(), mz.end(), m.z());
    fins.allocate(flow.cg(), {mx.data(), my.data(), mz.data()}, flow.v(), flow.rho.data(), flow.mach.data(),
                  {ax.data(), ay.data(), az.data()});
  }
  Eigen::Vector3d achieved(int i = 0) const { return {ax[static_cast<std::size_t>(i)], ay[static_cast<std::size_t>(i)], az[static_cast<std::size_t>(i)]}; }
  std::vector<double> commands(int i = 0) {
    std::vector<double> d;
    for (int k = 0; k < fins.n_fins(); ++k) d.push_back(fins.deflection_command_rad(k)[i]);
    return d;
  }
  // Moment of the loads model with every fin at its commanded deflection.
  Eigen::Vector3d flown() {
    GridFins copy(fins.config(), 1);
    deploy_with(copy, commands());
    return loads_of(copy, Flow(copy.n_padded(), v_air, 0.6, 0.6)).moment();
  }
};

TEST(GridFinAllocation, FeasibleMomentIsAchievedAndMatchesTheLoadsModel) {
  Scenario s;
  ASSERT_GT(s.yz[0], 1e5);  // N m: 23 m arm x ~1e4 N per fin
  const Eigen::Vector3d wanted(0.2 * s.x[0], 0.3 * s.yz[0], -0.25 * s.yz[0]);
  s.allocate(wanted);
  EXPECT_NEAR((s.achieved() - wanted).norm(), 0.0, kAllocationRelTol * wanted.norm());
  EXPECT_NEAR((s.flown() - wanted).norm(), 0.0, kAllocationRelTol * wanted.norm());
  for (double d : s.commands()) EXPECT_LT(std::fabs(d), s.fins.config().deflection_max_rad);
  // Every padded lane computed the same.
  for (int i = 1; i < s.fins.n_padded(); ++i) EXPECT_EQ(s.achieved(i), s.achieved(0)) << i;
}

TEST(GridFinAllocation, PurePitchUsesTheCosinePatternAndTrimsTheStaticMoment) {
  Scenario s;
  s.allocate({0.0, 0.2 * s.yz[0], 0.0});
  const std::vector<double> d = s.commands();
  for (int k = 0; k < 4; ++k) {
    // +pitch needs F_t ~ -cos(phi): fins with cos(phi) > 0 deflect negative.
    const double phi = s.fins.config().azimuth_rad(k);
    EXPECT_EQ(std::signbit(d[static_cast<std::size_t>(k)]), std::cos(phi) > 0) << k;
  }
  EXPECT_NEAR((s.achieved() - Eigen::Vector3d(0.0, 0.2 * s.yz[0], 0.0)).norm(), 0.0, kAllocationRelTol * 0.2 * s.yz[0]);
  // A zero demand cancels the fins' own static moment in the crossflow.
  s.allocate(Eigen::Vector3d::Zero());
  EXPECT_LT(s.achieved().norm(), kAllocationRelTol * s.yz[0]);
  EXPECT_LT(s.flown().norm(), kAllocationRelTol * s.yz[0]);
}

TEST(GridFinAllocation, SaturationKeepsPitchYawDirectionAndGivesRollTheRemainder) {
  Scenario s({-200.0, 0.0, 0.0});  // no crossflow: no static moment to trim, capacities as computed
  const double dmax = s.fins.config().deflection_max_rad;
  // Three times the authority in pitch and yaw together: limits hit, direction kept.
  const Eigen::Vector3d wanted(0.0, 3.0 * s.yz[0], 3.0 * s.yz[0]);
  s.allocate(wanted);
  const std::vector<double> d = s.commands();
  const double largest = std::fabs(*std::max_element(d.begin(), d.end(), [](double a, double b) { return std::fabs(a) < std::fabs(b); }));
  EXPECT_NEAR(largest, dmax, 1e-12);
  for (double v : d) EXPECT_LE(std::fabs(v), dmax);
  const Eigen::Vector3d a = s.achieved();
  const double cos_angle = Eigen::Vector2d(a.y(), a.z()).normalized().dot(Eigen::Vector2d(1, 1).normalized());
  EXPECT_GT(cos_angle, 0.999);  // within 2.6 deg of the demanded direction
  // The diagonal is the X layout's weakest direction: the authority is what it gets.
  EXPECT_NEAR(Eigen::Vector2d(a.y(), a.z()).norm(), s.yz[0], 0.05 * s.yz[0]);
  EXPECT_LT(std::fabs(a.x()), 0.05 * s.x[0]);
  // Pitch at the authority plus a roll demand: pitch is kept, roll gets what is left.
  s.allocate({s.x[0], s.yz[0], 0.0});
  EXPECT_NEAR(s.achieved().y(), s.yz[0], 0.02 * s.yz[0]);
  EXPECT_LT(s.achieved().x(), 0.5 * s.x[0]);
  EXPECT_GE(s.achieved().x(), 0.0);
  // Roll alone within authority is met with the equal-deflection pattern.
  s.allocate({0.5 * s.x[0], 0.0, 0.0});
  EXPECT_NEAR(s.achieved().x(), 0.5 * s.x[0], kAllocationRelTol * s.x[0]);
}

TEST(GridFinAllocation, AuthorityIsTheSaturatedPitchMomentAndZeroWhenStowed) {
  Scenario s({-200.0, 0.0, 0.0});
  s.allocate({0.0, 10.0 * s.yz[0], 0.0});
  // X layout: pure pitch saturates every fin and gets sqrt(2) times the diagonal capacity (the
  // authority), to within the static trim the allocation also carries.
  EXPECT_NEAR(s.achieved().y(), std::sqrt(2.0) * s.yz[0], 0.05 * s.yz[0]);
  GridFins stowed(default_config(), 1);
  const Flow flow(stowed.n_padded(), {-200.0, 4.0, -3.0}, 0.6, 0.6);
  std::vector<double> yz(8), x(8), m(8, 1e5), a(8, -1.0), b(8, -1.0), c(8, -1.0);
  stowed.control_authority(flow.cg(), flow.v(), flow.rho.data(), flow.mach.data(), yz.data(), x.data());
  EXPECT_EQ(yz[0], 0.0);
  EXPECT_EQ(x[0], 0.0);
  stowed.allocate(flow.cg(), {m.data(), m.data(), m.data()}, flow.v(), flow.rho.data(), flow.mach.data(),
                  {a.data(), b.data(), c.data()});
  for (int k = 0; k < 4; ++k) EXPECT_EQ(stowed.deflection_command_rad(k)[0], 0.0);
  EXPECT_EQ(a[0], 0.0);
  EXPECT_EQ(b[0], 0.0);
}

TEST(GridFinAllocation, AWarmStartFromTheLastCommandsMeetsTheDemandAsAColdStartDoes) {
  // The allocation starts from the fins' last commands and stops a lane once no fin moves by more
  // than 0.05 deg: from the previous GNC step's solution (a new demand 10 % larger, the flow
  // turned 1 deg) the result must be the cold start's within that tolerance, and meet the demand.
  const Eigen::Vector3d first(0.05 * 1e5, 0.3 * 1e6, -0.2 * 1e6);
  Scenario warm;
  const Eigen::Vector3d scale(warm.x[0] / 1e5, warm.yz[0] / 1e6, warm.yz[0] / 1e6);
  warm.allocate(first.cwiseProduct(scale));
  const Eigen::Vector3d v_turned = Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d::UnitZ()) * warm.v_air;
  Scenario cold(v_turned);
  Scenario warm2(v_turned);
  // warm2: the fins of `warm` (its commands), the new flow.
  deploy_with(warm2.fins, {0, 0, 0, 0});
  for (int k = 0; k < warm2.fins.n_fins(); ++k)
    for (int i = 0; i < warm2.fins.n_padded(); ++i)
      warm2.fins.deflection_command_rad(k)[i] = warm.fins.deflection_command_rad(k)[i];
  const Eigen::Vector3d second = 1.1 * first.cwiseProduct(scale);
  cold.allocate(second);
  warm2.allocate(second);
  const std::vector<double> c = cold.commands(), w = warm2.commands();
  for (std::size_t k = 0; k < c.size(); ++k) EXPECT_NEAR(w[k], c[k], 0.05 * kDeg) << "fin " << k;
  EXPECT_NEAR((warm2.achieved() - second).norm(), 0.0, kAllocationRelTol * second.norm());
  EXPECT_NEAR((cold.achieved() - second).norm(), 0.0, kAllocationRelTol * second.norm());
  // The warm start is not the cold one (the check above compares two different paths).
  EXPECT_NE(warm.commands(), std::vector<double>(4, 0.0));
}

TEST(GridFinAllocation, LaneMaskSkipsLanesWithoutChangingTheOthers) {
  // The GNC passes the lanes that steer with their fins: masked lanes get zero commands, achieved
  // moments and authority; the others are the unmasked call's bits (lanes are independent), with
  // or without achieved-moment outputs. (Two scenarios: an allocation starts from the fins' last
  // commands, so a second call on the same fins starts elsewhere.)
  Scenario unmasked;
  Scenario s;
  const int np = s.fins.n_padded();
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(np), 0);
  for (int i = 0; i < np; i += 2) mask[static_cast<std::size_t>(i)] = 1;
  const Eigen::Vector3d wanted(0.1 * s.x[0], 0.3 * s.yz[0], -0.2 * s.yz[0]);
  unmasked.allocate(wanted);
  const std::vector<double> full = unmasked.commands(0);
  const Eigen::Vector3d full_achieved = unmasked.achieved(0);
  std::fill(s.mx.begin(), s.mx.end(), wanted.x());
  std::fill(s.my.begin(), s.my.end(), wanted.y());
  std::fill(s.mz.begin(), s.mz.end(), wanted.z());
  std::vector<double> yz(mask.size(), -1.0), x(mask.size(), -1.0);
  s.fins.control_authority(s.flow.cg(), s.flow.v(), s.flow.rho.data(), s.flow.mach.data(), yz.data(), x.data(),
                           {nullptr, nullptr, nullptr}, mask.data());
  std::fill(s.ax.begin(), s.ax.end(), -1.0);
  s.fins.allocate(s.flow.cg(), {s.mx.data(), s.my.data(), s.mz.data()}, s.flow.v(), s.flow.rho.data(),
                  s.flow.mach.data(), {s.ax.data(), s.ay.data(), s.az.data()}, {nullptr, nullptr, nullptr}, mask.data());
  for (int i = 0; i < np; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (mask[ui]) {
      EXPECT_EQ(s.commands(i), full) << i;
      EXPECT_EQ(s.achieved(i), full_achieved) << i;
      EXPECT_EQ(yz[ui], s.yz[0]) << i;
      EXPECT_EQ(x[ui], s.x[0]) << i;
    } else {
      EXPECT_EQ(s.commands(i), std::vector<double>(4, 0.0)) << i;
      EXPECT_EQ(s.achieved(i), Eigen::Vector3d::Zero()) << i;
      EXPECT_EQ(yz[ui], 0.0) << i;
      EXPECT_EQ(x[ui], 0.0) << i;
    }
  }
  // Without achieved-moment outputs (what the mission passes): the same commands.
  Scenario plain;
  plain.fins.allocate(plain.flow.cg(), {s.mx.data(), s.my.data(), s.mz.data()}, plain.flow.v(), plain.flow.rho.data(),
                      plain.flow.mach.data(), {nullptr, nullptr, nullptr});
  for (int i = 0; i < np; ++i) EXPECT_EQ(plain.commands(i), full) << i;
}

TEST(GridFinAllocation, EveryLaneOfAMixedMaskedBatchEqualsItsOwnBatchOfOneBitForBit) {
  // allocate() and control_authority() gather each pass's table lookups over the active lanes
  // into one batched call: a slot or offset slip would hand a lane another lane's coefficients.
  // 19 lanes (two SIMD blocks and a remainder), each with its own flow, CG, rates, deployed
  // fraction and deflections; some masked off, some stowed (no authority), one in a supersonic
  // crossflow, one where the incidence wraps through +-180 deg.
  constexpr int kLanes = 19;
  GridFins fins(default_config(), kLanes);
  const int np = fins.n_padded();
  Flow f(np, {-200.0, 0.0, 0.0}, 0.6, 0.6);
  std::vector<double> mx(static_cast<std::size_t>(np)), my(mx.size()), mz(mx.size());
  std::vector<std::uint8_t> mask(mx.size(), 0);
  std::vector<std::vector<double>> d0(kLanes);
  std::vector<double> fraction(kLanes);
  for (int i = 0; i < kLanes; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double s = static_cast<double>(i) / kLanes;
    f.vx[ui] = -(40.0 + 400.0 * s);
    f.vy[ui] = 30.0 * std::sin(3.0 * i);
    f.vz[ui] = 25.0 * std::cos(2.0 * i);
    f.rho[ui] = 0.2 + 1.0 * s;
    f.mach[ui] = 0.15 + 1.6 * s;
    f.cgx[ui] = 12.0 + 10.0 * s;
    f.cgy[ui] = 0.02 * std::sin(1.0 * i);
    f.wx[ui] = 0.05 * std::cos(1.5 * i);
    f.wy[ui] = 0.1 * std::sin(2.5 * i);
    f.wz[ui] = -0.08 * std::cos(0.7 * i);
    mx[ui] = 2e4 * std::sin(0.9 * i);
    my[ui] = 3e5 * std::cos(1.3 * i);
    mz[ui] = -2.5e5 * std::sin(1.7 * i);
    mask[ui] = (i % 5 == 3) ? 0 : 1;
    fraction[ui] = (i % 7 == 4) ? 0.0 : (i % 3 == 0 ? 1.0 : 0.6);
    d0[ui] = {0.1 * std::sin(1.0 * i), -0.15 * std::cos(2.0 * i), 0.2 * std::sin(0.5 * i), 0.05};
    fins.set_state(i, fraction[ui], d0[ui].data());
  }
  f.vx[11] = 30.0;  // flow from the nose side: incidences near +-180 deg
  const std::array<const double*, 3> m_des = {mx.data(), my.data(), mz.data()};
  std::vector<double> ax(mx.size(), -1.0), ay(ax), az(ax), yz(ax), x(ax);
  fins.control_authority(f.cg(), f.v(), f.rho.data(), f.mach.data(), yz.data(), x.data(), f.w(), mask.data());
  fins.allocate(f.cg(), m_des, f.v(), f.rho.data(), f.mach.data(), {ax.data(), ay.data(), az.data()}, f.w(), mask.data());
  int with_authority = 0;
  for (int i = 0; i < kLanes; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    GridFins one(default_config(), 1);
    one.set_state(0, fraction[ui], d0[ui].data());
    Flow g(one.n_padded(), {f.vx[ui], f.vy[ui], f.vz[ui]}, f.rho[ui], f.mach[ui], {f.cgx[ui], f.cgy[ui], f.cgz[ui]},
           {f.wx[ui], f.wy[ui], f.wz[ui]});
    std::vector<double> gx(g.vx.size(), mx[ui]), gy(g.vx.size(), my[ui]), gz(g.vx.size(), mz[ui]);
    std::vector<double> bx(g.vx.size()), by(bx), bz(bx), byz(bx), bxr(bx);
    std::vector<std::uint8_t> gmask(g.vx.size(), 0);
    gmask[0] = mask[ui];
    one.control_authority(g.cg(), g.v(), g.rho.data(), g.mach.data(), byz.data(), bxr.data(), g.w(), gmask.data());
    one.allocate(g.cg(), {gx.data(), gy.data(), gz.data()}, g.v(), g.rho.data(), g.mach.data(), {bx.data(), by.data(), bz.data()},
                 g.w(), gmask.data());
    EXPECT_EQ(yz[ui], byz[0]) << "lane " << i;
    EXPECT_EQ(x[ui], bxr[0]) << "lane " << i;
    EXPECT_EQ(ax[ui], bx[0]) << "lane " << i;
    EXPECT_EQ(ay[ui], by[0]) << "lane " << i;
    EXPECT_EQ(az[ui], bz[0]) << "lane " << i;
    for (int k = 0; k < fins.n_fins(); ++k) EXPECT_EQ(fins.deflection_command_rad(k)[i], one.deflection_command_rad(k)[0]) << i << " " << k;
    const bool off = mask[ui] == 0 || fraction[ui] == 0.0;
    if (off) {
      EXPECT_EQ(yz[ui], 0.0) << i;
      EXPECT_EQ(ax[ui], 0.0) << i;
    } else {
      EXPECT_GT(yz[ui], 0.0) << i;
      ++with_authority;
    }
  }
  EXPECT_GE(with_authority, 10);
}

TEST(GridFins, LanesAreIndependent) {
  GridFins fins(default_config(), 3);
  const std::vector<double> d0 = {1 * kDeg, 2 * kDeg, 3 * kDeg, 4 * kDeg}, d2 = {-5 * kDeg, 0, 5 * kDeg, 0};
  fins.set_state(0, 1.0, d0.data());
  fins.set_state(1, 0.0, d0.data());
  fins.set_state(2, 0.7, d2.data());
  Flow f(fins.n_padded(), {-200.0, 0.0, 0.0}, 0.6, 0.6);
  f.vy[2] = 15.0;
  f.mach[2] = 2.0;
  f.cgx[2] = 20.0;
  const Loads l = loads_of(fins, f);
  GridFins single(default_config(), 1);
  single.set_state(0, 0.7, d2.data());
  const Loads ls = loads_of(single, Flow(single.n_padded(), {-200.0, 15.0, 0.0}, 0.6, 2.0, {20.0, 0.0, 0.0}));
  EXPECT_EQ(l.force(2), ls.force(0));
  EXPECT_EQ(l.moment(2), ls.moment(0));
  EXPECT_EQ(l.force(1), Eigen::Vector3d::Zero());
  EXPECT_NE(l.force(0), Eigen::Vector3d::Zero());
  EXPECT_EQ(fins.clamped_queries(), 0);
}

TEST(GridFins, TimeConstantScaleDoublesTheTimeTo63PercentAndDefaultLanesKeepTheirBits) {
  // Step of 1 deg < rate * tau (40 deg/s * 0.05 s = 2 deg, 4 deg with the scale 2): linear lag,
  // d = 1 deg (1 - exp(-t / (scale tau))), 63 % at t = scale tau.
  GridFins fins(default_config(), 3);
  deploy_with(fins, {0, 0, 0, 0});
  fins.time_constant_scale()[1] = 2.0;
  fins.time_constant_scale()[2] = 1.0;  // explicitly the default
  const double tau = fins.config().time_constant_s, rate = fins.config().rate_max_radps, step = 1.0 * kDeg;
  for (int lane = 0; lane < 3; ++lane) fins.deflection_command_rad(0)[lane] = step;
  const double dt = 0.001;
  double previous[2] = {0.0, 0.0}, t63[2] = {-1.0, -1.0};
  double reference = 0.0;  // the unscaled scalar lag, stepped alongside
  const double level = step * (1.0 - std::exp(-1.0));
  for (int k = 1; k <= 400; ++k) {
    fins.advance(dt);
    reference = rate_limited_lag_step(reference, step, tau, rate, dt);
    const double t = k * dt;
    EXPECT_EQ(fins.deflection_rad(0)[0], reference) << t;  // bitwise
    EXPECT_EQ(fins.deflection_rad(0)[2], reference) << t;
    for (int lane = 0; lane < 2; ++lane) {
      const double scale = lane == 0 ? 1.0 : 2.0;
      const double d = fins.deflection_rad(0)[lane];
      EXPECT_NEAR(d, step * (1.0 - std::exp(-t / (scale * tau))), 1e-12) << lane << " " << t;
      if (t63[lane] < 0 && d >= level) t63[lane] = (k - 1 + (level - previous[lane]) / (d - previous[lane])) * dt;
      previous[lane] = d;
    }
  }
  // Linear interpolation between 1 ms samples: error below dt^2 / (8 tau) = 2.5e-6 s.
  EXPECT_NEAR(t63[0], tau, 1e-5);
  EXPECT_NEAR(t63[1], 2.0 * tau, 1e-5);
  EXPECT_NEAR(t63[1] / t63[0], 2.0, 4e-4);
}

// ---- [grid_fins] parsing.

const std::string kGoodToml =
    "[grid_fins]\n"
    "database = \"../aero/grid_fins.csv\"\n"
    "x_cp_m = 38.0\n"
    "r_cp_m = 2.75\n"
    "body_radius_m = 1.83\n"
    "deflection_max_deg = 20.0\n"
    "rate_max_dps = 40.0\n"
    "time_constant_s = 0.05\n"
    "deploy_time_s = 2.0\n";

GridFinConfig parse(const std::string& text, std::string* error) {
  const toml::table doc = parse_toml_text(text, "inline.toml");
  IssueList issues("inline.toml");
  TomlReader reader("inline.toml", issues);
  GridFinConfig c = parse_grid_fins(*doc["grid_fins"].as_table(), "grid_fins", kSource / "data/vehicles", reader);
  try {
    issues.throw_if_any();
  } catch (const InputError& e) {
    if (error) *error = e.what();
    else ADD_FAILURE() << e.what();
  }
  return c;
}

std::string edited(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(GridFinParse, ReadsTheTableWithUnitsConvertedAndTheShippedDatabase) {
  const GridFinConfig c = parse(kGoodToml + "count = 3\nfirst_azimuth_deg = 30\n", nullptr);
  EXPECT_EQ(c.count, 3);
  EXPECT_NEAR(c.azimuth_rad(1), 150 * kDeg, 1e-15);
  EXPECT_EQ(c.x_cp_m, 38.0);
  EXPECT_EQ(c.r_cp_m, 2.75);
  EXPECT_NEAR(c.deflection_max_rad, 20 * kDeg, 1e-15);
  EXPECT_NEAR(c.rate_max_radps, 40 * kDeg, 1e-15);
  EXPECT_EQ(c.time_constant_s, 0.05);
  EXPECT_EQ(c.deploy_time_s, 2.0);
  ASSERT_NE(c.table, nullptr);
  EXPECT_EQ(grid_fin_table_problem(*c.table), "");
  EXPECT_EQ(c.area_m2, 1.8);  // the table's ref_area_m2 when area_m2 is not given
  EXPECT_EQ(parse(kGoodToml + "area_m2 = 2.0\n", nullptr).area_m2, 2.0);
  GridFins fins(c, 1);  // a parsed config is usable as is
  EXPECT_EQ(fins.n_fins(), 3);
}

TEST(GridFinParse, EveryProblemIsReportedWithFileLineColumnAndKey) {
  std::string text = edited(kGoodToml, "r_cp_m = 2.75", "r_cp_m = -1.0");
  text = edited(text, "x_cp_m = 38.0\n", "");
  text = edited(text, "rate_max_dps", "rate_max_dpss");
  text = edited(text, "deflection_max_deg = 20.0", "deflection_max_deg = 60.0");
  text += "count = 2.5\n";
  std::string m;
  parse(text, &m);
  EXPECT_THAT(m, HasSubstr("inline.toml: 6 problems"));
  EXPECT_THAT(m, HasSubstr("inline.toml:3:10: grid_fins.r_cp_m = -1: must be > 0 m"));
  EXPECT_THAT(m, HasSubstr("grid_fins.x_cp_m: missing required key (expected a number: body x of the fins' centre of pressure in m)"));
  EXPECT_THAT(m, HasSubstr("inline.toml:6:1: grid_fins.rate_max_dpss: unknown key (did you mean 'rate_max_dps'?)"));
  EXPECT_THAT(m, HasSubstr("grid_fins.rate_max_dps: missing required key"));
  EXPECT_THAT(m, HasSubstr("inline.toml:5:22: grid_fins.deflection_max_deg = 60: must be in (0, 45] deg"));
  EXPECT_THAT(m, HasSubstr("inline.toml:9:9: grid_fins.count = 2.5: must be a whole number in [1, 8]"));
  // body_radius_m is checked against the r_cp_m that was read (-1 was rejected, the default stays).
  EXPECT_THAT(m, Not(HasSubstr("grid_fins.body_radius_m =")));
}

TEST(GridFinParse, DatabaseProblemsNameThePathAndWhatIsWrong) {
  std::string m;
  parse(edited(kGoodToml, "grid_fins.csv", "missing.csv"), &m);
  EXPECT_THAT(m, HasSubstr("inline.toml:2:12: grid_fins.database = \"../aero/missing.csv\": cannot use '"));
  EXPECT_THAT(m, HasSubstr("missing.csv"));
  parse(edited(kGoodToml, "grid_fins.csv", "booster_full.csv"), &m);
  EXPECT_THAT(m, HasSubstr("holds the coefficients CA, CS, CN, Cl, Cm, Cn, Clp, Cmq, Cnr: a grid-fin table holds exactly CA and CN"));
  parse(edited(kGoodToml, "body_radius_m = 1.83", "body_radius_m = 3.0"), &m);
  EXPECT_THAT(m, HasSubstr("inline.toml:5:17: grid_fins.body_radius_m = 3: must be >= 0 m and < r_cp_m = 2.75 m"));
}

}  // namespace
}  // namespace touchdown::core
