// Landing-burn guidance and ignition predictor (core/landing_guidance.h): unit checks against the
// closed-form law, saturation/priority/terminal/glide-slope behaviour, rejection of bad config,
// and closed-loop landings of a point-mass booster over a spread of initial states.
#include "core/landing_guidance.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "common/error.h"
#include "core/atmosphere.h"
#include "core/descent_guidance.h"

namespace touchdown::core::gnc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kG_mps2 = 9.80665;  // standard gravity (CGPM 1901)

// Merlin-like centre engine at sea level and full throttle (booster_parameters.md: mdot 273.6 kg/s,
// v_e 3000 m/s; 845 kN sea-level thrust as in the issue brief).
constexpr double kThrustSeaLevel_n = 845e3;
constexpr double kMassFlowMax_kgps = 273.6;
// Base-first drag: CA(alpha = 180 deg) = -0.90 at low Mach (docs/aero_synth.md section 3) on the
// 10.5209 m^2 reference area (booster_parameters.md).
constexpr double kDragArea_m2 = 0.90 * 10.5209;

// Landing tolerances of issue 4 ("What it must achieve").
constexpr double kMissTol_m = 2.0;
constexpr double kVerticalSpeedTol_mps = 1.5;
constexpr double kHorizontalSpeedTol_mps = 0.5;
constexpr double kTiltTol_deg = 2.0;

// ---------------------------------------------------------------------------------------------
// Point-mass booster simulation used by the closed-loop tests.
// 3-DOF flat Earth, constant g, mass depletion mdot = throttle * mdot_max, optional drag
// -0.5 rho(h) CdA |v| v with the US76 density (core/atmosphere.h, a different model from the
// predictor's troposphere law). Thrust = throttle * T_max along the actual thrust direction;
// throttle and direction follow the commands with a first-order lag (exact over a step), the
// direction is clipped to the plant tilt limit. RK4 at dt with the thrust held over a step.
// Guidance and predictor run at a fixed rate with zero-order hold.
// ---------------------------------------------------------------------------------------------
struct SimSetup {
  Eigen::Vector3d p0_PBcm_G_m{0.0, 0.0, -2000.0};
  Eigen::Vector3d v0_EBcm_G_mps{0.0, 0.0, 200.0};
  double mass0_kg = 30e3;
  bool drag = false;
  bool ignite_at_start = false;  // skip the predictor (too-late / infeasible cases)
  double dt_s = 0.002;
  double guidance_period_s = 0.1;  // 10 Hz, the slowest rate issue 4 allows
  double lag_s = 0.1;
  double plant_tilt_limit_rad = 20.0 * kDeg;
  double max_time_s = 200.0;
  double cone_check_rad = 45.0 * kDeg;  // glide-slope cone the excess is measured against
  bool grid_fins = false;               // coast steered by descent_guidance (lateral acceleration, 0.3 s lag)
  DescentGuidanceConfig descent{};
  LandingGuidanceConfig guidance{};
  IgnitionPredictorConfig predictor{};
};

struct SimResult {
  bool touched_down = false;
  double t_touchdown_s = 0.0;
  double miss_m = 0.0;
  double v_vertical_mps = 0.0;  // downward speed at contact
  double v_horizontal_mps = 0.0;
  double tilt_deg = 0.0;  // actual thrust axis from vertical at contact
  bool ignited = false;
  double t_ignition_s = 0.0;
  double h_ignition_m = 0.0;
  double predicted_throttle = 0.0;         // predictor's throttle_now at the ignition step
  double predicted_t_ignition_s = 0.0;     // predictor's time_to_ignition_s at t = 0
  std::uint32_t predictor_flags_at_start = 0;
  std::uint32_t predictor_flags_at_ignition = 0;
  double min_throttle_cmd = 1e9, max_throttle_cmd = -1e9;
  double min_early_throttle = 1e9, max_early_throttle = -1e9;  // first kEarlyWindow_s of the burn
  double max_tilt_cmd_rad = 0.0;
  double max_cone_excess_m = -1e9;  // largest r - h cot(glide slope) seen after ignition
  std::uint32_t guidance_flags_or = 0;
  double propellant_used_kg = 0.0;
};

constexpr double kEarlyWindow_s = 2.0;

struct PlantState {
  Eigen::Vector3d p, v;
  double m;
};

Eigen::Vector3d drag_accel(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double m, bool drag) {
  if (!drag) return Eigen::Vector3d::Zero();
  const double rho = us76(std::max(-p.z(), 0.0)).density_kgpm3;
  return -0.5 * rho * kDragArea_m2 * v.norm() * v / m;
}

SimResult simulate(const SimSetup& setup) {
  SimResult res;
  PlantState x{setup.p0_PBcm_G_m, setup.v0_EBcm_G_mps, setup.mass0_kg};
  bool engine_on = false;
  double throttle_act = 0.0, throttle_cmd = 0.0;
  Eigen::Vector3d u_act(0.0, 0.0, -1.0), u_cmd(0.0, 0.0, -1.0);
  Eigen::Vector3d a_fin_act = Eigen::Vector3d::Zero(), a_fin_cmd = Eigen::Vector3d::Zero();
  const double alpha_fin = 1.0 - std::exp(-setup.dt_s / 0.3);
  const int guidance_every = static_cast<int>(std::lround(setup.guidance_period_s / setup.dt_s));
  const double alpha = 1.0 - std::exp(-setup.dt_s / setup.lag_s);
  const double g = setup.guidance.gravity_mps2;
  const Eigen::Vector3d g_G(0.0, 0.0, g);
  const int n_steps = static_cast<int>(setup.max_time_s / setup.dt_s);
  for (int step = 0; step < n_steps; ++step) {
    const double t = step * setup.dt_s;
    if (step % guidance_every == 0) {
      if (!engine_on) {
        const IgnitionPrediction pr = predict_ignition_one(setup.predictor, x.p, x.v, x.m, kThrustSeaLevel_n,
                                                           kMassFlowMax_kgps);
        if (step == 0) {
          res.predicted_t_ignition_s = pr.time_to_ignition_s;
          res.predictor_flags_at_start = pr.flags;
        }
        if (setup.grid_fins) {
          double aN = 0.0, aE = 0.0, miss = 0.0, tign = 0.0;
          std::uint32_t fl = 0;
          DescentGuidanceInput din;
          const double thrust = kThrustSeaLevel_n, flow = kMassFlowMax_kgps;
          din.p_PBcm_G_m = {&x.p.x(), &x.p.y(), &x.p.z()};
          din.v_EBcm_G_mps = {&x.v.x(), &x.v.y(), &x.v.z()};
          din.mass_kg = &x.m;
          din.thrust_max_n = &thrust;
          din.mass_flow_max_kgps = &flow;
          din.n = 1;
          descent_guidance(setup.descent, setup.predictor, din, {{&aN, &aE}, &miss, &tign, &fl});
          a_fin_cmd = Eigen::Vector3d(aN, aE, 0.0);
        }
        if (setup.ignite_at_start || (pr.flags & ignition_flag::kIgniteNow) != 0) {
          engine_on = true;
          res.ignited = true;
          res.t_ignition_s = t;
          res.h_ignition_m = -x.p.z();
          res.predicted_throttle = pr.throttle_now;
          res.predictor_flags_at_ignition = pr.flags;
        }
      }
      if (engine_on) {
        const LandingCommand cmd = landing_guidance_one(setup.guidance, x.p, x.v, drag_accel(x.p, x.v, x.m, setup.drag),
                                                        x.m, kThrustSeaLevel_n);
        throttle_cmd = cmd.throttle;
        u_cmd = cmd.u_thrust_G;
        res.min_throttle_cmd = std::min(res.min_throttle_cmd, cmd.throttle);
        res.max_throttle_cmd = std::max(res.max_throttle_cmd, cmd.throttle);
        if (t - res.t_ignition_s <= kEarlyWindow_s) {
          res.min_early_throttle = std::min(res.min_early_throttle, cmd.throttle);
          res.max_early_throttle = std::max(res.max_early_throttle, cmd.throttle);
        }
        res.max_tilt_cmd_rad = std::max(res.max_tilt_cmd_rad, std::acos(std::clamp(-cmd.u_thrust_G.z(), -1.0, 1.0)));
        res.guidance_flags_or |= cmd.flags;
      }
    }
    // Actuators (exact first-order lag over the step), then the plant tilt limit.
    if (engine_on) {
      throttle_act += alpha * (throttle_cmd - throttle_act);
      u_act = (u_act + alpha * (u_cmd - u_act)).normalized();
      const double tilt = std::acos(std::clamp(-u_act.z(), -1.0, 1.0));
      if (tilt > setup.plant_tilt_limit_rad) {
        Eigen::Vector2d lat(u_act.x(), u_act.y());
        lat = lat.normalized() * std::sin(setup.plant_tilt_limit_rad);
        u_act = Eigen::Vector3d(lat.x(), lat.y(), -std::cos(setup.plant_tilt_limit_rad));
      }
    }
    a_fin_act += alpha_fin * ((engine_on ? Eigen::Vector3d::Zero() : a_fin_cmd) - a_fin_act);
    const Eigen::Vector3d a_fin = a_fin_act;
    const double thrust_n = engine_on ? throttle_act * kThrustSeaLevel_n : 0.0;
    const double mdot = engine_on ? throttle_act * kMassFlowMax_kgps : 0.0;
    auto deriv = [&](const PlantState& s) {
      PlantState d;
      d.p = s.v;
      d.v = g_G + thrust_n / s.m * u_act + drag_accel(s.p, s.v, s.m, setup.drag) + a_fin;
      d.m = -mdot;
      return d;
    };
    auto add = [](const PlantState& a, const PlantState& b, double h) {
      return PlantState{a.p + h * b.p, a.v + h * b.v, a.m + h * b.m};
    };
    const double dt = setup.dt_s;
    const PlantState k1 = deriv(x);
    const PlantState k2 = deriv(add(x, k1, 0.5 * dt));
    const PlantState k3 = deriv(add(x, k2, 0.5 * dt));
    const PlantState k4 = deriv(add(x, k3, dt));
    PlantState xn{x.p + dt / 6.0 * (k1.p + 2.0 * k2.p + 2.0 * k3.p + k4.p),
                  x.v + dt / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
                  x.m + dt / 6.0 * (k1.m + 2.0 * k2.m + 2.0 * k3.m + k4.m)};
    if (engine_on) {
      const double r = std::hypot(xn.p.x(), xn.p.y());
      res.max_cone_excess_m =
          std::max(res.max_cone_excess_m, r + xn.p.z() / std::tan(setup.cone_check_rad));
    }
    if (xn.p.z() >= 0.0) {  // contact: linear interpolation inside the step (error O(dt^2 a))
      const double f = x.p.z() / (x.p.z() - xn.p.z());
      const Eigen::Vector3d p_c = x.p + f * (xn.p - x.p);
      const Eigen::Vector3d v_c = x.v + f * (xn.v - x.v);
      res.touched_down = true;
      res.t_touchdown_s = t + f * dt;
      res.miss_m = std::hypot(p_c.x(), p_c.y());
      res.v_vertical_mps = v_c.z();
      res.v_horizontal_mps = std::hypot(v_c.x(), v_c.y());
      res.tilt_deg = std::acos(std::clamp(-u_act.z(), -1.0, 1.0)) / kDeg;
      res.propellant_used_kg = setup.mass0_kg - xn.m;
      return res;
    }
    x = xn;
  }
  return res;
}

