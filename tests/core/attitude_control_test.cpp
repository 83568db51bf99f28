// Attitude control: closed-loop responses on the 6-DOF rigid body (vacuum, no gravity torque), with
// the controller's moment applied as the external moment, checked against second-order-system
// expectations; saturation without windup; gain scheduling that stabilises an aerodynamically
// unstable vehicle (and its absence that does not).
#include "core/attitude_control.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/frames.h"
#include "core/rigid_body.h"
#include "core/rk4.h"

namespace touchdown::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct LoopResult {
  double final_error_rad = 0;
  double max_error_after_first_peak_rad = 0;
  double peak_overshoot_rad = 0;
  double settle_time_s = -1;  ///< first time after which the error stays below 0.5 deg
  double final_roll_rate_radps = 0;
};

/// Closes the loop on one lane: inertia Ixx, Iyy = Izz, a fixed inertial target direction for the
/// body x axis, optional unstable "aerodynamic" moment K * e (toward larger error) and a roll error.
LoopResult run_loop(const AttitudeControlGains& gains, double initial_error_rad, double max_moment_nm,
                    double aero_stiffness_true, double aero_stiffness_told, double t_end_s, double roll_rate0 = 0.0) {
  RigidBodyModel model;
  model.earth.shape = EarthShape::sphere;
  model.earth.rotating = false;
  model.gravity = GravityField::wgs84(GravityModel::point_mass);
  model.gravity.gm_m3ps2 = 0.0;
  model.atmosphere = false;
  model.mass.mass_kg = 30000.0;
  model.mass.inertia_kgm2 = Eigen::Vector3d(5e4, 4e6, 4e6).asDiagonal();
  RigidBodyDynamics dyn(model, kLaneAlign);
  BatchState x(1, kNumRigidStates);
  x.at(kPx, 0) = 7e6;
  const Quat q0(Eigen::AngleAxisd(initial_error_rad, Vec3(0, 1, 0).normalized()));
  x.at(kQw, 0) = q0.w();
  x.at(kQx, 0) = q0.x();
  x.at(kQy, 0) = q0.y();
  x.at(kQz, 0) = q0.z();
  x.at(kWx, 0) = roll_rate0;
  x.at(kMass, 0) = model.mass.mass_kg;
  x.fill_padding_from(0);
  Rk4Batch rk4(1, kNumRigidStates);
  const Vec3 target_E(1, 0, 0);
  double iy = 0, iz = 0, mx = 0, my = 0, mz = 0, err = 0, wn = 0;
  const double dt = 0.02;  // 50 Hz control, 100 Hz dynamics
  LoopResult r;
  bool passed_zero = false;
  for (int k = 0; k * dt < t_end_s; ++k) {
    const Quat q(x.at(kQw, 0), x.at(kQx, 0), x.at(kQy, 0), x.at(kQz, 0));
    const Vec3 d_B = q.conjugate() * target_E;
    const double ixx = 5e4, iyy = 4e6, izz = 4e6, zero = 0.0;
    const double wx = x.at(kWx, 0), wy = x.at(kWy, 0), wz = x.at(kWz, 0);
    const double roll_moment_max = 1e5;
    AttitudeControlInputs in{&d_B.x(), &d_B.y(), &d_B.z(), &zero, &wx, &wy, &wz, &ixx, &iyy, &izz,
                             &aero_stiffness_told, &max_moment_nm, &roll_moment_max};
    AttitudeControlState st{&iy, &iz};
    AttitudeControlOutputs out{&mx, &my, &mz, &err, &wn};
    attitude_control_step(gains, 1, dt, in, st, out);
    // Unstable aerodynamic moment about the error axis, pushing the error up: K * e.
    const double s = std::sqrt(d_B.y() * d_B.y() + d_B.z() * d_B.z());
    const double angle = std::atan2(s, d_B.x());
    const double ey = s > 0 ? -d_B.z() / s * angle : 0.0, ez = s > 0 ? d_B.y() / s * angle : 0.0;
    dyn.external_moment_B_nm(0)[0] = mx;
    dyn.external_moment_B_nm(1)[0] = my - aero_stiffness_true * ey;
    dyn.external_moment_B_nm(2)[0] = mz - aero_stiffness_true * ez;
    for (int sub = 0; sub < 2; ++sub)
      rk4.step([&](double t, const StateView& a, const StateView& b) { dyn.derivative(t, a, b); }, 0.0, dt / 2, x.view(),
               nullptr);
    const double t = (k + 1) * dt;
    if (!passed_zero && angle < 0.2 * kDeg) passed_zero = true;
    if (passed_zero) r.max_error_after_first_peak_rad = std::max(r.max_error_after_first_peak_rad, angle);
    if (angle > 0.5 * kDeg) r.settle_time_s = -1;
    else if (r.settle_time_s < 0) r.settle_time_s = t;
    r.final_error_rad = angle;
    if (!std::isfinite(angle) || angle > 3.0) break;
  }
  r.peak_overshoot_rad = r.max_error_after_first_peak_rad;
  r.final_roll_rate_radps = x.at(kWx, 0);
  return r;
}

