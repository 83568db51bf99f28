#include "core/propulsion.h"

#include "core/mass_model.h"
#include "core/rigid_body.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

namespace touchdown::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// US76 sea-level pressure (U.S. Standard Atmosphere 1976, table 1).
constexpr double kSeaLevel_pa = 101325.0;
// Hand values from the thesis constants: 273.6 * 3000 + 1.227185 * 84424 and that minus
// 1.227185 * 101325 (booster_parameters.md: "about 924 kN vacuum, about 800 kN sea level").
constexpr double kVacuumThrust_n = 924403.86644;
constexpr double kSeaLevelThrust_n = 800059.346315;
// Products and sums of O(1e6) N values in double precision.
constexpr double kThrustTol_n = 1e-6;
// Closed-form actuator responses vs the stepped exact discretisation: rounding only.
constexpr double kLagTol = 1e-12;
// After 40 start-up time constants the run level is 1 - exp(-40) = 1 - 4e-18: 1 to rounding.
constexpr double kSettle_s = 20.0;

EngineClusterConfig nine_engines() {
  return EngineClusterConfig::octaweb(EngineConfig{}, 2.5, 1.3);
}

// Lane centre of mass arrays, all lanes at the same point.
struct Cg {
  std::vector<double> x, y, z;
  Cg(int n, double cx, double cy = 0.0, double cz = 0.0) : x(n, cx), y(n, cy), z(n, cz) {}
  CgArrays arrays() const { return {x.data(), y.data(), z.data()}; }
};

void run_for(EngineCluster& engines, double t_s, double dt_s) {
  const int steps = static_cast<int>(std::lround(t_s / dt_s));
  for (int k = 0; k < steps; ++k) engines.advance(dt_s);
}

TEST(RateLimitedLag, MatchesTheSaturatedThenExponentialClosedForm) {
  // y(0) = 0, target u: ramps at r until |u - y| = r tau at t1 = (u - r tau) / r, then
  // u - y = r tau exp(-(t - t1) / tau).
  const double u = 5.0 * kDeg, tau = 0.05, r = 15.0 * kDeg;
  const double t1 = (u - r * tau) / r;
  auto closed = [&](double t) { return t < t1 ? r * t : u - r * tau * std::exp(-(t - t1) / tau); };
  for (const double dt : {0.001, 0.01, 0.03, 0.1}) {
    double y = 0.0;
    for (int k = 1; k <= 40; ++k) {
      y = rate_limited_lag_step(y, u, tau, r, dt);
      EXPECT_NEAR(y, closed(k * dt), kLagTol) << "dt " << dt << " step " << k;
    }
  }
}

TEST(RateLimitedLag, AtRestWithAZeroTargetItReturnsTheTargetBitForBit) {
  // GridFins::advance skips the lag step (and its exp) for a fin at rest with a zero command and
  // writes the target instead: that is only exact if the step returns the target itself, signed
  // zeros included, for every zero state and target and any time constant and step.
  for (const double y : {0.0, -0.0})
    for (const double target : {0.0, -0.0})
      for (const double tau : {0.02, 0.05, 1.0})
        for (const double dt : {0.02, 0.1, 0.2}) {
          const double out = rate_limited_lag_step(y, target, tau, 40.0 * kDeg, dt);
          EXPECT_EQ(std::bit_cast<std::uint64_t>(out), std::bit_cast<std::uint64_t>(target))
              << "y " << y << " target " << target << " tau " << tau << " dt " << dt;
        }
}

TEST(EngineCluster, FullThrottleThrustMatchesHandValuesInVacuumAndAtSeaLevel) {
  EngineCluster engines(nine_engines(), 1);
  for (int e = 0; e < 9; ++e) engines.set_command(0, e, true, 1.0, 0.0, 0.0);
  run_for(engines, kSettle_s, 0.01);
  BodyLoads loads(1);
  loads.zero();
  const Cg cg(engines.n_padded(), 20.0);
  engines.add_loads(cg.arrays(), loads.view());
  for (int e = 0; e < 9; ++e) {
    EXPECT_NEAR(engines.thrust_n(e, 0, 0.0), kVacuumThrust_n, kThrustTol_n);
    EXPECT_NEAR(engines.thrust_n(e, 0, kSeaLevel_pa), kSeaLevelThrust_n, kThrustTol_n);
    EXPECT_NEAR(engines.mass_flow_kgps(e)[0], 273.6, 1e-12);
  }
  const BodyLoadsView v = loads.view();
  EXPECT_NEAR(v.force_B_n[0][0], 9 * kVacuumThrust_n, 9 * kThrustTol_n);
  EXPECT_NEAR(v.force_B_n[0][0] - kSeaLevel_pa * v.pressure_area_B_m2[0][0], 9 * kSeaLevelThrust_n, 9 * kThrustTol_n);
  EXPECT_NEAR(v.pressure_area_B_m2[0][0], 9 * 1.227185, 1e-12);
  EXPECT_NEAR(v.mass_flow_out_kgps[0], 9 * 273.6, 1e-10);
  EXPECT_NEAR(engines.total_mass_flow_kgps()[0], 9 * 273.6, 1e-10);
  // Symmetric cluster, centre of mass on the axis: no lateral force, no moment. The ring engines'
  // moments cancel only to rounding (|r| T ~ 2e7 N m, relative 1e-15).
  constexpr double kCancelTol_nm = 1e-7;
  for (int a = 1; a < 3; ++a) EXPECT_NEAR(v.force_B_n[a][0], 0.0, 1e-8);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.moment_B_nm[a][0], 0.0, kCancelTol_nm);
}

TEST(EngineCluster, MinimumThrottleScalesFlowAndExitPressure) {
  EngineCluster engines(nine_engines(), 1);
  engines.set_command(0, 0, true, 0.4, 0.0, 0.0);
  run_for(engines, kSettle_s, 0.01);
  BodyLoads loads(1);
  loads.zero();
  engines.add_loads(Cg(engines.n_padded(), 20.0).arrays(), loads.view());
  // 0.4 mdot v_e + A_e (0.4 p_e): p_e proportional to chamber pressure, i.e. to flow.
  EXPECT_NEAR(engines.thrust_n(0, 0, 0.0), 0.4 * kVacuumThrust_n, kThrustTol_n);
  EXPECT_NEAR(engines.mass_flow_kgps(0)[0], 0.4 * 273.6, 1e-12);

  EngineClusterConfig thesis = nine_engines();
  thesis.engine.exit_pressure_scales_with_throttle = false;
  EngineCluster constant_pe(thesis, 1);
  constant_pe.set_command(0, 0, true, 0.4, 0.0, 0.0);
  run_for(constant_pe, kSettle_s, 0.01);
  loads.zero();
  constant_pe.add_loads(Cg(constant_pe.n_padded(), 20.0).arrays(), loads.view());
  EXPECT_NEAR(constant_pe.thrust_n(0, 0, 0.0), 0.4 * 273.6 * 3000 + 1.227185 * 84424, kThrustTol_n);
}

TEST(EngineCluster, ThrottleLagFollowsTheClosedFormBelowTheRateLimit) {
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  // Step of 0.05 < rate * tau = 0.1: linear lag throughout.
  engines.set_command(0, 0, true, c.throttle_min + 0.05, 0.0, 0.0);
  const double dt = 0.01;
  for (int k = 1; k <= 50; ++k) {
    engines.advance(dt);
    const double expected = c.throttle_min + 0.05 * (1.0 - std::exp(-k * dt / c.throttle_time_constant_s));
    EXPECT_NEAR(engines.throttle(0)[0], expected, kLagTol) << k;
  }
}

TEST(EngineCluster, ThrottleSlewIsRateLimited) {
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  engines.set_command(0, 0, true, 1.0, 0.0, 0.0);
  const double dt = 0.01;
  double previous = engines.throttle(0)[0];
  for (int k = 0; k < 100; ++k) {
    engines.advance(dt);
    const double now = engines.throttle(0)[0];
    EXPECT_LE(now - previous, c.throttle_rate_max_ps * dt * (1 + 1e-12));
    previous = now;
  }
  // Saturated ramp: from 0.4 toward 1.0 at 1/s until 1 - y = rate tau = 0.1, i.e. for 0.5 s.
  EngineCluster ramp(nine_engines(), 1);
  ramp.set_command(0, 0, true, 1.0, 0.0, 0.0);
  run_for(ramp, 0.3, dt);
  EXPECT_NEAR(ramp.throttle(0)[0], 0.4 + 0.3 * c.throttle_rate_max_ps, kLagTol);
}