bool soft(const SimResult& r) {
  return r.touched_down && r.miss_m <= kMissTol_m && std::abs(r.v_vertical_mps) <= kVerticalSpeedTol_mps &&
         r.v_horizontal_mps <= kHorizontalSpeedTol_mps && r.tilt_deg <= kTiltTol_deg;
}

// Halton low-discrepancy point (radical inverse in a prime base): a deterministic, even spread.
double halton(int index, int base) {
  double f = 1.0, r = 0.0;
  for (int i = index; i > 0; i /= base) {
    f /= base;
    r += f * (i % base);
  }
  return r;
}

// Initial state i of the issue-4 spread: height 1.5-3 km, downward speed 150-300 m/s, horizontal
// offset up to 300 m (uniform in a disc), horizontal speed up to 30 m/s (any direction), mass 25-35 t.
SimSetup spread_case(int i, bool drag) {
  SimSetup s;
  const int k = i + 1;  // skip the Halton origin
  const double h = 1500.0 + 1500.0 * halton(k, 2);
  const double vd = 150.0 + 150.0 * halton(k, 3);
  const double r = 300.0 * std::sqrt(halton(k, 5));
  const double az = 2.0 * kPi * halton(k, 7);
  const double vh = 30.0 * std::sqrt(halton(k, 11));
  const double az_v = 2.0 * kPi * halton(k, 13);
  s.p0_PBcm_G_m = Eigen::Vector3d(r * std::cos(az), r * std::sin(az), -h);
  s.v0_EBcm_G_mps = Eigen::Vector3d(vh * std::cos(az_v), vh * std::sin(az_v), vd);
  s.mass0_kg = 25e3 + 10e3 * halton(k, 17);
  s.drag = drag;
  s.predictor.drag_area_m2 = drag ? kDragArea_m2 : 0.0;
  return s;
}

LandingGuidanceConfig default_guidance() { return LandingGuidanceConfig{}; }

// ---------------------------------------------------------------------------------------------
// Unit checks of the law
// ---------------------------------------------------------------------------------------------

// Tolerance for closed-form comparisons: a few ulp of O(10) m/s^2 quantities.
constexpr double kAlgebraTol = 1e-12;

TEST(LandingGuidance, PercussionPointDoesNotMoveUnderAGimbalForce) {
  // The booster near touchdown: I = 4.0e6 kg m^2, m = 28 t, gimbal 11.8 m behind the CG. A lateral
  // force F at the gimbal gives the CG F / m and the body F L / I; the point d ahead of the CG
  // moves at F / m - (F L / I) d, zero at the centre of percussion (rigid-body kinematics).
  const double inertia = 4.0e6, mass = 28000.0, arm = 11.8, force = 5000.0;
  const double d = gnc::percussion_distance_m(inertia, mass, arm);
  EXPECT_NEAR(d, 12.106537530266344, 1e-9);
  const double a_cg = force / mass, alpha = force * arm / inertia;
  EXPECT_NEAR(a_cg - alpha * d, 0.0, 1e-12 * a_cg);
  // Another point, e.g. the CG itself or twice as far, does move (the test can fail).
  EXPECT_GT(std::fabs(a_cg - alpha * 0.5 * d), 0.4 * a_cg);
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_EQ(gnc::percussion_distance_m(bad, mass, arm), 0.0);
    EXPECT_EQ(gnc::percussion_distance_m(inertia, bad, arm), 0.0);
    EXPECT_EQ(gnc::percussion_distance_m(inertia, mass, bad), 0.0);
  }
}

TEST(LandingGuidance, VerticalChannelIsTheHoverslamConstantDeceleration) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double h = 1000.0, s = 150.0, m = 30e3;
  const LandingCommand c =
      landing_guidance_one(cfg, {0.0, 0.0, -h}, {0.0, 0.0, s}, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  const double vtd = cfg.touchdown_speed_mps;
  const double a_net = (s * s - vtd * vtd) / (2.0 * h);
  EXPECT_NEAR(c.throttle, m * (kG_mps2 + a_net) / kThrustSeaLevel_n, kAlgebraTol);
  EXPECT_NEAR(c.t_go_s, 2.0 * h / (s + vtd), kAlgebraTol);
  EXPECT_NEAR(c.u_thrust_G.z(), -1.0, kAlgebraTol);
  EXPECT_NEAR(c.tilt_rad, 0.0, 1e-7);  // acos near 1 loses half the digits
  EXPECT_EQ(c.flags & (landing_flag::kThrottleHigh | landing_flag::kThrottleLow), 0u);
}

TEST(LandingGuidance, DragEntersTheVerticalPlanWithHalfWeight) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double h = 1000.0, s = 150.0, m = 30e3, drag_up = 4.0;
  const LandingCommand c0 =
      landing_guidance_one(cfg, {0.0, 0.0, -h}, {0.0, 0.0, s}, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  const LandingCommand c1 =
      landing_guidance_one(cfg, {0.0, 0.0, -h}, {0.0, 0.0, s}, {0.0, 0.0, -drag_up}, m, kThrustSeaLevel_n);
  EXPECT_NEAR((c0.throttle - c1.throttle) * kThrustSeaLevel_n / m, cfg.drag_plan_weight * drag_up, 1e-9);
}