TEST(AttitudeControl, StepResponseSettlesLikeTheDesignedSecondOrderSystem) {
  AttitudeControlGains g;
  g.ki_fraction = 0.0;
  g.wn_floor_radps = 1.0;
  // Ample authority: wn = floor = 1 rad/s, zeta = 0.7. Second order: overshoot exp(-pi zeta /
  // sqrt(1 - zeta^2)) = 4.6 %, 2 % settling ~ 4 / (zeta wn) = 5.7 s.
  const LoopResult r = run_loop(g, 10 * kDeg, 1e8, 0.0, 0.0, 15.0);
  EXPECT_LT(r.final_error_rad, 0.01 * kDeg);
  EXPECT_LT(r.peak_overshoot_rad, 0.07 * 10 * kDeg);  // 4.6 % nominal (+ the 0.04 s sampling delay)
  EXPECT_GT(r.settle_time_s, 2.0);
  EXPECT_LT(r.settle_time_s, 7.0);
}

TEST(AttitudeControl, SaturatedLoopDoesNotWindUp) {
  AttitudeControlGains g;
  g.ki_fraction = 0.3;
  // Authority for 0.5 deg/s^2: a 30 deg error saturates for a long time; conditional integration must
  // keep the overshoot small.
  const double m_max = 4e6 * 0.5 * kDeg;
  const LoopResult r = run_loop(g, 30 * kDeg, m_max, 0.0, 0.0, 60.0);
  EXPECT_LT(r.final_error_rad, 0.1 * kDeg);
  EXPECT_LT(r.peak_overshoot_rad, 3.0 * kDeg);
}

// The landing burn's situation: one engine near minimum throttle gives alpha = M_max / I of about
// 0.17 rad/s^2, and the loop's wn is capped by that authority at the 4 deg reference error (1.5
// rad/s with the drone-ship mission's gains). Slews far beyond the reference error saturate the
// gimbal for most of their length.
TEST(AttitudeControl, BrakingCurveCutsTheOvershootOfALongSaturatedSlew) {
  AttitudeControlGains g;
  g.wn_floor_radps = 3.5;
  g.error_ref_rad = 4.0 * kDeg;
  g.ki_fraction = 0.1;
  const double m_max = 4e6 * 0.17;
  auto slew = [&](double fraction, double step_deg) {
    g.braking_fraction = fraction;
    return run_loop(g, step_deg * kDeg, m_max, 0.0, 0.0, 20.0);
  };
  // 45 deg: the linear PD arrives at 0.3 rad/s and overshoots by 8 deg; on the braking curve with
  // half the authority kept for the stop, by 2.7 deg. It settles later (11 s against 7 s: the
  // approach brakes at half the authority).
  const LoopResult pd = slew(0.0, 45.0), braked = slew(0.5, 45.0);
  EXPECT_GT(pd.peak_overshoot_rad, 6.0 * kDeg);
  EXPECT_LT(braked.peak_overshoot_rad, 0.4 * pd.peak_overshoot_rad);
  EXPECT_GT(braked.settle_time_s, 0.0);
  EXPECT_LT(braked.settle_time_s, 12.0);
  EXPECT_LT(braked.final_error_rad, 0.2 * kDeg);  // at 20 s, still converging (no limit cycle)
  // 5 deg is below the curve's corner (8 f zeta^2 e_ref = 7.8 deg for an authority-capped wn): the
  // linear response, bit for bit.
  const LoopResult pd5 = slew(0.0, 5.0), braked5 = slew(0.5, 5.0);
  EXPECT_EQ(braked5.peak_overshoot_rad, pd5.peak_overshoot_rad);
  EXPECT_EQ(braked5.settle_time_s, pd5.settle_time_s);
}