TEST(EngineCluster, CommandsAreClampedToThrottleAndGimbalLimits) {
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  engines.set_command(0, 0, true, 0.1, 10.0 * kDeg, -10.0 * kDeg);
  engines.set_command(0, 1, true, 1.7, -30.0 * kDeg, 7.0 * kDeg);
  run_for(engines, kSettle_s, 0.02);
  EXPECT_NEAR(engines.throttle(0)[0], c.throttle_min, kLagTol);
  EXPECT_NEAR(engines.throttle(1)[0], c.throttle_max, kLagTol);
  EXPECT_NEAR(engines.gimbal_pitch_rad(0)[0], c.gimbal_max_rad, kLagTol);
  EXPECT_NEAR(engines.gimbal_yaw_rad(0)[0], -c.gimbal_max_rad, kLagTol);
  EXPECT_NEAR(engines.gimbal_pitch_rad(1)[0], -c.gimbal_max_rad, kLagTol);
  EXPECT_NEAR(engines.gimbal_yaw_rad(1)[0], c.gimbal_max_rad, kLagTol);
}

TEST(EngineCluster, GimbalStepIsRateLimitedThenExponential) {
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  const double u = 4.0 * kDeg, r = c.gimbal_rate_max_radps, tau = c.gimbal_time_constant_s;
  engines.set_command(0, 3, true, 1.0, u, -u);
  const double t1 = (u - r * tau) / r;
  const double dt = 0.005;
  for (int k = 1; k <= 120; ++k) {
    engines.advance(dt);
    const double t = k * dt;
    const double expected = t < t1 ? r * t : u - r * tau * std::exp(-(t - t1) / tau);
    EXPECT_NEAR(engines.gimbal_pitch_rad(3)[0], expected, kLagTol) << t;
    EXPECT_NEAR(engines.gimbal_yaw_rad(3)[0], -expected, kLagTol) << t;
  }
}

TEST(EngineCluster, StartUpAndShutDownTransientsFollowTheirTimeConstants) {
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  engines.set_command(0, 0, true, 1.0, 0.0, 0.0);
  const double dt = 0.01;
  BodyLoads loads(1);
  const Cg cg(engines.n_padded(), 20.0);
  for (int k = 1; k <= 100; ++k) {
    engines.advance(dt);
    EXPECT_NEAR(engines.run_level(0)[0], 1.0 - std::exp(-k * dt / c.startup_time_constant_s), kLagTol) << k;
  }
  run_for(engines, kSettle_s, dt);
  engines.set_command(0, 0, false, 1.0, 0.0, 0.0);
  for (int k = 1; k <= 50; ++k) {
    engines.advance(dt);
    const double s = std::exp(-k * dt / c.shutdown_time_constant_s);
    EXPECT_NEAR(engines.run_level(0)[0], s, kLagTol) << k;
    loads.zero();
    engines.add_loads(cg.arrays(), loads.view());
    // Throttle stays at 1 during the tail-off: thrust and flow scale with the run level.
    EXPECT_NEAR(engines.thrust_n(0, 0, 0.0), s * kVacuumThrust_n, kThrustTol_n);
    EXPECT_NEAR(engines.mass_flow_kgps(0)[0], s * 273.6, 1e-12);
  }
}

// Impulse of engine 0 over `t_end_s` [N s] from loads held over steps of `dt_s` (add_loads with the
// step: the step means), or held at the start-of-step state (`hold_start`), then advance. A shut-down
// is scheduled at `cut_s` (> 0) into the flight, on the step grid or inside a step.
double impulse_of(EngineCluster& engines, double t_end_s, double dt_s, double cut_s, bool hold_start = false) {
  BodyLoads loads(1);
  const Cg cg(engines.n_padded(), 20.0);
  double impulse = 0.0;
  const int steps = static_cast<int>(std::lround(t_end_s / dt_s));
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt_s;
    if (cut_s >= t && cut_s < t + dt_s) {
      if (cut_s - t > 1e-12) engines.ignition_switch_after_s(0)[0] = cut_s - t;
      else engines.ignition_command(0)[0] = 0.0;
    }
    loads.zero();
    engines.add_loads(cg.arrays(), loads.view(), hold_start ? 0.0 : dt_s);
    impulse += loads.view().force_B_n[0][0] * dt_s;
    engines.advance(dt_s);
  }
  return impulse;
}

TEST(EngineCluster, StepMeanLoadsGiveTheExactTailOffImpulseOnAnyStep) {
  // Full thrust, cut at t = 0.5 s: the impulse to 4 s is F (0.5 + tau (1 - exp(-3.5 / tau))) with
  // tau the shut-down time constant (0.2 s), whatever the step. Held at the start-of-step run level
  // instead, the tail-off is a left Riemann sum of the exponential, tau_eff = dt / (1 - exp(-dt /
  // tau)): 10 % more at 0.04 s, 27 % more at 0.1 s.
  const double tau = EngineConfig{}.shutdown_time_constant_s;
  const double expected = kVacuumThrust_n * (0.5 + tau * (1.0 - std::exp(-3.5 / tau)));
  for (const double dt : {0.01, 0.04, 0.1, 0.25}) {
    EngineCluster engines(nine_engines(), 1);
    engines.set_command(0, 0, true, 1.0, 0.0, 0.0);
    run_for(engines, kSettle_s, 0.01);
    EXPECT_NEAR(impulse_of(engines, 4.0, dt, 0.5), expected, 1e-9 * expected) << "dt " << dt;
  }
  EngineCluster held(nine_engines(), 1);
  held.set_command(0, 0, true, 1.0, 0.0, 0.0);
  run_for(held, kSettle_s, 0.01);
  const double tail_held = impulse_of(held, 4.0, 0.1, 0.5, true) / kVacuumThrust_n - 0.5;
  EXPECT_NEAR(tail_held / tau, 0.1 / (1.0 - std::exp(-0.1 / tau)) / tau, 1e-3);
  EXPECT_GT(tail_held / tau, 1.25);
}

TEST(EngineCluster, AShutDownScheduledInsideAStepCutsThereAndLeavesTheExactTailOff) {
  // Full thrust cut at 0.37 s on 0.1 s steps: the same impulse as on 0.01 s steps cut at 0.37 s
  // on their grid, and the run level at 0.4 s is exp(-0.03 / tau); the command is off after it.
  const double tau = EngineConfig{}.shutdown_time_constant_s;
  const double expected = kVacuumThrust_n * (0.37 + tau * (1.0 - std::exp(-(2.0 - 0.37) / tau)));
  EngineCluster fine(nine_engines(), 1), coarse(nine_engines(), 1);
  for (EngineCluster* engines : {&fine, &coarse}) {
    engines->set_command(0, 0, true, 1.0, 0.0, 0.0);
    run_for(*engines, kSettle_s, 0.01);
  }
  EXPECT_NEAR(impulse_of(fine, 2.0, 0.01, 0.37), expected, 1e-9 * expected);
  EXPECT_NEAR(impulse_of(coarse, 2.0, 0.1, 0.37), expected, 1e-9 * expected);

  EngineCluster one(nine_engines(), 1);
  one.set_command(0, 0, true, 1.0, 0.0, 0.0);
  run_for(one, kSettle_s, 0.01);
  impulse_of(one, 0.3, 0.1, -1.0);  // three steps, no cut
  one.ignition_switch_after_s(0)[0] = 0.07;
  one.advance(0.1);
  EXPECT_NEAR(one.run_level(0)[0], std::exp(-0.03 / tau), 1e-12);
  EXPECT_EQ(one.ignition_command(0)[0], 0.0);
  EXPECT_EQ(one.ignition_switch_after_s(0)[0], 0.0);
  // A cut beyond the step is carried into the next one.
  EngineCluster later(nine_engines(), 1);
  later.set_command(0, 0, true, 1.0, 0.0, 0.0);
  run_for(later, kSettle_s, 0.01);
  later.ignition_switch_after_s(0)[0] = 0.15;
  later.advance(0.1);
  EXPECT_EQ(later.ignition_command(0)[0], 1.0);
  EXPECT_NEAR(later.ignition_switch_after_s(0)[0], 0.05, 1e-15);
  later.advance(0.1);
  EXPECT_NEAR(later.run_level(0)[0], std::exp(-0.05 / tau), 1e-12);
  EXPECT_EQ(later.ignition_command(0)[0], 0.0);
}