TEST(LandingGuidance, LateralChannelIsZemZevWithLeadTime) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double h = 1000.0, s = 150.0, m = 30e3;
  const Eigen::Vector3d p(40.0, -25.0, -h), v(-3.0, 2.0, s);
  const LandingCommand c = landing_guidance_one(cfg, p, v, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  const double t_lat = c.t_go_s - cfg.lateral_lead_s;
  const Eigen::Vector3d a_G = c.throttle * kThrustSeaLevel_n / m * c.u_thrust_G;
  // ZEM/ZEV law (Ebrahimi et al. 2008; Guo, Hawkins & Wie 2013) with r_f = v_f = 0 and no lateral gravity: a = -6 r/t^2 - 4 v/t.
  EXPECT_NEAR(a_G.x(), -6.0 * p.x() / (t_lat * t_lat) - 4.0 * v.x() / t_lat, 1e-9);
  EXPECT_NEAR(a_G.y(), -6.0 * p.y() / (t_lat * t_lat) - 4.0 * v.y() / t_lat, 1e-9);
  EXPECT_EQ(c.flags & landing_flag::kTiltLimited, 0u);
}

TEST(LandingGuidance, BrakingBudgetCapsTheSpeedCommandTowardThePad) {
  LandingGuidanceConfig cfg = default_guidance();
  cfg.lateral_lead_s = 0.0;
  cfg.lateral_brake_mps2 = 2.0;
  cfg.lateral_brake_lag_s = 1.0;
  const double h = 200.0, s = 50.0, m = 30e3;
  const auto lateral = [&](const LandingGuidanceConfig& c, const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
    const LandingCommand out = landing_guidance_one(c, p, v, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
    return std::pair<Eigen::Vector3d, double>(out.throttle * kThrustSeaLevel_n / m * out.u_thrust_G, out.t_go_s);
  };
  // 80 m from the pad at t_go = 7.9 s: the ZEM/ZEV speed command 1.5 r / t_lat = 15.2 m/s exceeds
  // the budget 2 m/s^2 x (t_go - 1 s) = 13.8 m/s, so the law is a = k_v (v_cap r_hat_to_pad - v).
  const Eigen::Vector3d p(0.0, -80.0, -h), v(0.0, 9.0, s);
  const auto [a, t_go] = lateral(cfg, p, v);
  const double k_v = 4.0 / t_go;
  const double v_cap = cfg.lateral_brake_mps2 * (t_go - cfg.lateral_brake_lag_s);
  ASSERT_LT(v_cap, 1.5 * 80.0 / t_go);  // the cap binds
  EXPECT_NEAR(a.y(), k_v * (v_cap - v.y()), 1e-9);
  EXPECT_NEAR(a.x(), 0.0, 1e-12);
  // Off (budget 0), and on but not binding (near the pad): the ZEM/ZEV law bit for bit.
  LandingGuidanceConfig off = cfg;
  off.lateral_brake_mps2 = 0.0;
  const auto [a_off, t_off] = lateral(off, p, v);
  EXPECT_NEAR(a_off.y(), -6.0 * p.y() / (t_off * t_off) - 4.0 * v.y() / t_off, 1e-9);
  EXPECT_GT(a_off.y(), a.y());  // uncapped, it would accelerate harder toward the pad
  const Eigen::Vector3d p_near(3.0, -4.0, -h), v_near(-0.5, 1.0, s);
  EXPECT_EQ(lateral(cfg, p_near, v_near).first, lateral(off, p_near, v_near).first);
  // Within the lag of touchdown the speed command is zero: pure damping of the lateral velocity,
  // whatever the distance (tilt schedule and glide slope out of the way for this check).
  LandingGuidanceConfig low = cfg;
  low.terminal_altitude_m = 0.0;
  low.blend_altitude_m = 1.0;
  low.glide_slope_rad = 0.0;
  const Eigen::Vector3d p_low(0.0, -30.0, -4.0), v_low(0.0, 2.0, 8.0);
  const auto [a_low, t_low] = lateral(low, p_low, v_low);
  ASSERT_LT(t_low, low.lateral_brake_lag_s);
  EXPECT_NEAR(a_low.y(), -4.0 / std::max(t_low, low.lateral_min_tgo_s) * v_low.y(), 1e-9);
}

TEST(LandingGuidance, TiltSaturationKeepsTheVerticalChannel) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double h = 1000.0, s = 150.0, m = 30e3;
  const Eigen::Vector3d p(3000.0, 0.0, -h), v(0.0, 0.0, s);  // far divert: needs > 15 deg
  const LandingCommand c = landing_guidance_one(cfg, p, v, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  const LandingCommand c_vert =
      landing_guidance_one(cfg, {0.0, 0.0, -h}, v, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  EXPECT_NE(c.flags & landing_flag::kTiltLimited, 0u);
  EXPECT_NEAR(c.tilt_rad, cfg.tilt_max_rad, 1e-12);
  // Vertical thrust acceleration unchanged by the lateral demand (vertical priority).
  const double up = -c.throttle * c.u_thrust_G.z(), up_vert = -c_vert.throttle * c_vert.u_thrust_G.z();
  EXPECT_NEAR(up, up_vert, 1e-12);
  EXPECT_LT(c.u_thrust_G.x(), 0.0);  // divert toward the pad (north offset -> south thrust)
}

TEST(LandingGuidance, ThrottleSaturatesAndFlagsBothWays) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double m = 30e3;
  // Too fast for the height: needs a_net = 300^2/(2*500) = 90 m/s^2 > T/m.
  const LandingCommand hi =
      landing_guidance_one(cfg, {0.0, 0.0, -500.0}, {0.0, 0.0, 300.0}, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  EXPECT_DOUBLE_EQ(hi.throttle, cfg.throttle_max);
  EXPECT_NE(hi.flags & landing_flag::kThrottleHigh, 0u);
  // Slow and high (ignited too early): needs less than minimum thrust; the booster would stop above the pad.
  const LandingCommand lo =
      landing_guidance_one(cfg, {0.0, 0.0, -2000.0}, {0.0, 0.0, 20.0}, Eigen::Vector3d::Zero(), 25e3, kThrustSeaLevel_n);
  EXPECT_DOUBLE_EQ(lo.throttle, cfg.throttle_min);
  EXPECT_NE(lo.flags & landing_flag::kThrottleLow, 0u);
  // Ascending: no solution, least thrust, flagged.
  const LandingCommand up =
      landing_guidance_one(cfg, {0.0, 0.0, -50.0}, {0.0, 0.0, -2.0}, Eigen::Vector3d::Zero(), m, kThrustSeaLevel_n);
  EXPECT_DOUBLE_EQ(up.throttle, cfg.throttle_min);
  EXPECT_NE(up.flags & landing_flag::kNotDescending, 0u);
}

TEST(LandingGuidance, TiltLimitShrinksToTerminalValueNearTheGround) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double m = 28e3;
  for (double h : {1.0, 5.0, cfg.terminal_altitude_m}) {
    const LandingCommand c = landing_guidance_one(cfg, {30.0, 0.0, -h}, {0.0, 5.0, 3.0}, Eigen::Vector3d::Zero(), m,
                                                  kThrustSeaLevel_n);
    EXPECT_LE(c.tilt_rad, cfg.tilt_terminal_rad + 1e-12) << "h = " << h;
    EXPECT_NE(c.flags & landing_flag::kTerminal, 0u);
  }
  const double h_mid = 0.5 * (cfg.terminal_altitude_m + cfg.blend_altitude_m);
  const LandingCommand mid = landing_guidance_one(cfg, {300.0, 0.0, -h_mid}, {0.0, 0.0, 10.0}, Eigen::Vector3d::Zero(),
                                                  m, kThrustSeaLevel_n);
  const double tan_mid = 0.5 * (std::tan(cfg.tilt_terminal_rad) + std::tan(cfg.tilt_max_rad));
  EXPECT_NEAR(std::tan(mid.tilt_rad), tan_mid, 1e-9);
}

TEST(LandingGuidance, DivertOnlyScheduleLeansIntoASteadyDisturbanceNearTheGround) {
  // 3 m above the touchdown point (sinking at 6 m/s: throttle above its minimum), over it and at
  // rest horizontally, with a 0.5 m/s^2 cross wind pushing west: the terminal tilt limit (1 deg)
  // alone cannot cancel it (a_up tan 1 deg ~ 0.27 m/s^2).
  LandingGuidanceConfig cfg = default_guidance();
  const double m = 28e3;
  const Eigen::Vector3d wind(0.0, -0.5, 0.0);
  const LandingCommand sum = landing_guidance_one(cfg, {0.0, 0.0, -3.0}, {0.0, 0.0, 6.0}, wind, m, kThrustSeaLevel_n);
  EXPECT_LE(sum.tilt_rad, cfg.tilt_terminal_rad + 1e-12);
  cfg.schedule_bounds_divert_only = true;
  const LandingCommand lean = landing_guidance_one(cfg, {0.0, 0.0, -3.0}, {0.0, 0.0, 6.0}, wind, m, kThrustSeaLevel_n);
  const double a_thrust = lean.throttle * kThrustSeaLevel_n / m;
  EXPECT_NEAR(a_thrust * lean.u_thrust_G[1], 0.5, 1e-9);  // the thrust's east component cancels the wind
  EXPECT_NEAR(lean.u_thrust_G[0], 0.0, 1e-12);
  EXPECT_GT(lean.tilt_rad, 1.5 * cfg.tilt_terminal_rad);  // atan(0.5 / 15.7) = 1.8 deg
  EXPECT_LT(lean.tilt_rad, cfg.tilt_max_rad);
  // With a 30 m offset as well, only the divert (the part beyond the cancellation) is held to the
  // terminal limit: lateral = cancellation + at most a_up tan(tilt_terminal) toward the target.
  const LandingCommand both = landing_guidance_one(cfg, {30.0, 0.0, -3.0}, {0.0, 0.0, 6.0}, wind, m, kThrustSeaLevel_n);
  const double a_b = both.throttle * kThrustSeaLevel_n / m;
  const double a_up = -a_b * both.u_thrust_G[2];
  EXPECT_NEAR(a_b * both.u_thrust_G[1], 0.5, 1e-9);
  EXPECT_LT(a_b * both.u_thrust_G[0], 0.0);  // toward the target (north offset: accelerate south)
  EXPECT_LE(-a_b * both.u_thrust_G[0], a_up * std::tan(cfg.tilt_terminal_rad) + 1e-9);
  EXPECT_NE(both.flags & landing_flag::kTiltLimited, 0u);
  // Far above the blend altitude the two settings give the same command.
  LandingGuidanceConfig off = cfg;
  off.schedule_bounds_divert_only = false;
  const LandingCommand hi_on = landing_guidance_one(cfg, {30.0, 10.0, -800.0}, {2.0, 1.0, 80.0}, wind, m, kThrustSeaLevel_n);
  const LandingCommand hi_off = landing_guidance_one(off, {30.0, 10.0, -800.0}, {2.0, 1.0, 80.0}, wind, m, kThrustSeaLevel_n);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(hi_on.u_thrust_G[k], hi_off.u_thrust_G[k], 1e-12);
  EXPECT_NEAR(hi_on.throttle, hi_off.throttle, 1e-12);
}

TEST(LandingGuidance, GlideSlopeClipsOutwardLateralAcceleration) {
  LandingGuidanceConfig cfg = default_guidance();
  cfg.glide_slope_rad = 60.0 * kDeg;
  // On the cone edge (r = h cot 60 deg) and drifting outward: the clip must pull inward.
  // Inside a steep cone (83 deg: r_lim = 122.8 m at h = 1000 m), drifting outward at 10 m/s: the
  // position predicted 2 s ahead leaves the cone unless the outward component is clipped.
  cfg.glide_slope_rad = 83.0 * kDeg;
  const double h = 1000.0, r = 100.0;
  const Eigen::Vector3d v(10.0, 0.0, 60.0);
  const LandingCommand c = landing_guidance_one(cfg, {r, 0.0, -h}, v, Eigen::Vector3d::Zero(), 28e3, kThrustSeaLevel_n);
  LandingGuidanceConfig free = cfg;
  free.glide_slope_rad = 1e-6;  // cone opened to the horizon: no clip
  const LandingCommand c_free =
      landing_guidance_one(free, {r, 0.0, -h}, v, Eigen::Vector3d::Zero(), 28e3, kThrustSeaLevel_n);
  EXPECT_NE(c.flags & landing_flag::kGlideSlopeClipped, 0u);
  EXPECT_EQ(c_free.flags & landing_flag::kGlideSlopeClipped, 0u);
  EXPECT_LT(c.throttle * c.u_thrust_G.x(), c_free.throttle * c_free.u_thrust_G.x());
  EXPECT_EQ(c.flags & landing_flag::kGlideSlopeViolated, 0u);
  const LandingCommand outside =
      landing_guidance_one(cfg, {2.0 * r, 0.0, -h}, {0.0, 0.0, 40.0}, Eigen::Vector3d::Zero(), 28e3, kThrustSeaLevel_n);
  EXPECT_NE(outside.flags & landing_flag::kGlideSlopeViolated, 0u);
}

TEST(LandingGuidance, GlideSlopeZeroIsNoConstraint) {
  LandingGuidanceConfig cfg = default_guidance();
  cfg.glide_slope_rad = 0.0;
  cfg.lateral_brake_mps2 = 3.5;  // the law itself asks for little inward acceleration
  cfg.lateral_brake_lag_s = 1.0;
  EXPECT_NO_THROW(validate(cfg, "glide slope off"));
  LandingGuidanceConfig open = cfg;
  open.glide_slope_rad = 1e-6;  // open to the horizon, but its clip still acts near touchdown
  // 20 m off, 1.6 s before touchdown: within the look-ahead the predicted height is zero (the
  // hoverslam ends there), so any cone demands r + v_r t_go -> 0, a radial acceleration of
  // -2 (r + v_r t) / t^2 = -17 m/s^2; with the constraint off the law keeps its braking command.
  const Eigen::Vector3d p(20.0, 0.0, -3.0), v(1.0, 0.0, 3.0);
  const LandingCommand c_off = landing_guidance_one(cfg, p, v, Eigen::Vector3d::Zero(), 28e3, kThrustSeaLevel_n);
  const LandingCommand c_open = landing_guidance_one(open, p, v, Eigen::Vector3d::Zero(), 28e3, kThrustSeaLevel_n);
  EXPECT_NE(c_open.flags & landing_flag::kGlideSlopeClipped, 0u);
  EXPECT_EQ(c_off.flags & (landing_flag::kGlideSlopeClipped | landing_flag::kGlideSlopeViolated), 0u);
  EXPECT_TRUE(c_off.u_thrust_G.allFinite());
  LandingGuidanceConfig bad = cfg;
  bad.glide_slope_rad = -0.1;
  bad.lateral_brake_mps2 = -1.0;
  bad.lateral_brake_lag_s = std::numeric_limits<double>::infinity();
  try {
    validate(bad, "m.toml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, ::testing::HasSubstr("3 problems"));
    EXPECT_THAT(msg, ::testing::HasSubstr("m.toml.glide_slope_rad = -0.1: must be in [0, pi/2)"));
    EXPECT_THAT(msg, ::testing::HasSubstr("m.toml.lateral_brake_mps2 = -1: must be >= 0 (0: off)"));
    EXPECT_THAT(msg, ::testing::HasSubstr("m.toml.lateral_brake_lag_s = inf: must be >= 0"));
  }
}

TEST(LandingGuidance, InvalidInputGivesNaNAndFlagNotAClampedCommand) {
  const LandingGuidanceConfig cfg = default_guidance();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const LandingCommand c =
      landing_guidance_one(cfg, {0.0, nan, -100.0}, {0.0, 0.0, 50.0}, Eigen::Vector3d::Zero(), 30e3, kThrustSeaLevel_n);
  EXPECT_EQ(c.flags, landing_flag::kInvalidInput);
  EXPECT_TRUE(std::isnan(c.throttle));
  EXPECT_TRUE(std::isnan(c.u_thrust_G.z()));
  const LandingCommand c_mass =
      landing_guidance_one(cfg, {0.0, 0.0, -100.0}, {0.0, 0.0, 50.0}, Eigen::Vector3d::Zero(), 0.0, kThrustSeaLevel_n);
  EXPECT_EQ(c_mass.flags, landing_flag::kInvalidInput);
}

TEST(LandingGuidance, BatchEqualsOneLaneAtATimeBitForBit) {
  const LandingGuidanceConfig cfg = default_guidance();
  constexpr int kN = 37;  // not a multiple of any SIMD width
  std::vector<double> p[3], v[3], e[3], mass(kN), thrust(kN, kThrustSeaLevel_n);
  std::vector<double> u[3], thr(kN), tgo(kN), tilt(kN);
  std::vector<std::uint32_t> flags(kN);
  for (int k = 0; k < 3; ++k) {
    p[k].resize(kN);
    v[k].resize(kN);
    e[k].resize(kN);
    u[k].resize(kN);
  }
  for (int i = 0; i < kN; ++i) {
    p[0][i] = 400.0 * (halton(i + 1, 2) - 0.5);
    p[1][i] = 400.0 * (halton(i + 1, 3) - 0.5);
    p[2][i] = -(5.0 + 2500.0 * halton(i + 1, 5));
    v[0][i] = 40.0 * (halton(i + 1, 7) - 0.5);
    v[1][i] = 40.0 * (halton(i + 1, 11) - 0.5);
    v[2][i] = -5.0 + 300.0 * halton(i + 1, 13);
    e[0][i] = 0.1 * i;
    e[1][i] = -0.05 * i;
    e[2][i] = -0.2 * i;
    mass[i] = 25e3 + 10e3 * halton(i + 1, 17);
  }
  p[1][5] = std::numeric_limits<double>::quiet_NaN();  // one bad lane must not disturb its neighbours
  LandingGuidanceInput in;
  LandingGuidanceOutput out;
  for (int k = 0; k < 3; ++k) {
    in.p_PBcm_G_m[k] = p[k].data();
    in.v_EBcm_G_mps[k] = v[k].data();
    in.a_ext_G_mps2[k] = e[k].data();
    out.u_thrust_G[k] = u[k].data();
  }
  in.mass_kg = mass.data();
  in.thrust_max_n = thrust.data();
  in.n = kN;
  out.throttle = thr.data();
  out.t_go_s = tgo.data();
  out.tilt_rad = tilt.data();
  out.flags = flags.data();
  landing_guidance(cfg, in, out);
  for (int i = 0; i < kN; ++i) {
    const LandingCommand c = landing_guidance_one(cfg, {p[0][i], p[1][i], p[2][i]}, {v[0][i], v[1][i], v[2][i]},
                                                  {e[0][i], e[1][i], e[2][i]}, mass[i], kThrustSeaLevel_n);
    EXPECT_EQ(flags[i], c.flags) << i;
    if (i == 5) {
      EXPECT_EQ(flags[i], landing_flag::kInvalidInput);
      continue;
    }
    EXPECT_EQ(thr[i], c.throttle) << i;
    EXPECT_EQ(tgo[i], c.t_go_s) << i;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(u[k][i], c.u_thrust_G[k]) << i;
    EXPECT_GE(thr[i], cfg.throttle_min);
    EXPECT_LE(thr[i], cfg.throttle_max);
    EXPECT_NEAR(Eigen::Vector3d(u[0][i], u[1][i], u[2][i]).norm(), 1.0, 1e-14);
    EXPECT_LE(tilt[i], cfg.tilt_max_rad + 1e-12);
  }
}

TEST(LandingGuidance, ConfigRejectionListsEveryBadField) {
  LandingGuidanceConfig cfg;
  cfg.throttle_min = -0.2;
  cfg.tilt_max_rad = 2.0;
  cfg.touchdown_speed_mps = 0.0;
  try {
    validate(cfg, "mission.toml: landing_guidance");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, ::testing::HasSubstr("3 problems"));
    EXPECT_THAT(msg, ::testing::HasSubstr("mission.toml: landing_guidance.throttle_min = -0.2: must be in (0, 1]"));
    EXPECT_THAT(msg, ::testing::HasSubstr("landing_guidance.tilt_max_rad = 2: must be in (0, pi/2)"));
    EXPECT_THAT(msg, ::testing::HasSubstr("landing_guidance.touchdown_speed_mps = 0"));
  }
  EXPECT_NO_THROW(validate(LandingGuidanceConfig{}, "defaults"));
  IgnitionPredictorConfig pc;
  pc.throttle_nominal = 0.95;  // above throttle_late
  pc.drag_area_m2 = -1.0;
  try {
    validate(pc, "mission.toml: ignition");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, ::testing::HasSubstr("2 problems"));
    EXPECT_THAT(msg, ::testing::HasSubstr("ignition.throttle_nominal = 0.95: must be in (0, throttle_late]"));
    EXPECT_THAT(msg, ::testing::HasSubstr("ignition.drag_area_m2 = -1: must be >= 0"));
  }
  EXPECT_NO_THROW(validate(IgnitionPredictorConfig{}, "defaults"));
}