TEST(AttitudeControl, BrakingCurveLeavesTheLinearRegionUnchanged) {
  // Ample authority: the PD's rate demand stays under the braking curve, the response is the
  // linear one bit for bit.
  AttitudeControlGains g;
  g.ki_fraction = 0.0;
  g.wn_floor_radps = 1.0;
  const LoopResult linear = run_loop(g, 10 * kDeg, 1e8, 0.0, 0.0, 15.0);
  g.braking_fraction = 0.5;
  const LoopResult braked = run_loop(g, 10 * kDeg, 1e8, 0.0, 0.0, 15.0);
  EXPECT_EQ(braked.final_error_rad, linear.final_error_rad);
  EXPECT_EQ(braked.peak_overshoot_rad, linear.peak_overshoot_rad);
  EXPECT_EQ(braked.settle_time_s, linear.settle_time_s);
}

TEST(AttitudeControl, SchedulingOnAeroStiffnessStabilisesAnUnstableVehicle) {
  AttitudeControlGains g;
  g.wn_floor_radps = 0.3;
  g.ki_fraction = 0.0;
  const double k_aero = 4e6 * 1.0;  // divergence rate sqrt(K / I) = 1 rad/s, well above the floor
  // Told the stiffness: wn = 2 rad/s, stable.
  const LoopResult told = run_loop(g, 5 * kDeg, 1e9, k_aero, k_aero, 20.0);
  EXPECT_LT(told.final_error_rad, 0.01 * kDeg);
  // Not told: wn stays at the 0.3 rad/s floor (net stiffness negative) and the error diverges.
  const LoopResult blind = run_loop(g, 5 * kDeg, 1e9, k_aero, 0.0, 20.0);
  EXPECT_GT(blind.final_error_rad, 30 * kDeg);
}

TEST(AttitudeControl, RollRateIsDamped) {
  AttitudeControlGains g;
  const LoopResult r = run_loop(g, 0.0, 1e8, 0.0, 0.0, 10.0, 0.2);
  // Roll PD at wn 1 rad/s, zeta 0.8 from 0.2 rad/s: decays well within 10 s.
  EXPECT_LT(std::abs(r.final_roll_rate_radps), 1e-3);
}

TEST(AttitudeControl, APerLaneFloorIsEachLaneFlownWithItsOwnGains) {
  // The mission's lanes before MECO take the ascent's bandwidth floor, those after the descent's,
  // in one call: each lane's outputs and state are those of a call with that floor in the gains.
  AttitudeControlGains g;
  g.wn_floor_radps = 0.5;
  const std::size_t n = 4;
  std::vector<double> dx{1, 1, 1, 1}, dy{0, 0.05, 0, 0.02}, dz{0.05, 0, 0.03, 0}, roll{0, 0, 0, 0}, w0{0, 0.01, 0, 0};
  std::vector<double> ixx(n, 1e4), iyy(n, 1e6), izz(n, 1e6), aero(n, 0.0), mmax(n, 1e7), mxmax(n, 1e4);
  std::vector<double> floor{0.5, 3.5, 3.5, 0.5};
  std::vector<double> iy(n, 0.01), iz(n, -0.01), mx(n), my(n), mz(n), err(n), wn(n);
  AttitudeControlInputs in{dx.data(), dy.data(), dz.data(), roll.data(), w0.data(), w0.data(), w0.data(),
                           ixx.data(), iyy.data(), izz.data(), aero.data(), mmax.data(), mxmax.data(), floor.data()};
  attitude_control_step(g, n, 0.02, in, AttitudeControlState{iy.data(), iz.data()},
                        AttitudeControlOutputs{mx.data(), my.data(), mz.data(), err.data(), wn.data()});
  for (std::size_t i = 0; i < n; ++i) {
    AttitudeControlGains gi = g;
    gi.wn_floor_radps = floor[i];
    double iy1 = 0.01, iz1 = -0.01, mx1 = 0, my1 = 0, mz1 = 0, err1 = 0, wn1 = 0;
    const AttitudeControlInputs in1{&dx[i], &dy[i], &dz[i], &roll[i], &w0[i], &w0[i], &w0[i],
                                    &ixx[i], &iyy[i], &izz[i], &aero[i], &mmax[i], &mxmax[i]};
    attitude_control_step(gi, 1, 0.02, in1, AttitudeControlState{&iy1, &iz1},
                          AttitudeControlOutputs{&mx1, &my1, &mz1, &err1, &wn1});
    EXPECT_EQ(wn[i], wn1) << i;
    EXPECT_EQ(my[i], my1) << i;
    EXPECT_EQ(mz[i], mz1) << i;
    EXPECT_EQ(iy[i], iy1) << i;
    EXPECT_EQ(iz[i], iz1) << i;
  }
  EXPECT_EQ(wn[0], 0.5);  // the floor itself where neither the airflow nor the authority bind
  EXPECT_EQ(wn[1], 3.5);
}