TEST(EngineCluster, AStartUpScheduledInsideAStepLightsThere) {
  // An engine off, lit 0.33 s into the flight on 0.1 s steps: the run level at 0.4 s is
  // 1 - exp(-0.07 / tau_up), and the impulse to 2 s is F (1.67 - tau_up (1 - exp(-1.67 / tau_up))),
  // the same as on 0.01 s steps lit on their grid at 0.33 s.
  const double tau_up = EngineConfig{}.startup_time_constant_s;
  const double expected = kVacuumThrust_n * (1.67 - tau_up * (1.0 - std::exp(-1.67 / tau_up)));
  for (const double dt : {0.01, 0.1}) {
    EngineCluster engines(nine_engines(), 1);
    engines.set_command(0, 0, false, 1.0, 0.0, 0.0);
    run_for(engines, kSettle_s, 0.01);  // the throttle actuator at 100 %, the engine off
    BodyLoads loads(1);
    const Cg cg(engines.n_padded(), 20.0);
    double impulse = 0.0;
    const int steps = static_cast<int>(std::lround(2.0 / dt));
    for (int k = 0; k < steps; ++k) {
      const double t = k * dt;
      if (0.33 >= t - 1e-12 && 0.33 < t + dt - 1e-12) {
        if (0.33 - t > 1e-9) engines.ignition_switch_after_s(0)[0] = 0.33 - t;
        else engines.ignition_command(0)[0] = 1.0;
      }
      loads.zero();
      engines.add_loads(cg.arrays(), loads.view(), dt);
      impulse += loads.view().force_B_n[0][0] * dt;
      engines.advance(dt);
      if (dt == 0.1 && k == 3) {
        EXPECT_NEAR(engines.run_level(0)[0], 1.0 - std::exp(-0.07 / tau_up), 1e-12);
        EXPECT_EQ(engines.ignition_command(0)[0], 1.0);
        EXPECT_EQ(engines.ignition_switch_after_s(0)[0], 0.0);
      }
    }
    EXPECT_NEAR(impulse, expected, 1e-9 * expected) << "dt " << dt;
  }
}

TEST(EngineCluster, StepMeanLoadsFollowTheRateLimitedThrottleAndGimbalSolutions) {
  // Throttle 0.4 -> 1.0 (a ramp at the rate limit for 0.5 s, then the lag) and a gimbal step to
  // 4 deg (ramp, then lag), held over one 0.6 s step: the step-mean flow and pitch moment are the
  // means of the exact solutions (rate_limited_lag_step on a 1e-5 s grid, trapezoid sums).
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  engines.set_command(0, 0, true, c.throttle_min, 0.0, 0.0);
  run_for(engines, kSettle_s, 0.01);
  engines.set_command(0, 0, true, 1.0, 4.0 * kDeg, 0.0);
  const double h = 0.6;
  const int n = 60000;
  double thr = c.throttle_min, th = 0.0, sum_thr = 0.0, sum_th = 0.0;
  for (int k = 0; k < n; ++k) {
    const double thr1 = rate_limited_lag_step(thr, 1.0, c.throttle_time_constant_s, c.throttle_rate_max_ps, h / n);
    const double th1 = rate_limited_lag_step(th, 4.0 * kDeg, c.gimbal_time_constant_s, c.gimbal_rate_max_radps, h / n);
    sum_thr += 0.5 * (thr + thr1) / n;
    sum_th += 0.5 * (th + th1) / n;
    thr = thr1;
    th = th1;
  }
  BodyLoads loads(1);
  loads.zero();
  engines.add_loads(Cg(engines.n_padded(), 20.0).arrays(), loads.view(), h);
  // Trapezoid error (h/n)^2 / 12 x curvature: below 1e-9 here.
  EXPECT_NEAR(engines.mass_flow_kgps(0)[0] / c.mass_flow_max_kgps, sum_thr, 1e-9);
  // Pitch moment of the centre engine about a CG 17.5 m ahead: -T sin(theta) x 17.5 m, T at the
  // mean throttle; theta recovered from the z force over the x force.
  const BodyLoadsView v = loads.view();
  EXPECT_NEAR(std::atan2(v.force_B_n[2][0], v.force_B_n[0][0]), sum_th, 1e-9);
  // The step end is where advance() puts the actuators.
  engines.advance(h);
  EXPECT_NEAR(engines.throttle(0)[0], thr, 1e-12);
  EXPECT_NEAR(engines.gimbal_pitch_rad(0)[0], th, 1e-12);
}

TEST(EngineCluster, FailedEngineHasNoThrustNoFlowAndCannotRestartUntilCleared) {
  EngineCluster engines(nine_engines(), 2);
  for (int lane = 0; lane < 2; ++lane)
    for (int e = 0; e < 9; ++e) engines.set_command(lane, e, true, 1.0, 0.0, 0.0);
  run_for(engines, kSettle_s, 0.01);
  engines.set_failed(1, 4, true);  // lane 1, ring engine 4
  BodyLoads loads(2);
  loads.zero();
  const Cg cg(engines.n_padded(), 20.0);
  engines.add_loads(cg.arrays(), loads.view());
  EXPECT_EQ(engines.mass_flow_kgps(4)[1], 0.0);
  EXPECT_EQ(engines.thrust_n(4, 1, kSeaLevel_pa), 0.0);
  EXPECT_NEAR(engines.thrust_n(4, 0, 0.0), kVacuumThrust_n, kThrustTol_n);  // lane 0 unaffected
  const BodyLoadsView v = loads.view();
  EXPECT_NEAR(v.force_B_n[0][1], 8 * kVacuumThrust_n, 8 * kThrustTol_n);
  EXPECT_NEAR(v.mass_flow_out_kgps[1], 8 * 273.6, 1e-10);
  // Engine 4 sits at azimuth 135 deg: (y, z) = 1.3 (cos, sin) 135 deg. Losing it leaves the
  // moment of the missing engine's thrust with opposite sign: -(r x T e_x).
  const double y4 = 1.3 * std::cos(135 * kDeg), z4 = 1.3 * std::sin(135 * kDeg);
  constexpr double kMomentTol_nm = 1e-6;
  EXPECT_NEAR(v.moment_B_nm[1][1], -z4 * kVacuumThrust_n, kMomentTol_nm);
  EXPECT_NEAR(v.moment_B_nm[2][1], y4 * kVacuumThrust_n, kMomentTol_nm);
  run_for(engines, 1.0, 0.01);
  EXPECT_EQ(engines.run_level(4)[1], 0.0);
  engines.set_failed(1, 4, false);
  engines.advance(0.1);
  EXPECT_NEAR(engines.run_level(4)[1], 1.0 - std::exp(-0.1 / engines.config().engine.startup_time_constant_s), kLagTol);
}