// ---------------------------------------------------------------------------------------------
// Predictor
// ---------------------------------------------------------------------------------------------

TEST(IgnitionPredictor, TroposphereDensityMatchesUs76) {
  // Geometric vs geopotential height differ by Z^2/r0 <= 19 m below 11 km: relative density error
  // <= 19 m / 10 km scale ~ 2e-3; at 3 km (landing burns) ~ 1.4e-4.
  constexpr double kRelTol = 2e-3;
  for (double h : {0.0, 1000.0, 3000.0, 6000.0, 10000.0}) {
    EXPECT_NEAR(troposphere_density_kgpm3(h, 1.225, 288.15) / us76(h).density_kgpm3, 1.0, kRelTol) << h;
  }
}

TEST(IgnitionPredictor, VacuumWithoutMassFlowIsTheClosedFormConstantDeceleration) {
  IgnitionPredictorConfig cfg;
  const double h = 1500.0, s = 200.0, m = 30e3;
  const IgnitionPrediction p = predict_ignition_one(cfg, {0.0, 0.0, -h}, {0.0, 0.0, s}, m, kThrustSeaLevel_n, 1e-9);
  const double vtd = cfg.touchdown_speed_mps;
  EXPECT_NEAR(p.throttle_now, m * (kG_mps2 + (s * s - vtd * vtd) / (2.0 * h)) / kThrustSeaLevel_n, 1e-9);
}