TEST(AttitudeControl, ALaneGetsTheSameBitsInTheVectorBodyAndTheRemainderAsAlone) {
  // The lanes' loop vectorises (session 23): 19 lanes run 8-wide bodies and a remainder, and each
  // lane's outputs and state must be those of the lane flown alone, bit for bit (a flight must not
  // depend on its position in the batch). Directions, rates and authorities vary per lane, with
  // saturated, unsaturated, zero-direction and zero-authority lanes among them.
  AttitudeControlGains g;
  const std::size_t n = 19;
  std::vector<double> dx(n), dy(n), dz(n), roll(n), wx(n), wy(n), wz(n), ixx(n), iyy(n), izz(n), aero(n), mmax(n),
      mxmax(n), floor(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.37 * static_cast<double>(i);
    dx[i] = std::cos(a);
    dy[i] = 0.3 * std::sin(1.7 * a);
    dz[i] = 0.2 * std::cos(2.3 * a);
    roll[i] = 0.01 * std::sin(a);
    wx[i] = 0.02 * std::cos(3.1 * a);
    wy[i] = 0.03 * std::sin(0.9 * a);
    wz[i] = -0.01 * std::cos(1.3 * a);
    ixx[i] = 1e4 * (1.0 + 0.1 * i);
    iyy[i] = 1e6 * (1.0 + 0.05 * i);
    izz[i] = 1e6 * (1.2 - 0.02 * i);
    aero[i] = i % 3 == 0 ? 0.0 : 2e5 * static_cast<double>(i);
    mmax[i] = i % 5 == 0 ? 2e4 : 5e6;  // every fifth lane saturates
    mxmax[i] = 1e4;
    floor[i] = i % 2 ? 0.5 : 3.5;
  }
  dx[7] = dy[7] = dz[7] = 0.0;  // no direction: the x_B default
  mmax[11] = 0.0;               // no authority
  std::vector<double> iy(n, 0.01), iz(n, -0.01), mx(n), my(n), mz(n), err(n), wn(n);
  const AttitudeControlInputs in{dx.data(),  dy.data(),  dz.data(),  roll.data(), wx.data(),   wy.data(),    wz.data(),
                                 ixx.data(), iyy.data(), izz.data(), aero.data(), mmax.data(), mxmax.data(), floor.data()};
  attitude_control_step(g, n, 0.02, in, AttitudeControlState{iy.data(), iz.data()},
                        AttitudeControlOutputs{mx.data(), my.data(), mz.data(), err.data(), wn.data()});
  for (std::size_t i = 0; i < n; ++i) {
    double iy1 = 0.01, iz1 = -0.01, mx1 = 0, my1 = 0, mz1 = 0, err1 = 0, wn1 = 0;
    const AttitudeControlInputs in1{&dx[i],  &dy[i],  &dz[i],  &roll[i], &wx[i],   &wy[i],    &wz[i],
                                    &ixx[i], &iyy[i], &izz[i], &aero[i], &mmax[i], &mxmax[i], &floor[i]};
    attitude_control_step(g, 1, 0.02, in1, AttitudeControlState{&iy1, &iz1},
                          AttitudeControlOutputs{&mx1, &my1, &mz1, &err1, &wn1});
    EXPECT_EQ(std::bit_cast<std::uint64_t>(mx[i]), std::bit_cast<std::uint64_t>(mx1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(my[i]), std::bit_cast<std::uint64_t>(my1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(mz[i]), std::bit_cast<std::uint64_t>(mz1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(err[i]), std::bit_cast<std::uint64_t>(err1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(wn[i]), std::bit_cast<std::uint64_t>(wn1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(iy[i]), std::bit_cast<std::uint64_t>(iy1)) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(iz[i]), std::bit_cast<std::uint64_t>(iz1)) << i;
  }
  EXPECT_EQ(err[7], 0.0);  // the zero direction is the x_B axis itself
  EXPECT_EQ(my[11], 0.0);  // no authority, no moment
  EXPECT_EQ(mz[11], 0.0);
}

TEST(AttitudeControl, LanesAreIndependentAndSchedulingIsCappedByAuthority) {
  AttitudeControlGains g;
  const std::size_t n = 3;
  std::vector<double> dx{1, 1, 1}, dy{0, 0.1, 0}, dz{0.1, 0, 0}, roll{0, 0, 0}, w0{0, 0, 0};
  std::vector<double> ixx{1e4, 1e4, 1e4}, iyy{1e6, 1e6, 1e6}, izz{1e6, 1e6, 1e6};
  std::vector<double> aero{0, 0, 1e8}, mmax{1e6, 1e6, 1e6}, mxmax{1e4, 1e4, 1e4};
  std::vector<double> iy(n, 0), iz(n, 0), mx(n), my(n), mz(n), err(n), wn(n);
  AttitudeControlInputs in{dx.data(), dy.data(), dz.data(), roll.data(), w0.data(), w0.data(), w0.data(),
                           ixx.data(), iyy.data(), izz.data(), aero.data(), mmax.data(), mxmax.data()};
  AttitudeControlOutputs out{mx.data(), my.data(), mz.data(), err.data(), wn.data()};
  attitude_control_step(g, n, 0.02, in, AttitudeControlState{iy.data(), iz.data()}, out);
  // Lane 0: error about -y (x toward +z needs a negative pitch moment); lane 1: about +z.
  EXPECT_LT(my[0], 0.0);
  EXPECT_NEAR(mz[0], 0.0, 1e-9);
  EXPECT_GT(mz[1], 0.0);
  EXPECT_NEAR(my[1], 0.0, 1e-9);
  EXPECT_NEAR(my[0], -mz[1], 1e-6);  // same magnitude, independent lanes
  // Lane 2: huge aero stiffness asks for wn = 2 * 10 rad/s, capped by authority sqrt(1e6 / (1e6 0.1)).
  EXPECT_NEAR(wn[2], std::sqrt(10.0), 1e-12);
  EXPECT_LE(std::hypot(my[2], mz[2]), 1e6 * (1 + 1e-12));
}

// ---- RCS phase plane (on-off control of one axis) ----------------------------------------------

/// One rigid axis under rcs_phase_plane_sign, decided every step of h_s and fired for the whole
/// step (as the mission's RCS does): theta is the rotation still to go (theta' = w_target - w).
struct AxisRun {
  double theta_rad;
  double w_radps;
  int pulses = 0;             ///< firings that start after a step without one or the other way
  double firing_s = 0;        ///< total firing time
  double max_abs_theta_after_rad = 0;  ///< largest |theta| once it first fell within `near_rad`
};

AxisRun run_axis(const RcsPhasePlane& p, double theta0_rad, double w0_radps, double alpha_radps2, double h_s,
                 double duration_s, double w_target_radps = 0.0, double pulse_s = -1.0, double near_rad = 0.0,
                 bool roll_only = false, double rate_error_radps = 0.0) {
  AxisRun r{theta0_rad, w0_radps};
  if (pulse_s < 0) pulse_s = h_s;
  int last = 0;
  bool near = false;
  for (double t = 0; t < duration_s; t += h_s) {
    // The rate as estimated: off by rate_error_radps, always away from zero (the worst case).
    const double w_est = r.w_radps + std::copysign(rate_error_radps, r.w_radps);
    const int s = rcs_phase_plane_sign(p, roll_only ? 0.0 : r.theta_rad, w_est, alpha_radps2, pulse_s);
    if (s != 0 && s != last) ++r.pulses;
    if (s != 0) r.firing_s += h_s;
    last = s;
    const double a = s * alpha_radps2;
    r.theta_rad += (w_target_radps - r.w_radps) * h_s - 0.5 * a * h_s * h_s;
    r.w_radps += a * h_s;
    near = near || std::fabs(r.theta_rad) < near_rad;
    if (near) r.max_abs_theta_after_rad = std::max(r.max_abs_theta_after_rad, std::fabs(r.theta_rad));
  }
  return r;
}

TEST(RcsPhasePlane, TheBrakingCurveEndsA180DegreeSlewWithoutOvershoot) {
  // The flip of the reference booster: 180 deg on an axis with 1 deg/s^2 of RCS authority (two
  // thrusters, 60 t), the 8 deg/s slew limit, decided at 10 Hz. Along the braking curve (70 % of
  // the authority) the error comes down to the deadband and stays there; along the linear line
  // alone (rate = error / 3 s asks for 2.7 deg/s^2 of braking) the body overshoots by degrees.
  // (In the mission's two-axis flip the overshoot was 10 deg, and the braking curve also saved
  // 30 kg of its 230 kg of nitrogen; on one axis the firing time is about the same.)
  RcsPhasePlane p;
  const double alpha = 1.0 * kDeg;
  const AxisRun braked = run_axis(p, 180 * kDeg, 0.0, alpha, 0.1, 60.0, 0.0, -1.0, 3.0 * kDeg);
  p.braking_fraction = 0.0;
  const AxisRun linear = run_axis(p, 180 * kDeg, 0.0, alpha, 0.1, 60.0, 0.0, -1.0, 3.0 * kDeg);
  EXPECT_LT(braked.max_abs_theta_after_rad, 3.0 * kDeg);
  EXPECT_LT(std::fabs(braked.theta_rad), 3.0 * kDeg);
  EXPECT_GT(linear.max_abs_theta_after_rad, 5.0 * kDeg);
  // The ideal: 8 s up to 8 deg/s and 8 s down; the braking curve adds little to it.
  EXPECT_LT(braked.firing_s, 20.0);
}

/// A pitch/yaw turn under the per-axis phase planes, the axes independent (rotation-vector
/// components, each with angular acceleration alpha when firing), decided every h_s: with
/// `vector_limit` each axis's plane is rcs_phase_plane_for_axis of the present errors, else `p`.
struct TurnRun {
  double theta_y_rad, theta_z_rad, firing_s = 0, max_rate_radps = 0;
};
TurnRun run_turn(const RcsPhasePlane& p, double theta_y0_rad, double theta_z0_rad, double alpha_radps2, double h_s,
                 double duration_s, bool vector_limit) {
  TurnRun r{theta_y0_rad, theta_z0_rad};
  double w[2] = {0.0, 0.0};
  for (double t = 0; t < duration_s; t += h_s) {
    double* theta[2] = {&r.theta_y_rad, &r.theta_z_rad};
    int s[2];
    for (int a = 0; a < 2; ++a) {
      const RcsPhasePlane pa = vector_limit ? rcs_phase_plane_for_axis(p, *theta[a], r.theta_y_rad, r.theta_z_rad) : p;
      s[a] = rcs_phase_plane_sign(pa, *theta[a], w[a], alpha_radps2, h_s);
    }
    for (int a = 0; a < 2; ++a) {
      if (s[a] != 0) r.firing_s += h_s;
      const double acc = s[a] * alpha_radps2;
      *theta[a] -= w[a] * h_s + 0.5 * acc * h_s * h_s;
      w[a] += acc * h_s;
    }
    r.max_rate_radps = std::max(r.max_rate_radps, std::hypot(w[0], w[1]));
  }
  return r;
}

TEST(RcsPhasePlane, ATurnAboutADiagonalBodyAxisIsMadeAtTheSlewRate) {
  // The flip (170 deg, 1 deg/s^2 per axis, 8 deg/s, 10 Hz) about pitch alone and about the
  // diagonal of pitch and yaw (a booster the ascent left rolled by 45 deg). With the limit on the
  // rate vector the diagonal turn stays at the slew rate and fires both axes for about sqrt(2)
  // times the single-axis time; limited per axis (the mission until session 17) it turned at
  // sqrt(2) times the slew rate and fired for twice the time (the nitrogen of dispersed RTLS runs).
  // When written: 15.6 s of firing at 7.8 deg/s about pitch; 21.6 s at 7.6 deg/s about the
  // diagonal; 31.2 s at 11.0 deg/s about the diagonal with per-axis limits.
  const RcsPhasePlane p;
  const double alpha = 1.0 * kDeg, turn = 170.0 * kDeg, d = turn / std::sqrt(2.0);
  const TurnRun single = run_turn(p, turn, 0.0, alpha, 0.1, 80.0, true);
  const TurnRun diagonal = run_turn(p, d, d, alpha, 0.1, 80.0, true);
  const TurnRun per_axis = run_turn(p, d, d, alpha, 0.1, 80.0, false);
  for (const TurnRun* r : {&single, &diagonal, &per_axis})  // each axis ends in its deadband (2 deg)
    EXPECT_LT(std::max(std::fabs(r->theta_y_rad), std::fabs(r->theta_z_rad)), 3.0 * kDeg);
  EXPECT_LT(single.max_rate_radps, 1.01 * p.slew_rate_max_radps);
  EXPECT_LT(diagonal.max_rate_radps, 1.05 * p.slew_rate_max_radps);
  EXPECT_LT(diagonal.firing_s, 1.6 * single.firing_s);
  EXPECT_GT(per_axis.max_rate_radps, 1.35 * p.slew_rate_max_radps);
  EXPECT_GT(per_axis.firing_s, 1.8 * single.firing_s);
}

TEST(RcsPhasePlane, APulseLargerThanTwiceTheRateDeadbandDoesNotChatterAcrossIt) {
  // Roll of the reference booster in the coast: four thrusters on 1.83 m give 8.4 deg/s^2; a
  // 0.1 s pulse changes the rate by 0.84 deg/s, more than twice the 0.29 deg/s rate deadband.
  // Firing whenever the rate leaves the deadband (the threshold without the pulse rule, pulse_s =
  // 0 here) crosses it with every pulse, for ever; with the rule one pulse stops it.
  const RcsPhasePlane p;
  const double alpha = 8.4 * kDeg;
  const AxisRun rule = run_axis(p, 0.0, 0.5 * kDeg, alpha, 0.1, 100.0, 0.0, 0.1, 0.0, true);
  const AxisRun no_rule = run_axis(p, 0.0, 0.5 * kDeg, alpha, 0.1, 100.0, 0.0, 0.0, 0.0, true);
  EXPECT_LE(rule.pulses, 1);
  EXPECT_LE(std::fabs(rule.w_radps), 0.6 * alpha * 0.1 + 1e-12);
  EXPECT_GT(no_rule.pulses, 100);
}

TEST(RcsPhasePlane, AnEstimatedRateOffByATenthOfAPulseDoesNotFireBackAndForth) {
  // The same roll axis, its rate estimate 0.1 pulse too far from zero. With the threshold at half
  // a pulse (emulated: pulse_s 5/6 of the step) a pulse from just above it lands just above the
  // opposite one as estimated, and it fires back for ever; at 0.6 of a pulse it stops.
  const RcsPhasePlane p;
  const double alpha = 8.4 * kDeg, pulse = alpha * 0.1;
  const AxisRun rule = run_axis(p, 0.0, 0.52 * pulse, alpha, 0.1, 100.0, 0.0, 0.1, 0.0, true, 0.1 * pulse);
  const AxisRun half = run_axis(p, 0.0, 0.52 * pulse, alpha, 0.1, 100.0, 0.0, 0.1 * 5.0 / 6.0, 0.0, true, 0.1 * pulse);
  EXPECT_LE(rule.pulses, 1);
  EXPECT_GT(half.pulses, 100);
}

TEST(RcsPhasePlane, HoldingAMovingTargetFiresRarely) {
  // The coast: the retrograde direction turns at about 0.25 deg/s under gravity; the body holds it
  // within the 2 deg deadband at 1 deg/s^2 and 10 Hz. The commanded rate grows from zero at the
  // deadband's edge, so the body settles onto the target's rate with a few pulses. (Session 12's
  // law jumped to deadband / 3 s = 0.67 deg/s there: see the reference below, about a pulse a
  // second.)
  const RcsPhasePlane p;
  const double alpha = 1.0 * kDeg, w_target = 0.25 * kDeg;
  const AxisRun hold = run_axis(p, 0.0, 0.0, alpha, 0.1, 200.0, w_target);
  EXPECT_LT(hold.pulses, 15);
  EXPECT_LT(std::fabs(hold.theta_rad), p.deadband_rad + 1.0 * kDeg);
  // Reference: the jump at the edge.
  double theta = 0, w = 0;
  int pulses = 0, last = 0;
  for (double t = 0; t < 200.0; t += 0.1) {
    const double w_cmd = std::fabs(theta) > p.deadband_rad ? std::clamp(theta / p.gain_s, -0.14, 0.14) : 0.0;
    const double err = w_cmd - w;
    const int s = err > p.rate_deadband_radps ? 1 : err < -p.rate_deadband_radps ? -1 : 0;
    if (s != 0 && s != last) ++pulses;
    last = s;
    theta += (w_target - w) * 0.1 - 0.5 * s * alpha * 0.01;
    w += s * alpha * 0.1;
  }
  EXPECT_GT(pulses, 3 * hold.pulses);
}

/// The same axis under rcs_phase_plane_pulse, decided every h_s: each decision fires from the
/// step's start for its on-time (at most the step here: h_s >= min_on_s), then coasts.
AxisRun run_axis_pwm(const RcsPhasePlane& p, double theta0_rad, double w0_radps, double alpha_radps2, double h_s,
                     double min_on_s, double duration_s, double w_target_radps = 0.0) {
  AxisRun r{theta0_rad, w0_radps};
  for (double t = 0; t < duration_s; t += h_s) {
    const RcsPulse pulse = rcs_phase_plane_pulse(p, r.theta_rad, r.w_radps, alpha_radps2, min_on_s, h_s);
    const double on = std::min(pulse.on_time_s, h_s);
    if (pulse.sign != 0) ++r.pulses;
    r.firing_s += on;
    const double a = pulse.sign * alpha_radps2;
    r.theta_rad += (w_target_radps - r.w_radps) * on - 0.5 * a * on * on;
    r.w_radps += a * on;
    r.theta_rad += (w_target_radps - r.w_radps) * (h_s - on);
  }
  return r;
}

TEST(RcsPhasePlane, APulseWidthModulatedPulseLeavesThreeQuartersOfTheRateDeadbandOfTheError) {
  // Inside the attitude deadband the commanded rate is zero: a rate of 1 deg/s at 1 deg/s^2 gets
  // (1 - 0.75 x 0.29) deg/s / 1 deg/s^2 = 0.79 s of firing against it, at most the period.
  const RcsPhasePlane p;
  const double alpha = 1.0 * kDeg, w = 1.0 * kDeg, left = 0.75 * p.rate_deadband_radps;
  const RcsPulse one_hz = rcs_phase_plane_pulse(p, 0.0, w, alpha, 0.04, 1.0);
  EXPECT_EQ(one_hz.sign, -1);
  EXPECT_NEAR(one_hz.on_time_s, (w - left) / alpha, 1e-12);
  EXPECT_DOUBLE_EQ(rcs_phase_plane_pulse(p, 0.0, w, alpha, 0.04, 0.5).on_time_s, 0.5);
  // The roll axis (8.4 deg/s^2) just outside the rate deadband: the minimum on-time.
  const RcsPulse roll = rcs_phase_plane_pulse(p, 0.0, -0.3 * kDeg, 8.4 * kDeg, 0.04, 1.0);
  EXPECT_EQ(roll.sign, 1);
  EXPECT_DOUBLE_EQ(roll.on_time_s, 0.04);
  // A period shorter than the minimum on-time: the minimum on-time (whole steps of the RCS), and
  // the sign of rcs_phase_plane_sign with pulse_s = the minimum on-time, as before session 20.
  for (const double w_test : {-1.0, -0.3, -0.1, 0.0, 0.2, 0.31, 2.0}) {
    for (const double theta : {0.0, 3.0 * kDeg, -10.0 * kDeg}) {
      const RcsPulse fine = rcs_phase_plane_pulse(p, theta, w_test * kDeg, 8.4 * kDeg, 0.04, 0.02);
      EXPECT_EQ(fine.sign, rcs_phase_plane_sign(p, theta, w_test * kDeg, 8.4 * kDeg, 0.04));
      EXPECT_EQ(fine.on_time_s, fine.sign != 0 ? 0.04 : 0.0);
    }
  }
  // Inside the rate deadband: no pulse.
  EXPECT_EQ(rcs_phase_plane_pulse(p, 0.0, 0.2 * kDeg, alpha, 0.04, 1.0).sign, 0);
}

TEST(RcsPhasePlane, HoldingAMovingTargetAtOneHertzWithPulseWidthsFiresNoLongerThanAtTenHertz) {
  // The coast of HoldingAMovingTargetFiresRarely decided at 1 Hz (the drone ship's coast steps
  // since session 20). With each decision a whole 1 s pulse (1 deg/s, more than three times the
  // rate deadband) the hold fires back and forth; with pulse widths it fires no longer than with
  // whole 0.1 s pulses at 10 Hz, and holds the deadband as well. (Over 200 s: 0.9 s of firing at
  // 10 Hz, 46 s with whole 1 s pulses, 0.28 s with pulse widths; leaving half the rate deadband
  // instead of 3/4, 1.9 s.)
  const RcsPhasePlane p;
  const double alpha = 1.0 * kDeg, w_target = 0.25 * kDeg;
  const AxisRun fine = run_axis(p, 0.0, 0.0, alpha, 0.1, 200.0, w_target);
  const AxisRun whole = run_axis(p, 0.0, 0.0, alpha, 1.0, 200.0, w_target);
  const AxisRun pwm = run_axis_pwm(p, 0.0, 0.0, alpha, 1.0, 0.04, 200.0, w_target);
  EXPECT_LT(pwm.firing_s, 1.25 * fine.firing_s);
  EXPECT_GT(whole.firing_s, 10.0 * pwm.firing_s);
  EXPECT_LT(std::fabs(pwm.theta_rad), p.deadband_rad + 1.0 * kDeg);
}

}  // namespace
}  // namespace touchdown::core