TEST(EngineCluster, PositiveGimbalGivesPositivePitchAndYawMoments) {
  EngineCluster engines(nine_engines(), 1);
  const double d = 3.0 * kDeg;
  engines.set_command(0, 0, true, 1.0, d, 0.0);
  run_for(engines, kSettle_s, 0.01);
  BodyLoads loads(1);
  loads.zero();
  const double x_cg = 20.0, arm = x_cg - 2.5;
  const Cg cg(engines.n_padded(), x_cg);
  engines.add_loads(cg.arrays(), loads.view());
  const BodyLoadsView v = loads.view();
  // u = (cos d, 0, sin d); M = r x F with r = (-arm, 0, 0): (0, arm T sin d, 0).
  EXPECT_NEAR(v.force_B_n[2][0], kVacuumThrust_n * std::sin(d), kThrustTol_n);
  EXPECT_NEAR(v.moment_B_nm[1][0], arm * kVacuumThrust_n * std::sin(d), 1e-6);
  EXPECT_NEAR(v.moment_B_nm[0][0], 0.0, 1e-9);
  EXPECT_NEAR(v.moment_B_nm[2][0], 0.0, 1e-9);
  // Pressure moment: same arm with the exit area.
  EXPECT_NEAR(v.pressure_moment_B_m3[1][0], arm * 1.227185 * std::sin(d), 1e-12);

  engines.set_command(0, 0, true, 1.0, 0.0, d);
  run_for(engines, kSettle_s, 0.01);
  loads.zero();
  engines.add_loads(cg.arrays(), loads.view());
  // u = (cos d, -sin d, 0): F_y < 0, M_z = -r_x F_y... = arm T sin d > 0.
  EXPECT_NEAR(v.force_B_n[1][0], -kVacuumThrust_n * std::sin(d), kThrustTol_n);
  EXPECT_NEAR(v.moment_B_nm[2][0], arm * kVacuumThrust_n * std::sin(d), 1e-6);
  EXPECT_NEAR(v.moment_B_nm[1][0], 0.0, 1e-9);
}

// Runs the cluster to steady state with the allocation's gimbal commands and returns the moment.
Eigen::Vector3d settled_moment(EngineCluster& engines, const Cg& cg) {
  run_for(engines, kSettle_s, 0.01);
  BodyLoads loads(engines.n_lanes());
  loads.zero();
  engines.add_loads(cg.arrays(), loads.view());
  const BodyLoadsView v = loads.view();
  return {v.moment_B_nm[0][0], v.moment_B_nm[1][0], v.moment_B_nm[2][0]};
}

struct Allocation {
  EngineCluster engines{nine_engines(), 1};
  Cg cg{engines.n_padded(), 20.0};
  std::vector<double> p_amb = std::vector<double>(static_cast<std::size_t>(engines.n_padded()), 0.0);
  std::vector<double> mx, my, mz, ax, ay, az;
  Allocation() {
    const auto n = static_cast<std::size_t>(engines.n_padded());
    mx.assign(n, 0);
    my.assign(n, 0);
    mz.assign(n, 0);
    ax.assign(n, 0);
    ay.assign(n, 0);
    az.assign(n, 0);
    for (int e = 0; e < 9; ++e) engines.set_command(0, e, true, 1.0, 0.0, 0.0);
    settled_moment(engines, cg);
  }
  Eigen::Vector3d allocate(const Eigen::Vector3d& m) {
    mx[0] = m.x();
    my[0] = m.y();
    mz[0] = m.z();
    engines.allocate_gimbals(cg.arrays(), {mx.data(), my.data(), mz.data()}, p_amb.data(),
                             {ax.data(), ay.data(), az.data()});
    return {ax[0], ay[0], az[0]};
  }
};

TEST(GimbalAllocation, RollByDifferentialRingGimbalWithoutPitchOrYaw) {
  Allocation a;
  const Eigen::Vector3d want(2.0e5, 0.0, 0.0);  // N m of roll
  const Eigen::Vector3d predicted = a.allocate(want);
  // LDLT of B B^T with a 1e-15 relative regularisation: agreement to ~1e-10 of the demand.
  constexpr double kSolveRelTol = 1e-9;
  EXPECT_NEAR((predicted - want).norm(), 0.0, kSolveRelTol * want.norm());
  // The centre engine has no roll arm: it stays centred.
  EXPECT_NEAR(a.engines.gimbal_pitch_command_rad(0)[0], 0.0, 1e-15);
  EXPECT_NEAR(a.engines.gimbal_yaw_command_rad(0)[0], 0.0, 1e-15);
  const Eigen::Vector3d actual = settled_moment(a.engines, a.cg);
  // Small-angle model vs the exact directions: errors of order delta^2 relative.
  const double delta = std::fabs(a.engines.gimbal_pitch_command_rad(1)[0]) + std::fabs(a.engines.gimbal_yaw_command_rad(1)[0]);
  EXPECT_GT(delta, 0.0);
  EXPECT_NEAR(actual.x(), want.x(), 2.0 * delta * delta * want.x() + 1e-3);
  EXPECT_NEAR(actual.y(), 0.0, 1e-3);
  EXPECT_NEAR(actual.z(), 0.0, 1e-3);
}

TEST(GimbalAllocation, CombinedPitchYawRollWithinAuthorityIsMet) {
  Allocation a;
  const Eigen::Vector3d want(1.0e5, 3.0e6, -2.0e6);
  constexpr double kSolveRelTol = 1e-9;  // as above
  EXPECT_NEAR((a.allocate(want) - want).norm(), 0.0, kSolveRelTol * want.norm());
  const Eigen::Vector3d actual = settled_moment(a.engines, a.cg);
  // Angles of about 1-2 deg: small-angle model error below 0.1 % of the demand.
  EXPECT_LT((actual - want).norm(), 1e-3 * want.norm());
}

TEST(GimbalAllocation, SaturationKeepsPitchYawDirectionAndGivesRollTheRemainder) {
  Allocation a;
  const double gmax = a.engines.config().engine.gimbal_max_rad;
  // Pitch demand far beyond 9 T arm sin 5 deg: every engine at the pitch limit, roll dropped.
  const Eigen::Vector3d predicted = a.allocate(Eigen::Vector3d(1.0e5, 1.0e9, 0.0));
  for (int e = 0; e < 9; ++e) {
    EXPECT_NEAR(a.engines.gimbal_pitch_command_rad(e)[0], gmax, 1e-12) << e;
    EXPECT_LE(std::fabs(a.engines.gimbal_yaw_command_rad(e)[0]), gmax * (1 + 1e-12)) << e;
  }
  EXPECT_NEAR(predicted.y(), 9 * kVacuumThrust_n * 17.5 * gmax, 1e-3);
  EXPECT_NEAR(predicted.x(), 0.0, 1e-6);
  // Half the pitch authority: pitch met exactly, roll fits in what is left (reduced, same sign).
  const double half = 0.5 * 9 * kVacuumThrust_n * 17.5 * gmax;
  const Eigen::Vector3d p2 = a.allocate(Eigen::Vector3d(5.0e7, half, 0.0));
  EXPECT_NEAR(p2.y(), half, 1e-3);
  EXPECT_GT(p2.x(), 0.0);
  EXPECT_LT(p2.x(), 5.0e7);
  for (int e = 0; e < 9; ++e) {
    EXPECT_LE(std::fabs(a.engines.gimbal_pitch_command_rad(e)[0]), gmax * (1 + 1e-12));
    EXPECT_LE(std::fabs(a.engines.gimbal_yaw_command_rad(e)[0]), gmax * (1 + 1e-12));
  }
}

TEST(GimbalAllocation, TrimsTheEngineOutMoment) {
  Allocation a;
  a.engines.set_failed(0, 2, true);
  const Eigen::Vector3d predicted = a.allocate(Eigen::Vector3d::Zero());
  EXPECT_NEAR(predicted.norm(), 0.0, 1e-9 * 1.3 * kVacuumThrust_n);
  EXPECT_NEAR(a.engines.gimbal_pitch_command_rad(2)[0], 0.0, 1e-15);  // no thrust: not moved
  const Eigen::Vector3d actual = settled_moment(a.engines, a.cg);
  // Untrimmed the offset would be 1.3 m * 924 kN = 1.2e6 N m; trimmed, small-angle residual only.
  EXPECT_LT(actual.norm(), 1e-3 * 1.3 * kVacuumThrust_n);
}