// Opens a constant-throttle vertical burn at the predicted point and returns the height at which the
// downward speed reaches the touchdown speed (RK4, dt 1 ms). Truth for the predictor's burn model.
double stop_height_of_constant_burn(double h, double s, double m, double throttle, bool drag, double vtd) {
  const double dt = 1e-3;
  for (int i = 0; i < 200000 && s > vtd; ++i) {
    auto f = [&](double hh, double ss, double mm, double* dh, double* ds, double* dm) {
      const double rho = drag ? us76(std::max(hh, 0.0)).density_kgpm3 : 0.0;
      *dh = -ss;
      *ds = kG_mps2 - throttle * kThrustSeaLevel_n / mm - 0.5 * rho * kDragArea_m2 * ss * ss / mm;
      *dm = -throttle * kMassFlowMax_kgps;
    };
    double h1, s1, m1, h2, s2, m2, h3, s3, m3, h4, s4, m4;
    f(h, s, m, &h1, &s1, &m1);
    f(h + 0.5 * dt * h1, s + 0.5 * dt * s1, m + 0.5 * dt * m1, &h2, &s2, &m2);
    f(h + 0.5 * dt * h2, s + 0.5 * dt * s2, m + 0.5 * dt * m2, &h3, &s3, &m3);
    f(h + dt * h3, s + dt * s3, m + dt * m3, &h4, &s4, &m4);
    h += dt / 6.0 * (h1 + 2 * h2 + 2 * h3 + h4);
    s += dt / 6.0 * (s1 + 2 * s2 + 2 * s3 + s4);
    m += dt / 6.0 * (m1 + 2 * m2 + 2 * m3 + m4);
  }
  return h;
}