// Reference for the vectorised allocation: the header's formulas lane by lane, B B^T + lambda I
// assembled densely and solved by Eigen's pivoting LDLT (the implementation before the allocation
// was written over lanes).
struct ReferenceAllocation {
  std::vector<double> pitch, yaw;  // per engine
  Eigen::Vector3d achieved;
};
ReferenceAllocation reference_allocation(const EngineClusterConfig& cfg, const std::vector<double>& thrust,
                                         const Eigen::Vector3d& p_cg, const Eigen::Vector3d& want) {
  constexpr int kMaxEngines = 9;  // fixed sizes (a dynamic B tripped -Warray-bounds in Eigen's AVX-512 path)
  const int n = static_cast<int>(thrust.size());
  EXPECT_LE(n, kMaxEngines);
  const double gmax = cfg.engine.gimbal_max_rad;
  Eigen::Matrix<double, 3, 2 * kMaxEngines> B = Eigen::Matrix<double, 3, 2 * kMaxEngines>::Zero();
  Eigen::Vector3d m0 = Eigen::Vector3d::Zero();
  for (int e = 0; e < n; ++e) {
    const Eigen::Vector3d r = cfg.p_BoGimbal_B_m[static_cast<std::size_t>(e)] - p_cg;
    const double t = thrust[static_cast<std::size_t>(e)];
    B(0, 2 * e) = t * r.y();  // b_pitch = T (r_y, -r_x, 0)
    B(1, 2 * e) = -t * r.x();
    B(0, 2 * e + 1) = t * r.z();  // b_yaw = T (r_z, 0, -r_x)
    B(2, 2 * e + 1) = -t * r.x();
    m0 += r.cross(Eigen::Vector3d(t, 0.0, 0.0));
  }
  Eigen::Matrix3d bbt = B * B.transpose();
  bbt.diagonal().array() += 1e-15 * bbt.trace() + 1e-300;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(bbt);
  const Eigen::Vector3d dm = want - m0;
  const Eigen::Matrix<double, 2 * kMaxEngines, 1> u_py = B.transpose() * ldlt.solve(Eigen::Vector3d(0.0, dm.y(), dm.z()));
  const Eigen::Matrix<double, 2 * kMaxEngines, 1> u_roll = B.transpose() * ldlt.solve(Eigen::Vector3d(dm.x(), 0.0, 0.0));
  const double peak = u_py.cwiseAbs().maxCoeff();
  const double s_py = peak > gmax ? gmax / peak : 1.0;
  double s_roll = 1.0;
  for (int j = 0; j < 2 * n; ++j)
    if (u_roll(j) != 0.0)
      s_roll = std::min(s_roll, std::max(0.0, (gmax - std::copysign(1.0, u_roll(j)) * s_py * u_py(j)) / std::fabs(u_roll(j))));
  const Eigen::Matrix<double, 2 * kMaxEngines, 1> u = s_py * u_py + s_roll * u_roll;
  ReferenceAllocation out;
  for (int e = 0; e < n; ++e) {
    out.pitch.push_back(u(2 * e));
    out.yaw.push_back(u(2 * e + 1));
  }
  out.achieved = m0 + B * u;
  return out;
}

TEST(GimbalAllocation, VectorisedOverLanesMatchesTheDenseSolveInEveryLane) {
  // 37 lanes (not a multiple of the SIMD width): every lane a different case. The centre of mass
  // moves off the axis by up to 0.3 m, the throttles differ, and each lane runs its own engine set:
  // all nine, the ascent's outer engines with one failed, three in a line (entry burn), the centre
  // engine alone (no roll authority: the regularisation), two, or none (gimbals centred). The demands
  // go from within authority to a hundred times beyond it (saturation of pitch/yaw, then of roll).
  constexpr int kLanes = 37;
  const EngineClusterConfig cfg = nine_engines();
  EngineCluster engines(cfg, kLanes);
  const std::vector<std::vector<int>> sets = {{0, 1, 2, 3, 4, 5, 6, 7, 8}, {0, 1, 2, 3, 4, 5, 6, 7, 8}, {0, 1, 5},
                                              {0}, {1, 5}, {}};
  Cg cg(engines.n_padded(), 20.0);
  std::vector<Eigen::Vector3d> want(kLanes);
  const double full = 9.0 * kVacuumThrust_n * 17.5 * cfg.engine.gimbal_max_rad;  // pitch authority, order of
  for (int lane = 0; lane < kLanes; ++lane) {
    const auto ul = static_cast<std::size_t>(lane);
    const std::vector<int>& on = sets[ul % sets.size()];
    for (int e : on) engines.set_command(lane, e, true, 0.4 + 0.015 * lane + 0.01 * e, 0.0, 0.0);
    if (ul % sets.size() == 1) engines.set_failed(lane, 3, true);
    cg.x[ul] = 18.0 + 0.25 * lane;
    cg.y[ul] = 0.3 * std::sin(1.7 * lane);
    cg.z[ul] = 0.3 * std::cos(2.3 * lane);
    const double level = std::pow(10.0, -2.0 + 4.0 * (lane % 7) / 6.0);  // 0.01 .. 100 of `full`
    want[ul] = level * full * Eigen::Vector3d(0.05 * std::cos(lane), std::sin(0.9 * lane), std::cos(1.3 * lane));
  }
  run_for(engines, kSettle_s, 0.01);
  const auto n = static_cast<std::size_t>(engines.n_padded());
  std::vector<double> mx(n, 0.0), my(n, 0.0), mz(n, 0.0), ax(n), ay(n), az(n), p_amb(n, 0.0);
  for (int lane = 0; lane < kLanes; ++lane) {
    const auto ul = static_cast<std::size_t>(lane);
    mx[ul] = want[ul].x();
    my[ul] = want[ul].y();
    mz[ul] = want[ul].z();
    p_amb[ul] = 1000.0 * lane;  // sea level to 37 kPa
  }
  engines.allocate_gimbals(cg.arrays(), {mx.data(), my.data(), mz.data()}, p_amb.data(), {ax.data(), ay.data(), az.data()});
  const double gmax = cfg.engine.gimbal_max_rad;
  int saturated = 0;
  for (int lane = 0; lane < kLanes; ++lane) {
    const auto ul = static_cast<std::size_t>(lane);
    const std::vector<int>& on = sets[ul % sets.size()];
    std::vector<double> thrust;
    for (int e = 0; e < 9; ++e) thrust.push_back(engines.thrust_n(e, lane, p_amb[ul]));
    const Eigen::Vector3d p_cg(cg.x[ul], cg.y[ul], cg.z[ul]);
    std::vector<double> pitch(9, 0.0), yaw(9, 0.0);
    Eigen::Vector3d achieved = Eigen::Vector3d::Zero();
    // Relative agreement: rounding of the two eliminations (1e-9), or for the centre engine alone
    // (no roll authority, B B^T singular) against the closed form.
    double tol = 1e-9;
    if (on.size() == 1) {
      // One engine: d_theta = -dM_y / (T r_x), d_psi = -dM_z / (T r_x) with dM = want - M0, M0 =
      // r x (T, 0, 0); pitch and yaw met, their roll left to the RCS; saturation scales both.
      const Eigen::Vector3d r = cfg.p_BoGimbal_B_m[0] - p_cg;
      const double t = thrust[0];
      const Eigen::Vector3d dm = want[ul] - r.cross(Eigen::Vector3d(t, 0.0, 0.0));
      pitch[0] = -dm.y() / (t * r.x());
      yaw[0] = -dm.z() / (t * r.x());
      const double peak = std::max(std::fabs(pitch[0]), std::fabs(yaw[0]));
      if (peak > gmax) {
        pitch[0] *= gmax / peak;
        yaw[0] *= gmax / peak;
      }
    } else if (!on.empty()) {
      const ReferenceAllocation ref = reference_allocation(cfg, thrust, p_cg, want[ul]);
      pitch = ref.pitch;
      yaw = ref.yaw;
      achieved = ref.achieved;
    }
    double peak = 0.0;
    for (int e = 0; e < 9; ++e) {
      EXPECT_NEAR(engines.gimbal_pitch_command_rad(e)[lane], pitch[static_cast<std::size_t>(e)], tol * gmax)
          << "lane " << lane << " engine " << e;
      EXPECT_NEAR(engines.gimbal_yaw_command_rad(e)[lane], yaw[static_cast<std::size_t>(e)], tol * gmax)
          << "lane " << lane << " engine " << e;
      peak = std::max({peak, std::fabs(engines.gimbal_pitch_command_rad(e)[lane]),
                       std::fabs(engines.gimbal_yaw_command_rad(e)[lane])});
    }
    EXPECT_LE(peak, gmax * (1.0 + 1e-12)) << lane;
    saturated += peak > gmax * (1.0 - 1e-12);
    if (on.size() > 1) {
      const Eigen::Vector3d got(ax[ul], ay[ul], az[ul]);
      EXPECT_NEAR((got - achieved).norm(), 0.0, 1e-9 * (achieved.norm() + full)) << lane;
    }
  }
  EXPECT_GT(saturated, 5);            // the saturating branches were exercised
  EXPECT_LT(saturated, kLanes - 5);   // and the unsaturated ones
}

TEST(EngineCluster, LanesAreIndependent) {
  constexpr int kLanes = 16;
  auto run = [](bool perturb) {
    EngineCluster engines(nine_engines(), kLanes);
    for (int lane = 0; lane < kLanes; ++lane)
      for (int e = 0; e < 9; ++e) engines.set_command(lane, e, true, 0.5 + 0.02 * lane, 0.01 * e, -0.005 * lane);
    if (perturb) {
      engines.set_command(5, 3, false, 1.0, -0.08, 0.08);
      engines.set_failed(5, 7, true);
    }
    Cg cg(engines.n_padded(), 20.0);
    for (int lane = 0; lane < kLanes; ++lane) cg.x[static_cast<std::size_t>(lane)] = 18.0 + 0.1 * lane;
    BodyLoads loads(kLanes);
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) {
      engines.advance(0.02);
      loads.zero();
      engines.add_loads(cg.arrays(), loads.view());
    }
    const BatchState& d = loads.data();
    for (int c = 0; c < d.n_states(); ++c)
      for (int lane = 0; lane < kLanes; ++lane) out.push_back(d.at(c, lane));
    return out;
  };
  const std::vector<double> base = run(false), changed = run(true);
  int differing_in_lane_5 = 0;
  for (std::size_t j = 0; j < base.size(); ++j) {
    const int lane = static_cast<int>(j % kLanes);
    if (lane == 5) {
      differing_in_lane_5 += base[j] != changed[j];
    } else {
      EXPECT_EQ(base[j], changed[j]) << "component " << j / kLanes << " lane " << lane;  // bitwise
    }
  }
  EXPECT_GT(differing_in_lane_5, 0);
}


// Thrust direction angles of a single running engine from the loads it adds: u_B = F / |F| =
// (cos t cos p, -cos t sin p, sin t), so t = asin(u_z) and p = atan2(-u_y, u_x).
struct ThrustAngles {
  double pitch_rad, yaw_rad;
};
ThrustAngles thrust_angles(const BodyLoadsView& v, int lane) {
  const double fx = v.force_B_n[0][lane], fy = v.force_B_n[1][lane], fz = v.force_B_n[2][lane];
  const double f = std::sqrt(fx * fx + fy * fy + fz * fz);
  return {std::asin(fz / f), std::atan2(-fy, fx)};
}

// Angles recovered through asin/atan2 of O(1e6) N components: a few 1e-16 rad of rounding.
constexpr double kAngleTol_rad = 1e-13;

TEST(EngineCluster, GimbalBiasOffsetsTheActuatorAndItsSaturationPointMisalignmentOnlyTheThrustLine) {
  // Engine 3 alone. Lane 0 nominal; lane 1 bias (+1, -0.5) deg; lane 2 bias (+1, -1) deg and a
  // misalignment (+1, +0.5) deg; commands (4.5, -4.7) deg in lanes 0..2 and (-5.6, 4.5) deg in
  // lane 3 with bias (+1, +1) deg. Limit 5 deg: with a bias b the actuator saturates at a command of
  // +-5 deg - b, so lane 3's -5.6 deg (beyond the limit) leaves it at -4.6 deg, and 4.5 deg saturates.
  EngineCluster engines(nine_engines(), 4);
  const double gmax = engines.config().engine.gimbal_max_rad;
  ASSERT_NEAR(gmax, 5.0 * kDeg, 1e-15);
  for (int lane = 0; lane < 3; ++lane) engines.set_command(lane, 3, true, 1.0, 4.5 * kDeg, -4.7 * kDeg);
  engines.set_command(3, 3, true, 1.0, -5.6 * kDeg, 4.5 * kDeg);
  engines.gimbal_bias_pitch_rad(3)[1] = 1.0 * kDeg;
  engines.gimbal_bias_yaw_rad(3)[1] = -0.5 * kDeg;
  engines.gimbal_bias_pitch_rad(3)[2] = 1.0 * kDeg;
  engines.gimbal_bias_yaw_rad(3)[2] = -1.0 * kDeg;
  engines.misalignment_pitch_rad(3)[2] = 1.0 * kDeg;
  engines.misalignment_yaw_rad(3)[2] = 0.5 * kDeg;
  engines.gimbal_bias_pitch_rad(3)[3] = 1.0 * kDeg;
  engines.gimbal_bias_yaw_rad(3)[3] = 1.0 * kDeg;
  run_for(engines, kSettle_s, 0.01);
  // Actuator positions: command + bias, clamped to +-5 deg after the bias is added.
  const double expected_pitch[4] = {4.5, 5.0, 5.0, -4.6};  // 4.5 + 1 saturates; -5.6 + 1 does not
  const double expected_yaw[4] = {-4.7, -5.0, -5.0, 5.0};  // -4.7 - 0.5 saturates; 4.5 + 1 saturates
  for (int lane = 0; lane < 4; ++lane) {
    EXPECT_NEAR(engines.gimbal_pitch_rad(3)[lane], expected_pitch[lane] * kDeg, kLagTol) << lane;
    EXPECT_NEAR(engines.gimbal_yaw_rad(3)[lane], expected_yaw[lane] * kDeg, kLagTol) << lane;
  }
  BodyLoads loads(4);
  loads.zero();
  engines.add_loads(Cg(engines.n_padded(), 20.0).arrays(), loads.view());
  // Thrust line = actuator + misalignment; the misalignment is not clamped (lane 2: 6 deg pitch).
  const double line_pitch[4] = {4.5, 5.0, 6.0, -4.6}, line_yaw[4] = {-4.7, -5.0, -4.5, 5.0};
  for (int lane = 0; lane < 4; ++lane) {
    const ThrustAngles a = thrust_angles(loads.view(), lane);
    EXPECT_NEAR(a.pitch_rad, line_pitch[lane] * kDeg, kAngleTol_rad) << lane;
    EXPECT_NEAR(a.yaw_rad, line_yaw[lane] * kDeg, kAngleTol_rad) << lane;
  }
  // Within the limit the bias shifts the steady thrust direction by exactly the bias.
  engines.set_command(1, 3, true, 1.0, 2.0 * kDeg, 1.5 * kDeg);
  engines.set_command(0, 3, true, 1.0, 2.0 * kDeg, 1.5 * kDeg);
  run_for(engines, kSettle_s, 0.01);
  loads.zero();
  engines.add_loads(Cg(engines.n_padded(), 20.0).arrays(), loads.view());
  const ThrustAngles nominal = thrust_angles(loads.view(), 0), biased = thrust_angles(loads.view(), 1);
  EXPECT_NEAR(nominal.pitch_rad, 2.0 * kDeg, kAngleTol_rad);
  EXPECT_NEAR(nominal.yaw_rad, 1.5 * kDeg, kAngleTol_rad);
  EXPECT_NEAR(biased.pitch_rad - nominal.pitch_rad, 1.0 * kDeg, kAngleTol_rad);
  EXPECT_NEAR(biased.yaw_rad - nominal.yaw_rad, -0.5 * kDeg, kAngleTol_rad);
}

// Time at which a first-order step response, sampled every dt, first reaches 1 - 1/e of the step,
// found by linear interpolation between samples (error O(dt^2 / tau) of the exponential's curvature).
template <class Sample>
double time_to_63_percent(Sample sample, double y0, double step, double dt, int n_steps) {
  const double level = y0 + step * (1.0 - std::exp(-1.0));
  double previous = y0;
  for (int k = 1; k <= n_steps; ++k) {
    const double y = sample();
    if ((y - level) * step >= 0.0) return (k - 1 + (level - previous) / (y - previous)) * dt;
    previous = y;
  }
  return -1.0;
}