TEST(IgnitionPredictor, ConstantThrottleBurnStopsNearThePad) {
  // The burn model is a work-energy balance with mean mass and drag: its stop-height error
  // against an integrated constant-throttle burn is bounded here over the landing envelope.
  // The closed-loop law absorbs the residual (it re-plans every step).
  constexpr double kStopHeightTol_m = 15.0;  // <= 0.5 % of the burn distance over this envelope; docs section 3
  double worst = 0.0;
  for (bool drag : {false, true}) {
    IgnitionPredictorConfig cfg;
    cfg.drag_area_m2 = drag ? kDragArea_m2 : 0.0;
    for (double m : {25e3, 30e3, 35e3}) {
      for (double s : {150.0, 220.0, 300.0}) {
        for (double h : {1200.0, 2000.0, 3000.0}) {
          const IgnitionPrediction p =
              predict_ignition_one(cfg, {0.0, 0.0, -h}, {0.0, 0.0, s}, m, kThrustSeaLevel_n, kMassFlowMax_kgps);
          if (!(p.throttle_now > 0.45 && p.throttle_now < 1.0)) continue;
          const double h_stop = stop_height_of_constant_burn(h, s, m, p.throttle_now, drag, cfg.touchdown_speed_mps);
          worst = std::max(worst, std::abs(h_stop));
          EXPECT_NEAR(h_stop, 0.0, kStopHeightTol_m) << "drag " << drag << " m " << m << " s " << s << " h " << h;
        }
      }
    }
  }
  std::printf("predictor: worst stop-height error of a constant-throttle burn %.2f m\n", worst);
}