TEST(EngineCluster, DoubledTimeConstantScaleDoublesTheTimeTo63PercentOfThrottleAndGimbalLags) {
  // Steps below rate * tau (throttle 0.05 < 1/s * 0.1 s; gimbal 0.5 deg < 15 deg/s * 0.05 s), so
  // both lags are linear: y = y0 + dy (1 - exp(-t / (scale tau))), 63 % at t = scale tau.
  EngineCluster engines(nine_engines(), 2);
  const EngineConfig& c = engines.config().engine;
  engines.throttle_time_constant_scale()[1] = 2.0;
  engines.gimbal_time_constant_scale()[1] = 2.0;
  const double d_thr = 0.05, d_gim = 0.5 * kDeg;
  for (int lane = 0; lane < 2; ++lane) engines.set_command(lane, 0, true, c.throttle_min + d_thr, d_gim, -d_gim);
  const double dt = 0.001;
  std::vector<double> thr0, thr1, gim0, gim1;
  for (int k = 1; k <= 1000; ++k) {
    engines.advance(dt);
    const double t = k * dt;
    for (int lane = 0; lane < 2; ++lane) {
      const double scale = lane == 0 ? 1.0 : 2.0;
      EXPECT_NEAR(engines.throttle(0)[lane],
                  c.throttle_min + d_thr * (1.0 - std::exp(-t / (scale * c.throttle_time_constant_s))), kLagTol);
      EXPECT_NEAR(engines.gimbal_pitch_rad(0)[lane], d_gim * (1.0 - std::exp(-t / (scale * c.gimbal_time_constant_s))),
                  kLagTol);
      EXPECT_NEAR(engines.gimbal_yaw_rad(0)[lane], -d_gim * (1.0 - std::exp(-t / (scale * c.gimbal_time_constant_s))),
                  kLagTol);
    }
    thr0.push_back(engines.throttle(0)[0]);
    thr1.push_back(engines.throttle(0)[1]);
    gim0.push_back(engines.gimbal_pitch_rad(0)[0]);
    gim1.push_back(engines.gimbal_pitch_rad(0)[1]);
  }
  auto t63 = [&](const std::vector<double>& v, double y0, double step) {
    std::size_t k = 0;
    return time_to_63_percent([&] { return v[k++]; }, y0, step, dt, static_cast<int>(v.size()));
  };
  // Interpolation error (dt/tau)^2 / 8 tau ~ 5e-6 s for the 0.05 s gimbal lag: 1e-5 s tolerance.
  const double t_thr0 = t63(thr0, c.throttle_min, d_thr), t_thr1 = t63(thr1, c.throttle_min, d_thr);
  const double t_gim0 = t63(gim0, 0.0, d_gim), t_gim1 = t63(gim1, 0.0, d_gim);
  EXPECT_NEAR(t_thr0, c.throttle_time_constant_s, 1e-5);
  EXPECT_NEAR(t_thr1, 2.0 * c.throttle_time_constant_s, 1e-5);
  EXPECT_NEAR(t_gim0, c.gimbal_time_constant_s, 1e-5);
  EXPECT_NEAR(t_gim1, 2.0 * c.gimbal_time_constant_s, 1e-5);
  EXPECT_NEAR(t_thr1 / t_thr0, 2.0, 2e-4);
  EXPECT_NEAR(t_gim1 / t_gim0, 2.0, 4e-4);
}

TEST(EngineCluster, TimeConstantScaleAlsoMovesTheEndOfTheRateLimitedRamp) {
  // Gimbal step u = 4 deg with tau' = 2 tau: ramps at r until u - y = r tau' at t1 = (u - r tau') / r.
  EngineCluster engines(nine_engines(), 1);
  const EngineConfig& c = engines.config().engine;
  engines.gimbal_time_constant_scale()[0] = 2.0;
  const double u = 4.0 * kDeg, r = c.gimbal_rate_max_radps, tau = 2.0 * c.gimbal_time_constant_s;
  engines.set_command(0, 3, true, 1.0, u, 0.0);
  const double t1 = (u - r * tau) / r;
  const double dt = 0.005;
  for (int k = 1; k <= 160; ++k) {
    engines.advance(dt);
    const double t = k * dt;
    EXPECT_NEAR(engines.gimbal_pitch_rad(3)[0], t < t1 ? r * t : u - r * tau * std::exp(-(t - t1) / tau), kLagTol) << t;
  }
}

TEST(EngineCluster, DefaultActuatorDispersionsChangeNoBitAndDispersedLanesStayInTheirLane) {
  // Lane 5 gets every actuator dispersion; lane 6 gets them set explicitly to the defaults
  // (bias 0, scales 1). Every other lane and lane 6 must equal an untouched cluster bit for bit.
  constexpr int kLanes = 12;
  auto run = [](bool disperse) {
    EngineCluster engines(nine_engines(), kLanes);
    for (int lane = 0; lane < kLanes; ++lane)
      for (int e = 0; e < 9; ++e) engines.set_command(lane, e, true, 0.45 + 0.04 * lane, 0.012 * e - 0.05, -0.004 * lane);
    if (disperse) {
      engines.throttle_time_constant_scale()[5] = 1.3;
      engines.gimbal_time_constant_scale()[5] = 0.7;
      for (int e = 0; e < 9; ++e) {
        engines.gimbal_bias_pitch_rad(e)[5] = 0.002 * (e - 4);
        engines.gimbal_bias_yaw_rad(e)[5] = -0.003;
        engines.gimbal_bias_pitch_rad(e)[6] = 0.0;
        engines.gimbal_bias_yaw_rad(e)[6] = 0.0;
      }
      engines.throttle_time_constant_scale()[6] = 1.0;
      engines.gimbal_time_constant_scale()[6] = 1.0;
    }
    Cg cg(engines.n_padded(), 20.0);
    BodyLoads loads(kLanes);
    std::vector<double> out;
    for (int k = 0; k < 60; ++k) {
      engines.advance(0.02);
      loads.zero();
      engines.add_loads(cg.arrays(), loads.view());
      const BatchState& d = loads.data();
      for (int c = 0; c < d.n_states(); ++c)
        for (int lane = 0; lane < kLanes; ++lane) out.push_back(d.at(c, lane));
      for (int e = 0; e < 9; ++e)
        for (int lane = 0; lane < kLanes; ++lane) {
          out.push_back(engines.throttle(e)[lane]);
          out.push_back(engines.gimbal_pitch_rad(e)[lane]);
          out.push_back(engines.gimbal_yaw_rad(e)[lane]);
        }
    }
    return out;
  };
  const std::vector<double> base = run(false), dispersed = run(true);
  ASSERT_EQ(base.size(), dispersed.size());
  // Lane of each entry: loads are 13 x kLanes blocks, then 9 x kLanes x 3 actuator entries per step.
  const std::size_t per_step = 13 * kLanes + 9 * kLanes * 3;
  int differing_in_lane_5 = 0;
  for (std::size_t j = 0; j < base.size(); ++j) {
    const std::size_t in_step = j % per_step;
    const int lane = static_cast<int>(in_step < 13 * kLanes ? in_step % kLanes : (in_step - 13 * kLanes) / 3 % kLanes);
    if (lane == 5) {
      differing_in_lane_5 += base[j] != dispersed[j];
    } else {
      EXPECT_EQ(base[j], dispersed[j]) << "entry " << j << " lane " << lane;  // bitwise
    }
  }
  EXPECT_GT(differing_in_lane_5, 0);
}

TEST(EngineCluster, SettledLagsTakeTheirDecayFromTheCacheOnlyForTheSameStepAndScales) {
  // A lag call where no lane is on its rate limit takes exp(-dt / tau) from a cache (session 19).
  // Cluster `alone` has only such lanes; cluster `with_ramp` has the same lanes and one more (lane 2)
  // kept on its rate limits, so that every call computes its exp afresh. Lanes 0 and 1 must agree
  // bit for bit in both, also after a time-constant scale changes through its pointer and the step
  // changes (a stale cache entry would differ).
  auto run = [](bool ramp) {
    EngineCluster engines(nine_engines(), ramp ? 3 : 2);
    const EngineConfig& c = engines.config().engine;
    for (int lane = 0; lane < 2; ++lane)
      for (int e = 0; e < 9; ++e)
        engines.set_command(lane, e, true, c.throttle_min + 0.03 * (lane + 1), 0.2 * kDeg * (e - 4), -0.3 * kDeg * lane);
    std::vector<double> out;
    for (int k = 0; k < 40; ++k) {
      if (ramp && k % 4 == 0) {  // full slews back and forth: on the rate limits throughout
        const bool up = (k / 4) % 2 == 0;
        for (int e = 0; e < 9; ++e)
          engines.set_command(2, e, true, up ? c.throttle_max : c.throttle_min, up ? c.gimbal_max_rad : -c.gimbal_max_rad,
                              up ? -c.gimbal_max_rad : c.gimbal_max_rad);
      }
      if (k == 10) {
        engines.throttle_time_constant_scale()[1] = 1.5;
        engines.gimbal_time_constant_scale()[0] = 0.8;
      }
      if (k == 20) {  // new commands, within the linear range
        for (int lane = 0; lane < 2; ++lane)
          for (int e = 0; e < 9; ++e) engines.set_command(lane, e, true, c.throttle_min + 0.05, 0.1 * kDeg, 0.1 * kDeg * e);
      }
      engines.advance(k < 30 ? 0.02 : 0.04);
      for (int e = 0; e < 9; ++e)
        for (int lane = 0; lane < 2; ++lane) {
          out.push_back(engines.throttle(e)[lane]);
          out.push_back(engines.gimbal_pitch_rad(e)[lane]);
          out.push_back(engines.gimbal_yaw_rad(e)[lane]);
        }
    }
    return out;
  };
  const std::vector<double> alone = run(false), with_ramp = run(true);
  ASSERT_EQ(alone.size(), with_ramp.size());
  for (std::size_t j = 0; j < alone.size(); ++j)
    ASSERT_EQ(std::bit_cast<std::uint64_t>(alone[j]), std::bit_cast<std::uint64_t>(with_ramp[j])) << "entry " << j;
}

TEST(EngineCluster, FillPaddingCopiesTheActuatorDispersions) {
  EngineCluster engines(nine_engines(), 3);
  ASSERT_GT(engines.n_padded(), 3);
  engines.throttle_time_constant_scale()[1] = 1.5;
  engines.gimbal_time_constant_scale()[1] = 0.5;
  engines.gimbal_bias_pitch_rad(2)[1] = 0.01;
  engines.fill_padding_from(1);
  for (int i = 3; i < engines.n_padded(); ++i) {
    EXPECT_EQ(engines.throttle_time_constant_scale()[i], 1.5);
    EXPECT_EQ(engines.gimbal_time_constant_scale()[i], 0.5);
    EXPECT_EQ(engines.gimbal_bias_pitch_rad(2)[i], 0.01);
  }
  EXPECT_EQ(engines.throttle_time_constant_scale()[0], 1.0);
}

// Coupling with the equations of motion: the booster at liftoff on a non-rotating spherical Earth,
// body x radially up, all nine engines at full thrust. The rigid-body derivative must give the
// sea-level thrust (vacuum part minus p_a times the pressure area) over the mass minus gravity,
// the engines' flow as dm/dt, and a positive pitch rate derivative for a positive pitch gimbal.
TEST(EngineCluster, DrivesTheRigidBodyDerivativeWithSeaLevelThrustAndGimbalMoments) {
  RigidBodyModel model;
  model.earth.shape = EarthShape::sphere;
  model.earth.rotating = false;
  model.gravity = GravityField::wgs84(GravityModel::point_mass);
  model.atmosphere = true;
  model.mass.mass_kg = 433100.0;
  model.mass.inertia_kgm2 = Eigen::Matrix3d::Identity() * 1e7;
  RigidBodyDynamics dyn(model, 1);

  MassModelConfig mc;
  mc.shell_mass_kg = 14600;
  mc.shell_length_m = 41;
  mc.shell_radius_m = 1.83;
  mc.thrust_structure_mass_kg = 2770;
  mc.thrust_structure_x_m = 2.8;
  mc.engine_mass_kg = 470;
  for (const Eigen::Vector3d& g : nine_engines().p_BoGimbal_B_m) mc.p_BoEngineCm_B_m.push_back(g - Eigen::Vector3d(0.7, 0, 0));
  mc.rp1 = TankConfig{3.0, 1.83, 14.3, 820.0, 122351.2};
  mc.lox = TankConfig{17.5, 1.83, 23.0, 1200.0, 288748.8};
  mc.p_BoRcsTank_B_m = Eigen::Vector3d(38, 0, 0);
  MassModel mass(mc, 1, 400.0);

  EngineCluster engines(nine_engines(), 1);
  const double d = 1.0 * kDeg;
  for (int e = 0; e < 9; ++e) engines.set_command(0, e, true, 1.0, d, 0.0);
  run_for(engines, kSettle_s, 0.01);

  const int np = engines.n_padded();
  for (int i = 0; i < np; ++i) {
    dyn.mass_ref_kg()[i] = mass.mass_kg()[i];
    for (int a = 0; a < 3; ++a) dyn.cg_B_m(a)[i] = mass.cg_B_m(a)[i];
    for (int c = 0; c < 6; ++c) {
      dyn.inertia_ref_kgm2(c)[i] = mass.inertia_kgm2(c)[i];
      dyn.dinertia_dmass_m2(c)[i] = mass.dinertia_dmass_m2(c)[i];
    }
  }
  BodyLoadsView view;
  for (int a = 0; a < 3; ++a) {
    view.force_B_n[a] = dyn.external_force_B_n(a);
    view.moment_B_nm[a] = dyn.external_moment_B_nm(a);
    view.pressure_area_B_m2[a] = dyn.pressure_area_B_m2(a);
    view.pressure_moment_B_m3[a] = dyn.pressure_moment_B_m3(a);
  }
  view.mass_flow_out_kgps = dyn.mass_flow_out_kgps();
  view.n = np;
  engines.add_loads(mass.cg_arrays(), view);

  BatchState x(1, kNumRigidStates), dx(1, kNumRigidStates);
  const double r_m = model.earth.sphere_radius_m;
  x.at(kPx, 0) = r_m;  // on the sphere, altitude 0: US76 sea-level pressure
  x.at(kQw, 0) = 1.0;  // q_EB = identity: x_B along +x_E, radially up
  x.at(kMass, 0) = mass.mass_kg()[0];
  x.fill_padding_from(0);
  dyn.derivative(0.0, x.view(), dx.view());

  const double m = mass.mass_kg()[0];
  const double thrust_sl = 9 * kSeaLevelThrust_n;
  const double g = model.gravity.gm_m3ps2 / (r_m * r_m);
  // Small gimbal: axial thrust cos(1 deg), lateral sin(1 deg) along +z_B = +z_E.
  constexpr double kAccelTol_mps2 = 1e-9;  // the same sums in a different order
  EXPECT_NEAR(dx.at(kVx, 0), thrust_sl * std::cos(d) / m - g, kAccelTol_mps2);
  EXPECT_NEAR(dx.at(kVz, 0), thrust_sl * std::sin(d) / m, kAccelTol_mps2);
  EXPECT_NEAR(dx.at(kMass, 0), -9 * 273.6, 1e-9);
  // Positive pitch gimbal: positive pitch acceleration, (x_cg - x_gimbal) T_sl sin(d) / I_yy.
  const double arm = mass.cg_B_m(0)[0] - 2.5;
  EXPECT_GT(dx.at(kWy, 0), 0.0);
  EXPECT_NEAR(dx.at(kWy, 0), arm * thrust_sl * std::sin(d) / mass.inertia_kgm2(kIyy)[0], 1e-12);
}

}  // namespace
}  // namespace touchdown::core