TEST(IgnitionPredictor, PredictedIgnitionPointIsWhereThrottleReachesNominal) {
  IgnitionPredictorConfig cfg;
  cfg.drag_area_m2 = kDragArea_m2;
  const Eigen::Vector3d p(100.0, 50.0, -3000.0), v(5.0, -3.0, 180.0);
  const double m = 28e3;
  const IgnitionPrediction pr = predict_ignition_one(cfg, p, v, m, kThrustSeaLevel_n, kMassFlowMax_kgps);
  ASSERT_EQ(pr.flags & (ignition_flag::kIgniteNow | ignition_flag::kNoIgnitionInHorizon), 0u);
  ASSERT_GT(pr.time_to_ignition_s, 1.0);
  // Coast the point mass (3-D, US76 drag, RK4 at 1 ms) for the predicted time and ask again.
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  auto f = [&](const Vec6& x) {
    Vec6 d;
    d.head<3>() = x.tail<3>();
    d.tail<3>() = Eigen::Vector3d(0.0, 0.0, kG_mps2) + drag_accel(x.head<3>(), x.tail<3>(), m, true);
    return d;
  };
  Vec6 x;
  x << p, v;
  const double dt = 1e-3;
  const int n = static_cast<int>(std::lround(pr.time_to_ignition_s / dt));
  for (int i = 0; i < n; ++i) {
    const Vec6 k1 = f(x), k2 = f(x + 0.5 * dt * k1), k3 = f(x + 0.5 * dt * k2), k4 = f(x + dt * k3);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  const Eigen::Vector3d pp = x.head<3>(), vv = x.tail<3>();
  const IgnitionPrediction at = predict_ignition_one(cfg, pp, vv, m, kThrustSeaLevel_n, kMassFlowMax_kgps);
  // Coast model: vertical-only midpoint rule at 0.25 s with the troposphere law vs 3-D RK4 with US76.
  constexpr double kThrottleTol = 0.01;
  constexpr double kHeightTol_m = 15.0;
  EXPECT_NEAR(at.throttle_now, cfg.throttle_nominal, kThrottleTol);
  EXPECT_NEAR(-pp.z(), pr.height_ignition_m, kHeightTol_m);
  EXPECT_NEAR(vv.z(), pr.speed_ignition_mps, 1.0);
}

TEST(IgnitionPredictor, AHorizonOneStepPastTheLeadGivesTheSameTrigger) {
  // The mission's trigger (core/src/mission.cpp, ignition_trigger) searches only lead + one coast
  // step ahead instead of horizon_s. Over a grid of descent states, for several leads: the same
  // throttle_now and kIgniteNow bits, the same answer to "time to ignition <= lead", and where it
  // is yes, the same time to ignition bit for bit.
  IgnitionPredictorConfig full;
  full.drag_area_m2 = kDragArea_m2;
  int yes = 0, no = 0;
  for (const double lead : {0.0, 0.6, 1.0, 2.3}) {
    IgnitionPredictorConfig capped = full;
    capped.horizon_s = lead + full.coast_step_s;
    for (double h = 300.0; h <= 9000.0; h *= 1.07) {
      for (const double s : {60.0, 120.0, 180.0, 250.0, 320.0}) {
        const Eigen::Vector3d p(40.0, -25.0, -h), v(6.0, -4.0, s);
        const IgnitionPrediction a = predict_ignition_one(full, p, v, 28e3, kThrustSeaLevel_n, kMassFlowMax_kgps);
        const IgnitionPrediction b = predict_ignition_one(capped, p, v, 28e3, kThrustSeaLevel_n, kMassFlowMax_kgps);
        EXPECT_EQ(a.throttle_now, b.throttle_now) << h << " " << s;
        EXPECT_EQ(a.flags & ignition_flag::kIgniteNow, b.flags & ignition_flag::kIgniteNow) << h << " " << s;
        const bool due_a = std::isfinite(a.time_to_ignition_s) && a.time_to_ignition_s <= lead;
        const bool due_b = std::isfinite(b.time_to_ignition_s) && b.time_to_ignition_s <= lead;
        EXPECT_EQ(due_a, due_b) << "lead " << lead << ", h " << h << ", s " << s;
        if (due_a) {
          EXPECT_EQ(a.time_to_ignition_s, b.time_to_ignition_s) << h << " " << s;
        }
        (due_a ? yes : no) += 1;
      }
    }
  }
  // The grid has states on both sides of every lead (otherwise the test would prove nothing).
  EXPECT_GT(yes, 20);
  EXPECT_GT(no, 20);
}

TEST(IgnitionPredictor, ALaneGetsTheSameResultInAnyBatchAndPosition) {
  // The predictor runs blocks of 8 lanes through one vector loop (a short block padded); the
  // mission flies its trigger's lanes together and falls back to the one-lane call, and relies on
  // both giving a lane the same bits. 21 lanes (two full blocks and a short one) with states that
  // end their searches at different steps (found at once, found later, not found, below the pad,
  // ascending, invalid), forwards and reversed, each against the lane alone.
  IgnitionPredictorConfig cfg;
  cfg.drag_area_m2 = kDragArea_m2;
  cfg.horizon_s = 3.0;
  constexpr int kN = 21;
  std::vector<double> p[3], v[3], mass(kN, 28e3), thrust(kN, kThrustSeaLevel_n), flow(kN, kMassFlowMax_kgps);
  for (int k = 0; k < 3; ++k) p[k].assign(kN, 0.0), v[k].assign(kN, 0.0);
  for (int i = 0; i < kN; ++i) {
    p[0][i] = 30.0 * (i % 5) - 50.0;
    p[1][i] = 17.0 * (i % 3);
    p[2][i] = -(250.0 + 420.0 * i);
    v[0][i] = 3.0 - 0.5 * i;
    v[2][i] = 90.0 + 11.0 * i;
  }
  v[2][4] = -5.0;                                         // ascending
  p[2][9] = 20.0;                                         // below the pad
  mass[13] = std::numeric_limits<double>::quiet_NaN();    // invalid
  p[2][17] = -150.0, v[2][17] = 300.0;                    // lit at once
  const auto run = [&](const std::vector<int>& order) {
    std::vector<double> in[9];
    for (int i : order) {
      for (int k = 0; k < 3; ++k) in[k].push_back(p[k][i]), in[3 + k].push_back(v[k][i]);
      in[6].push_back(mass[i]), in[7].push_back(thrust[i]), in[8].push_back(flow[i]);
    }
    const std::size_t n = order.size();
    std::vector<double> out[6];
    for (auto& o : out) o.assign(n, -1.0);
    std::vector<std::uint32_t> flags(n, 0);
    IgnitionPredictorInput pin;
    for (int k = 0; k < 3; ++k) pin.p_PBcm_G_m[k] = in[k].data(), pin.v_EBcm_G_mps[k] = in[3 + k].data();
    pin.mass_kg = in[6].data(), pin.thrust_max_n = in[7].data(), pin.mass_flow_max_kgps = in[8].data();
    pin.n = static_cast<int>(n);
    IgnitionPredictorOutput pout{out[0].data(), out[1].data(), out[2].data(), out[3].data(), out[4].data(),
                                 out[5].data(), flags.data()};
    predict_ignition(cfg, pin, pout);
    std::vector<IgnitionPrediction> r(kN);
    for (std::size_t j = 0; j < n; ++j)
      r[static_cast<std::size_t>(order[j])] = {out[0][j], out[1][j], out[2][j], out[3][j], out[4][j], out[5][j], flags[j]};
    return r;
  };
  std::vector<int> forwards(kN), backwards(kN);
  for (int i = 0; i < kN; ++i) forwards[i] = i, backwards[i] = kN - 1 - i;
  const std::vector<IgnitionPrediction> fw = run(forwards), bw = run(backwards);
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  int found = 0, not_found = 0;
  for (int i = 0; i < kN; ++i) {
    const IgnitionPrediction one = predict_ignition_one(cfg, {p[0][i], p[1][i], p[2][i]}, {v[0][i], v[1][i], v[2][i]},
                                                        mass[i], thrust[i], flow[i]);
    for (const IgnitionPrediction* r : {&fw[i], &bw[i]}) {
      EXPECT_EQ(bits(r->throttle_now), bits(one.throttle_now)) << i;
      EXPECT_EQ(bits(r->time_to_ignition_s), bits(one.time_to_ignition_s)) << i;
      EXPECT_EQ(bits(r->height_ignition_m), bits(one.height_ignition_m)) << i;
      EXPECT_EQ(bits(r->speed_ignition_mps), bits(one.speed_ignition_mps)) << i;
      EXPECT_EQ(bits(r->burn_time_s), bits(one.burn_time_s)) << i;
      EXPECT_EQ(bits(r->divert_ratio), bits(one.divert_ratio)) << i;
      EXPECT_EQ(r->flags, one.flags) << i;
    }
    ((one.flags & ignition_flag::kNoIgnitionInHorizon) ? not_found : found) += 1;
  }
  // The lanes cover both outcomes and the special cases.
  EXPECT_GT(found, 3);
  EXPECT_GT(not_found, 3);
  EXPECT_NE(fw[4].flags & ignition_flag::kNotDescending, 0u);
  EXPECT_EQ(fw[13].flags, ignition_flag::kInvalidInput);
  EXPECT_NE(fw[17].flags & ignition_flag::kIgniteNow, 0u);
}

TEST(IgnitionPredictor, FlagsLateInfeasibleAndNotDescending) {
  IgnitionPredictorConfig cfg;
  const double m = 30e3;
  // Vacuum, 35 t at 300 m/s and 3 km: needs ~0.97 throttle (between throttle_late and throttle_max).
  const IgnitionPrediction late =
      predict_ignition_one(cfg, {0.0, 0.0, -3000.0}, {0.0, 0.0, 300.0}, 35e3, kThrustSeaLevel_n, kMassFlowMax_kgps);
  EXPECT_NE(late.flags & ignition_flag::kIgniteNow, 0u);
  EXPECT_NE(late.flags & ignition_flag::kLate, 0u);
  EXPECT_EQ(late.flags & ignition_flag::kInfeasible, 0u);
  EXPECT_EQ(late.time_to_ignition_s, 0.0);
  const IgnitionPrediction too_fast =
      predict_ignition_one(cfg, {0.0, 0.0, -1500.0}, {0.0, 0.0, 300.0}, m, kThrustSeaLevel_n, kMassFlowMax_kgps);
  EXPECT_NE(too_fast.flags & ignition_flag::kInfeasible, 0u);
  EXPECT_GT(too_fast.throttle_now, 1.0);
  const IgnitionPrediction up =
      predict_ignition_one(cfg, {0.0, 0.0, -1500.0}, {0.0, 0.0, -10.0}, m, kThrustSeaLevel_n, kMassFlowMax_kgps);
  EXPECT_NE(up.flags & ignition_flag::kNotDescending, 0u);
  EXPECT_TRUE(std::isnan(up.throttle_now));
}

// ---------------------------------------------------------------------------------------------
// Closed loop over the issue-4 spread
// ---------------------------------------------------------------------------------------------

struct SpreadSummary {
  int n_cases = 0, n_predicted = 0, n_late_start = 0, n_divert_limited = 0;
  int n_infeasible = 0, n_divert_short = 0, n_soft_flagged = 0, n_checked = 0, n_unflagged_hard = 0;
  double worst_miss_m = 0.0, worst_vz_mps = 0.0, worst_vh_mps = 0.0, worst_tilt_deg = 0.0;
  double min_early = 1.0, max_early = 0.0;
};

// Flies case i of the spread. Classes, from the predictor's flags:
//  - infeasible at the start (kInfeasible: too fast for the height even at full throttle): the law
//    must report saturation (kThrottleHigh) and the landing must not come out soft;
//  - divert short at ignition (kDivertShort: the lateral offset exceeds the estimated divert
//    capability when the vertical channel is due): counted and reported, not required to land;
//  - all others must land within the issue-4 tolerances with commands inside their limits.
// Ignitions chosen by the predictor during the coast (not at t = 0) must start with throttle
// margin both ways: commanded throttle within [0.55, 0.9] in the first kEarlyWindow_s.
// check_landings = false: reference run, unflagged cases that do not land softly are only counted
// (SpreadSummary::n_unflagged_hard) and printed.
void run_spread(bool drag, int n_cases, SpreadSummary* sum, bool grid_fins = false, double extra_height_m = 0.0,
                bool check_landings = true) {
  const LandingGuidanceConfig gcfg = default_guidance();
  for (int i = 0; i < n_cases; ++i) {
    SimSetup s = spread_case(i, drag);
    s.grid_fins = grid_fins;
    s.p0_PBcm_G_m.z() -= extra_height_m;
    const SimResult r = simulate(s);
    ++sum->n_cases;
    ASSERT_TRUE(r.ignited) << i;
    EXPECT_GE(r.min_throttle_cmd, gcfg.throttle_min) << i;
    EXPECT_LE(r.max_throttle_cmd, gcfg.throttle_max) << i;
    EXPECT_LE(r.max_tilt_cmd_rad, gcfg.tilt_max_rad + 1e-12) << i;
    if ((r.predictor_flags_at_start & ignition_flag::kInfeasible) != 0) {
      ++sum->n_infeasible;
      EXPECT_NE(r.guidance_flags_or & landing_flag::kThrottleHigh, 0u) << i;
      EXPECT_FALSE(soft(r)) << "case " << i << " flagged infeasible but landed softly";
      continue;
    }
    if ((r.predictor_flags_at_ignition & ignition_flag::kDivertShort) != 0) {
      ++sum->n_divert_short;
      sum->n_soft_flagged += soft(r) ? 1 : 0;
      continue;
    }
    if (r.t_ignition_s > 0.0) {
      ++sum->n_predicted;
      sum->n_divert_limited += (r.predictor_flags_at_ignition & ignition_flag::kDivertLimited) != 0 ? 1 : 0;
      EXPECT_GE(r.min_early_throttle, 0.55) << i;
      EXPECT_LE(r.max_early_throttle, 0.90) << i;
      sum->min_early = std::min(sum->min_early, r.min_early_throttle);
      sum->max_early = std::max(sum->max_early, r.max_early_throttle);
    } else {
      ++sum->n_late_start;
    }
    ++sum->n_checked;
    if (!check_landings) {
      sum->n_unflagged_hard += soft(r) ? 0 : 1;
      continue;
    }
    ASSERT_TRUE(r.touched_down) << i;
    EXPECT_LE(r.miss_m, kMissTol_m) << i;
    EXPECT_LE(std::abs(r.v_vertical_mps), kVerticalSpeedTol_mps) << i;
    EXPECT_LE(r.v_horizontal_mps, kHorizontalSpeedTol_mps) << i;
    EXPECT_LE(r.tilt_deg, kTiltTol_deg) << i;
    // Glide slope: outside the cone by at most the landing tolerance radius (a cone with its apex on
    // the pad is necessarily left by any non-zero miss as h -> 0).
    EXPECT_LE(r.max_cone_excess_m, kMissTol_m) << i;
    sum->worst_miss_m = std::max(sum->worst_miss_m, r.miss_m);
    sum->worst_vz_mps = std::max(sum->worst_vz_mps, std::abs(r.v_vertical_mps));
    sum->worst_vh_mps = std::max(sum->worst_vh_mps, r.v_horizontal_mps);
    sum->worst_tilt_deg = std::max(sum->worst_tilt_deg, r.tilt_deg);
  }
  std::printf(
      "%s spread of %d: %d ignitions by the predictor (%d divert-limited), %d already past the point at t = 0; "
      "flagged: %d infeasible, %d divert-short (%d of them soft anyway)\n"
      "  checked %d: worst miss %.3f m, |v_vertical| %.3f m/s, v_horizontal %.3f m/s, tilt %.3f deg; early "
      "throttle [%.3f, %.3f]; unflagged but not soft (reference runs only) %d\n",
      grid_fins ? "drag + grid fins" : (drag ? "drag" : "vacuum"), sum->n_cases, sum->n_predicted, sum->n_divert_limited, sum->n_late_start,
      sum->n_infeasible, sum->n_divert_short, sum->n_soft_flagged, sum->n_checked, sum->worst_miss_m,
      sum->worst_vz_mps, sum->worst_vh_mps, sum->worst_tilt_deg, sum->min_early, sum->max_early,
      sum->n_unflagged_hard);
}


TEST(LandingGuidanceClosedLoop, GlideSlopeConstraintKeepsTheApproachInsideASteepCone) {
  // Ignition 150 m from the pad at 1200 m (elevation 82.9 deg), no lateral speed. The free ZEM/ZEV
  // divert moves the lateral position late relative to the height (rest-to-rest cubic against a
  // quadratic height profile), so its elevation drops below 82 deg. Staying inside would need an
  // inward speed of h' cot(82 deg) ~ 20 m/s at once, which the tilt-limited lateral acceleration
  // (~4.5 m/s^2) cannot give: the clip pulls inward as hard as the tilt allows, reports the
  // violation, and must at least halve the excursion of the free law.
  SimSetup s;
  s.p0_PBcm_G_m = Eigen::Vector3d(150.0, 0.0, -1200.0);
  s.v0_EBcm_G_mps = Eigen::Vector3d(0.0, 0.0, 140.0);
  s.mass0_kg = 28e3;
  s.ignite_at_start = true;
  s.guidance.glide_slope_rad = 82.0 * kDeg;
  s.cone_check_rad = 82.0 * kDeg;
  const SimResult with = simulate(s);
  SimSetup s_free = s;
  s_free.guidance.glide_slope_rad = 1e-6;  // cone opened to the horizon: no clip
  const SimResult free = simulate(s_free);
  std::printf("glide slope 82 deg: largest excess over the cone with the clip %.2f m, without %.2f m\n",
              with.max_cone_excess_m, free.max_cone_excess_m);
  EXPECT_GT(free.max_cone_excess_m, 5.0 * kMissTol_m);  // the scenario does exercise the constraint
  EXPECT_LT(with.max_cone_excess_m, 0.5 * free.max_cone_excess_m);
  EXPECT_NE(with.guidance_flags_or & landing_flag::kGlideSlopeClipped, 0u);
  EXPECT_NE(with.guidance_flags_or & landing_flag::kGlideSlopeViolated, 0u);
  EXPECT_NE(with.guidance_flags_or & landing_flag::kTiltLimited, 0u);
  EXPECT_TRUE(soft(with));
  EXPECT_TRUE(soft(free));
}

TEST(LandingGuidance, CostPerLaneFitsA10HzCampaign) {
  // Gross-regression guard, not a benchmark (shared 2-core machine, one timing): 10,000 lanes at
  // 10 Hz must cost well under a second per simulated second for the law, and the predictor
  // (coast phase only) a few times more.
  constexpr int kN = 10000;
  std::vector<double> p[3], v[3], u[3], mass(kN, 30e3), thrust(kN, kThrustSeaLevel_n), flow(kN, kMassFlowMax_kgps);
  std::vector<double> a(kN), b(kN), c(kN), d(kN), e(kN), f(kN);
  std::vector<std::uint32_t> flags(kN);
  for (int k = 0; k < 3; ++k) {
    p[k].assign(kN, 0.0);
    v[k].assign(kN, 0.0);
    u[k].assign(kN, 0.0);
  }
  for (int i = 0; i < kN; ++i) {
    p[0][i] = 300.0 * (halton(i + 1, 2) - 0.5);
    p[2][i] = -(100.0 + 2900.0 * halton(i + 1, 3));
    v[2][i] = 50.0 + 250.0 * halton(i + 1, 5);
  }
  LandingGuidanceInput in;
  LandingGuidanceOutput out;
  IgnitionPredictorInput pin;
  IgnitionPredictorOutput pout;
  for (int k = 0; k < 3; ++k) {
    in.p_PBcm_G_m[k] = pin.p_PBcm_G_m[k] = p[k].data();
    in.v_EBcm_G_mps[k] = pin.v_EBcm_G_mps[k] = v[k].data();
    out.u_thrust_G[k] = u[k].data();
  }
  in.mass_kg = pin.mass_kg = mass.data();
  in.thrust_max_n = pin.thrust_max_n = thrust.data();
  pin.mass_flow_max_kgps = flow.data();
  in.n = pin.n = kN;
  out.throttle = a.data();
  out.t_go_s = b.data();
  out.flags = flags.data();
  pout.throttle_now = a.data();
  pout.time_to_ignition_s = b.data();
  pout.height_ignition_m = c.data();
  pout.speed_ignition_mps = d.data();
  pout.burn_time_s = e.data();
  pout.divert_ratio = f.data();
  pout.flags = flags.data();
  const auto t0 = std::chrono::steady_clock::now();
  landing_guidance(LandingGuidanceConfig{}, in, out);
  const auto t1 = std::chrono::steady_clock::now();
  IgnitionPredictorConfig pc;
  pc.drag_area_m2 = kDragArea_m2;
  predict_ignition(pc, pin, pout);
  const auto t2 = std::chrono::steady_clock::now();
  const double law_ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / kN;
  const double pred_ns = std::chrono::duration<double, std::nano>(t2 - t1).count() / kN;
  std::printf("cost per lane: law %.0f ns, predictor %.0f ns (%d coast steps)\n", law_ns, pred_ns,
              static_cast<int>(pc.horizon_s / pc.coast_step_s));
  EXPECT_LT(law_ns, 2000.0);     // 10,000 lanes x 10 Hz x 2 us = 0.2 s per simulated second
  EXPECT_LT(pred_ns, 20000.0);  // 10,000 lanes x 10 Hz x 20 us = 2 s per simulated second (coast only)
}

constexpr int kSpreadCases = 150;

TEST(LandingGuidanceClosedLoop, SpreadWithDragLandsWithinIssueTolerances) {
  SpreadSummary sum;
  run_spread(true, kSpreadCases, &sum);
  EXPECT_GT(sum.n_predicted, kSpreadCases / 2);  // the spread mostly exercises predictor-chosen ignitions
}

TEST(LandingGuidanceClosedLoop, GridFinDescentGuidanceBringsTheSpreadWithinDivertCapability) {
  // The spread started 5 km higher (6.5-8 km: about 20 s more coast, so the 30 m/s horizontal
  // speed drifts up to another ~600 m), with drag, coast steered by descent_guidance or not: far
  // fewer divert-short cases with the fins, and every unflagged case lands within the issue
  // tolerances (checked inside run_spread). From 1.5-3 km the coast is too short for the fins.
  constexpr double kExtraHeight_m = 5000.0;
  SpreadSummary without, with;
  run_spread(true, kSpreadCases, &without, false, kExtraHeight_m, false);  // reference, not checked
  run_spread(true, kSpreadCases, &with, true, kExtraHeight_m);
  EXPECT_LT(with.n_divert_short, without.n_divert_short / 2);
  EXPECT_EQ(with.n_checked, with.n_cases - with.n_divert_short - with.n_infeasible);
}

TEST(LandingGuidanceClosedLoop, SpreadInVacuumLandsOrIsFlaggedInfeasible) {
  SpreadSummary sum;
  run_spread(false, kSpreadCases, &sum);
  EXPECT_GT(sum.n_predicted, 0);
}

}  // namespace
}  // namespace touchdown::core::gnc
