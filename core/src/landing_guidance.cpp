#include "core/landing_guidance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>

#include "common/error.h"
#include "core/simd_math.h"

namespace touchdown::core::gnc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// [m/s] floor of (s + v_td) in t_go = 2 h / (s + v_td); only reached when not descending.
constexpr double kMinClosingSpeed_mps = 1e-6;
// [m] floor of the horizontal distance used to form the radial unit vector (r = 0: no radial).
constexpr double kMinRadius_m = 1e-9;
// [s] floor of the glide-slope look-ahead (near touchdown t_go -> 0).
constexpr double kMinGlideSlopeHorizon_s = 0.1;

// US76 (NOAA-S/T 76-1562) troposphere: lapse rate L (Table 4, layer 0) and the exponent
// g0 M0 / (R* L) with g0 = 9.80665 m/s^2, M0 = 28.9644 kg/kmol, R* = 8314.32 J/(kmol K).
constexpr double kTroposphereLapse_kelvinpm = 0.0065;
constexpr double kTroposphereDensityExponent = 9.80665 * 28.9644 / (8314.32 * 0.0065) - 1.0;

inline bool finite(double x) { return std::isfinite(x); }

// [kg/m^3] troposphere_density_kgpm3 with simd_math's exp and log (the same law; within a few ulp
// of it), for the predictor's lane loops, which then vectorise (libm's calls would not).
inline double troposphere_density_simd(double height_m, double density_pad_kgpm3, double temperature_pad_kelvin) {
  const double ratio = 1.0 - kTroposphereLapse_kelvinpm * height_m / temperature_pad_kelvin;
  return density_pad_kgpm3 * simd_math::exp(kTroposphereDensityExponent * simd_math::log(ratio));
}

// x / (e^x - 1) for x > 0, from simd_math's exp and log: Kahan's expm1 (W. Kahan; N. J. Higham,
// Accuracy and Stability of Numerical Algorithms, 2nd ed., 2002, sec. 1.14.1): with u = exp(x)
// rounded, expm1(x) = (u - 1) x / log(u), so x / expm1(x) = log(u) / (u - 1), and 1 where u
// rounds to 1. u - 1 is exact near u = 1 and the ratio is a smooth function of u, so the rounding
// of u does not carry into it: the relative error is a few ulp for every x. Above 40, x / u
// (e^-x is below 1e-17 of 1 there; 0 once u overflows).
inline double x_over_expm1(double x) {
  const double u = simd_math::exp(x);
  const double um1 = u - 1.0;
  const double kahan = um1 != 0.0 ? simd_math::log(u) / um1 : 1.0;
  return x > 40.0 ? x / u : kahan;
}

// Throttle that, held constant from the present state (height h_m > 0, downward speed s_mps > 0),
// brings the downward speed to v_td at h = 0. Speed-squared form of the 1-D burn with drag: with
// u = s^2 and x the distance flown, du/dx = -2 (A + C u), A = k T / m_bar - g, C = rho CdA q_h / (2 m_bar)
// (q_h = |v| / s: horizontal speed adds to the drag magnitude). For constant A and C this has the
// exact solution A + C u(x) = (A + C u0) exp(-2 C x); requiring u(h) = v_td^2 gives
//   A = (u0 - u_f) / (2 h) * X / expm1(X) - C u_f,   X = 2 C h      (A -> (u0 - u_f)/(2 h) as C -> 0).
// Mass: m_bar = m - k mdot t_b c_t, the distance-weighted mean mass of a linear speed profile
// (t_b = 2 h / (s + v_td), c_t = (s + 2 v_td) / (3 (s + v_td)): more distance is flown early, when
// the mass is high). Density at kBurnDensityHeightFraction of the start height (drag work is
// concentrated early in the burn). k = m_bar (A + g) / T, with m_bar depending on k: kIterations
// fixed-point iterations (contraction factor mdot t_b c_t (A + g) / T ~ 0.05). Derivation and
// accuracy: docs/gnc/landing_guidance.md section 3. Plain arithmetic and simd_math calls only (no
// branches), so that a lane loop calling it vectorises.
constexpr double kBurnDensityHeightFraction = 0.6;
template <int kIterations>
inline double constant_burn_throttle(double h_m, double s_mps, double speed_ratio, double mass_kg,
                                     double thrust_n, double mdot_kgps, double v_td_mps, double g_mps2,
                                     double drag_area_m2, double rho_pad_kgpm3, double t_pad_kelvin,
                                     double k_guess, double& burn_time_s) {
  const double h = simd_math::max_num(h_m, 1e-3);
  const double closing = simd_math::max_num(s_mps + v_td_mps, kMinClosingSpeed_mps);
  const double u0 = s_mps * s_mps, uf = v_td_mps * v_td_mps;
  const double c_t = (s_mps + 2.0 * v_td_mps) / (3.0 * closing);
  const double rho = troposphere_density_simd(kBurnDensityHeightFraction * h, rho_pad_kgpm3, t_pad_kelvin);
  const double drag_coef = 0.5 * rho * drag_area_m2 * speed_ratio;  // [kg/m] C * m_bar
  double k = k_guess;
  double t_b = 2.0 * h / closing;  // linear speed profile, first guess
#pragma GCC unroll 4
  for (int it = 0; it < kIterations; ++it) {
    const double m_bar = mass_kg - k * mdot_kgps * t_b * c_t;
    const double c = drag_coef / m_bar;
    const double x = simd_math::max_num(2.0 * c * h, 1e-300);
    const double a = (u0 - uf) / (2.0 * h) * x_over_expm1(x) - c * uf;
    k = m_bar * (a + g_mps2) / thrust_n;
    // Burn time of ds/dt = -(A + C s^2): t_b = (atan(s0 q) - atan(v_td q)) / (q A), q = sqrt(C/A);
    // written with atan's difference formula, which tends to (s0 - v_td)/A as C -> 0.
    const double a_pos = simd_math::max_num(a, 1e-6);
    const double q = std::sqrt(c / a_pos);
    const double num = (s_mps - v_td_mps) * q;
    const double den = 1.0 + s_mps * v_td_mps * q * q;
    const double z = num / den;
    const double atan_over_z = z > 1e-8 ? simd_math::atan2(z, 1.0) / z : 1.0 - z * z / 3.0;
    t_b = (s_mps - v_td_mps) / den * atan_over_z / a_pos;
  }
  burn_time_s = t_b;
  return k;
}

template <bool kHasExt>
void landing_guidance_impl(const LandingGuidanceConfig& c, const LandingGuidanceInput& in,
                           const LandingGuidanceOutput& out) noexcept {
  const double g = c.gravity_mps2;
  const double v_td = c.touchdown_speed_mps;
  const double tan_max = std::tan(c.tilt_max_rad);
  const double tan_term = std::tan(c.tilt_terminal_rad);
  const double cos_max = std::cos(c.tilt_max_rad);
  const bool gs_on = c.glide_slope_rad > 0.0;  // 0: no glide-slope constraint
  const double cot_gs = gs_on ? 1.0 / std::tan(c.glide_slope_rad) : 0.0;
  const double inv_blend = 1.0 / (c.blend_altitude_m - c.terminal_altitude_m);
  for (int i = 0; i < in.n; ++i) {
    const double pN = in.p_PBcm_G_m[0][i], pE = in.p_PBcm_G_m[1][i], pD = in.p_PBcm_G_m[2][i];
    const double vN = in.v_EBcm_G_mps[0][i], vE = in.v_EBcm_G_mps[1][i], vD = in.v_EBcm_G_mps[2][i];
    double eN = 0.0, eE = 0.0, eD = 0.0;
    if constexpr (kHasExt) {
      eN = in.a_ext_G_mps2[0][i];
      eE = in.a_ext_G_mps2[1][i];
      eD = in.a_ext_G_mps2[2][i];
    }
    const double m = in.mass_kg[i];
    const double thrust = in.thrust_max_n[i];
    const bool valid = finite(pN) && finite(pE) && finite(pD) && finite(vN) && finite(vE) && finite(vD) &&
                       finite(eN) && finite(eE) && finite(eD) && finite(m) && finite(thrust) && m > 0.0 &&
                       thrust > 0.0;

    const double h = -pD;     // height above the touchdown point
    const double s = vD;      // downward speed
    const double h_eff = std::max(h, c.min_height_m);
    const bool descending = s > 0.0;
    const bool above_pad = h > 0.0;

    // Vertical channel: hoverslam profile (constant deceleration to v_td at h = 0).
    const double t_go = 2.0 * h_eff / std::max(s + v_td, kMinClosingSpeed_mps);
    const double a_net_plan = (s * s - v_td * v_td) / (2.0 * h_eff);
    const double a_net = descending ? a_net_plan : -g;  // not descending: least thrust
    const double a_up_req = g + a_net - c.drag_plan_weight * (-eD);
    const double a_min = c.throttle_min * thrust / m;
    const double a_max = c.throttle_max * thrust / m;
    const double a_up = std::clamp(a_up_req, a_min * cos_max, a_max);

    // Lateral channel: ZEM/ZEV to r = 0, v = 0 at t_lat (Guo, Hawkins & Wie 2013; Ebrahimi et al. 2008; with
    // zero gravity and zero target: a = 6 ZEM / t^2 - 2 ZEV / t, ZEM = -(r + v t), ZEV = -v).
    const double t_lat = std::max(t_go - c.lateral_lead_s, c.lateral_min_tgo_s);
    const double k_r = 6.0 / (t_lat * t_lat);
    const double k_v = 4.0 / t_lat;
    // Speed command -(k_r / k_v) r capped by the braking budget (scale 1 when off or within it).
    const double v_ref = (k_r / k_v) * std::sqrt(pN * pN + pE * pE);
    const double v_cap = c.lateral_brake_mps2 * std::max(t_go - c.lateral_brake_lag_s, 0.0);
    const double r_scale = (c.lateral_brake_mps2 > 0.0 && v_ref > v_cap) ? v_cap / v_ref : 1.0;
    double aN = -k_r * r_scale * pN - k_v * vN - eN;
    double aE = -k_r * r_scale * pE - k_v * vE - eE;

    // Glide slope: keep the position predicted `horizon` ahead inside the cone r <= h cot(gs).
    const double r = std::sqrt(pN * pN + pE * pE);
    const double inv_r = 1.0 / std::max(r, kMinRadius_m);
    const double rhN = pN * inv_r, rhE = pE * inv_r;  // zero vector when r = 0
    const double v_r = vN * rhN + vE * rhE;
    const double a_r = aN * rhN + aE * rhE;
    const double a_ext_r = eN * rhN + eE * rhE;
    const double dt_gs = std::max(std::min(c.glide_slope_horizon_s, t_go), kMinGlideSlopeHorizon_s);
    const double h_pred = std::max(h - s * dt_gs + 0.5 * a_net * dt_gs * dt_gs, 0.0);
    const double a_r_max = 2.0 * (h_pred * cot_gs - r - v_r * dt_gs) / (dt_gs * dt_gs) - a_ext_r;
    const double a_r_new = gs_on ? std::min(a_r, a_r_max) : a_r;
    aN += (a_r_new - a_r) * rhN;
    aE += (a_r_new - a_r) * rhE;
    const bool gs_clipped = a_r_new < a_r && r > kMinRadius_m;
    const bool gs_violated = gs_on && r > std::max(h, 0.0) * cot_gs;

    // Tilt limit scheduled on height (tangent interpolated), then the thrust left for lateral.
    // With schedule_bounds_divert_only the schedule bounds a + a_ext (the divert) and the sum is
    // bounded by tilt_max; otherwise the schedule bounds the sum (kDivertOnly = 0 folds the
    // disturbance term away, branch-free).
    const double frac = std::clamp((h - c.terminal_altitude_m) * inv_blend, 0.0, 1.0);
    const double tan_lim = tan_term + (tan_max - tan_term) * frac;
    const double lat_thrust = std::sqrt(std::max(a_max * a_max - a_up * a_up, 0.0));
    const double divert_only = c.schedule_bounds_divert_only ? 1.0 : 0.0;
    const double dN = aN + divert_only * eN, dE = aE + divert_only * eE;  // divert part
    const double d_lat = std::sqrt(dN * dN + dE * dE);
    const double d_scale = std::min(1.0, std::min(a_up * tan_lim, lat_thrust) / std::max(d_lat, 1e-12));
    aN = dN * d_scale - divert_only * eN;
    aE = dE * d_scale - divert_only * eE;
    const double lat_lim = std::min(a_up * (divert_only > 0.0 ? tan_max : tan_lim), lat_thrust);
    const double a_lat = std::sqrt(aN * aN + aE * aE);
    const double scale = std::min(1.0, lat_lim / std::max(a_lat, 1e-12));
    aN *= scale;
    aE *= scale;
    const bool tilt_limited = scale < 1.0 || d_scale < 1.0;

    double a_mag = std::sqrt(aN * aN + aE * aE + a_up * a_up);
    double throttle = std::clamp(a_mag * m / thrust, c.throttle_min, c.throttle_max);
    double uN = aN / a_mag, uE = aE / a_mag, uD = -a_up / a_mag;

    // At or below the pad: upright at minimum throttle (the caller cuts the engine on contact).
    uN = above_pad ? uN : 0.0;
    uE = above_pad ? uE : 0.0;
    uD = above_pad ? uD : -1.0;
    throttle = above_pad ? throttle : c.throttle_min;

    std::uint32_t flags = 0;
    flags |= (a_up_req > a_max && above_pad) ? landing_flag::kThrottleHigh : 0u;
    flags |= (a_up_req < a_min && above_pad) ? landing_flag::kThrottleLow : 0u;
    flags |= (tilt_limited && above_pad) ? landing_flag::kTiltLimited : 0u;
    flags |= (gs_clipped && above_pad) ? landing_flag::kGlideSlopeClipped : 0u;
    flags |= gs_violated ? landing_flag::kGlideSlopeViolated : 0u;
    flags |= (h < c.blend_altitude_m) ? landing_flag::kTerminal : 0u;
    flags |= descending ? 0u : landing_flag::kNotDescending;
    flags |= above_pad ? 0u : landing_flag::kAtOrBelowPad;
    flags = valid ? flags : landing_flag::kInvalidInput;

    out.u_thrust_G[0][i] = valid ? uN : kNaN;
    out.u_thrust_G[1][i] = valid ? uE : kNaN;
    out.u_thrust_G[2][i] = valid ? uD : kNaN;
    out.throttle[i] = valid ? throttle : kNaN;
    out.t_go_s[i] = valid ? (above_pad ? t_go : 0.0) : kNaN;
    if (out.tilt_rad != nullptr) out.tilt_rad[i] = valid ? std::acos(std::clamp(-uD, -1.0, 1.0)) : kNaN;
    out.flags[i] = flags;
  }
}

struct FieldChecker {
  IssueList issues;
  std::string context;
  void require(bool ok, const char* field, double value, const char* expected) {
    if (ok) return;
    std::ostringstream out;
    out << context << "." << field << " = " << value << ": " << expected;
    issues.add(out.str());
  }
};

}  // namespace

double troposphere_density_kgpm3(double height_m, double density_pad_kgpm3, double temperature_pad_kelvin) noexcept {
  const double ratio = 1.0 - kTroposphereLapse_kelvinpm * height_m / temperature_pad_kelvin;
  return density_pad_kgpm3 * std::exp(kTroposphereDensityExponent * std::log(ratio));
}

double percussion_distance_m(double inertia_kgm2, double mass_kg, double gimbal_to_cg_m) noexcept {
  const bool ok = finite(inertia_kgm2) && finite(mass_kg) && finite(gimbal_to_cg_m) && inertia_kgm2 > 0.0 &&
                  mass_kg > 0.0 && gimbal_to_cg_m > 0.0;
  return ok ? inertia_kgm2 / (mass_kg * gimbal_to_cg_m) : 0.0;
}

void validate(const LandingGuidanceConfig& c, const std::string& context) {
  FieldChecker ck{IssueList(context), context};
  const double pi = 3.14159265358979323846;
  ck.require(c.gravity_mps2 > 0.0 && finite(c.gravity_mps2), "gravity_mps2", c.gravity_mps2, "must be > 0");
  ck.require(c.throttle_min > 0.0 && c.throttle_min <= 1.0, "throttle_min", c.throttle_min, "must be in (0, 1]");
  ck.require(c.throttle_max >= c.throttle_min && c.throttle_max <= 1.0, "throttle_max", c.throttle_max,
             "must be in [throttle_min, 1]");
  ck.require(c.tilt_max_rad > 0.0 && c.tilt_max_rad < 0.5 * pi, "tilt_max_rad", c.tilt_max_rad,
             "must be in (0, pi/2)");
  ck.require(c.tilt_terminal_rad >= 0.0 && c.tilt_terminal_rad <= c.tilt_max_rad, "tilt_terminal_rad",
             c.tilt_terminal_rad, "must be in [0, tilt_max_rad]");
  ck.require(c.terminal_altitude_m >= 0.0 && finite(c.terminal_altitude_m), "terminal_altitude_m",
             c.terminal_altitude_m, "must be >= 0");
  ck.require(c.blend_altitude_m > c.terminal_altitude_m && finite(c.blend_altitude_m), "blend_altitude_m",
             c.blend_altitude_m, "must be > terminal_altitude_m");
  ck.require(c.lateral_lead_s >= 0.0 && finite(c.lateral_lead_s), "lateral_lead_s", c.lateral_lead_s, "must be >= 0");
  ck.require(c.lateral_brake_mps2 >= 0.0 && finite(c.lateral_brake_mps2), "lateral_brake_mps2", c.lateral_brake_mps2,
             "must be >= 0 (0: off)");
  ck.require(c.lateral_brake_lag_s >= 0.0 && finite(c.lateral_brake_lag_s), "lateral_brake_lag_s", c.lateral_brake_lag_s,
             "must be >= 0");
  ck.require(c.lateral_min_tgo_s > 0.0 && finite(c.lateral_min_tgo_s), "lateral_min_tgo_s", c.lateral_min_tgo_s,
             "must be > 0");
  ck.require(c.touchdown_speed_mps > 0.0 && finite(c.touchdown_speed_mps), "touchdown_speed_mps",
             c.touchdown_speed_mps, "must be > 0 (a non-hovering vehicle must not stop above the pad)");
  ck.require(c.glide_slope_rad >= 0.0 && c.glide_slope_rad < 0.5 * pi, "glide_slope_rad", c.glide_slope_rad,
             "must be in [0, pi/2) (0: no glide slope)");
  ck.require(c.glide_slope_horizon_s > 0.0 && finite(c.glide_slope_horizon_s), "glide_slope_horizon_s",
             c.glide_slope_horizon_s, "must be > 0");
  ck.require(c.drag_plan_weight >= 0.0 && c.drag_plan_weight <= 1.0, "drag_plan_weight", c.drag_plan_weight,
             "must be in [0, 1]");
  ck.require(c.min_height_m > 0.0 && finite(c.min_height_m), "min_height_m", c.min_height_m, "must be > 0");
  ck.issues.throw_if_any();
}

void validate(const IgnitionPredictorConfig& c, const std::string& context) {
  FieldChecker ck{IssueList(context), context};
  ck.require(c.gravity_mps2 > 0.0 && finite(c.gravity_mps2), "gravity_mps2", c.gravity_mps2, "must be > 0");
  ck.require(c.throttle_nominal > 0.0 && c.throttle_nominal <= c.throttle_late, "throttle_nominal",
             c.throttle_nominal, "must be in (0, throttle_late]");
  ck.require(c.throttle_late <= c.throttle_max, "throttle_late", c.throttle_late, "must be <= throttle_max");
  ck.require(c.throttle_max > 0.0 && c.throttle_max <= 1.0, "throttle_max", c.throttle_max, "must be in (0, 1]");
  ck.require(c.touchdown_speed_mps > 0.0 && finite(c.touchdown_speed_mps), "touchdown_speed_mps",
             c.touchdown_speed_mps, "must be > 0");
  ck.require(c.drag_area_m2 >= 0.0 && finite(c.drag_area_m2), "drag_area_m2", c.drag_area_m2, "must be >= 0");
  ck.require(c.density_pad_kgpm3 >= 0.0 && finite(c.density_pad_kgpm3), "density_pad_kgpm3", c.density_pad_kgpm3,
             "must be >= 0");
  ck.require(c.temperature_pad_kelvin > 100.0 && finite(c.temperature_pad_kelvin), "temperature_pad_kelvin",
             c.temperature_pad_kelvin, "must be > 100 K");
  ck.require(c.throttle_min_ignite > 0.0 && c.throttle_min_ignite <= c.throttle_nominal, "throttle_min_ignite",
             c.throttle_min_ignite, "must be in (0, throttle_nominal]");
  ck.require(c.tilt_max_rad > 0.0 && c.tilt_max_rad < 1.5707963267948966, "tilt_max_rad", c.tilt_max_rad,
             "must be in (0, pi/2)");
  ck.require(c.lateral_lead_s >= 0.0 && finite(c.lateral_lead_s), "lateral_lead_s", c.lateral_lead_s, "must be >= 0");
  ck.require(c.divert_efficiency > 0.0 && c.divert_efficiency <= 1.0, "divert_efficiency", c.divert_efficiency,
             "must be in (0, 1]");
  ck.require(c.divert_short_ratio >= 1.0 && finite(c.divert_short_ratio), "divert_short_ratio", c.divert_short_ratio,
             "must be >= 1");
  ck.require(c.coast_step_s > 0.0 && finite(c.coast_step_s), "coast_step_s", c.coast_step_s, "must be > 0");
  ck.require(c.horizon_s >= c.coast_step_s && c.horizon_s <= 600.0 && finite(c.horizon_s), "horizon_s",
             c.horizon_s, "must be in [coast_step_s, 600]");
  ck.issues.throw_if_any();
}

void landing_guidance(const LandingGuidanceConfig& config, const LandingGuidanceInput& input,
                      const LandingGuidanceOutput& output) noexcept {
  const bool has_ext = input.a_ext_G_mps2[0] != nullptr && input.a_ext_G_mps2[1] != nullptr &&
                       input.a_ext_G_mps2[2] != nullptr;
  if (has_ext) {
    landing_guidance_impl<true>(config, input, output);
  } else {
    landing_guidance_impl<false>(config, input, output);
  }
}

LandingCommand landing_guidance_one(const LandingGuidanceConfig& config, const Eigen::Vector3d& p_PBcm_G_m,
                                    const Eigen::Vector3d& v_EBcm_G_mps, const Eigen::Vector3d& a_ext_G_mps2,
                                    double mass_kg, double thrust_max_n) noexcept {
  LandingCommand cmd{};
  LandingGuidanceInput in;
  for (int k = 0; k < 3; ++k) {
    in.p_PBcm_G_m[k] = &p_PBcm_G_m[k];
    in.v_EBcm_G_mps[k] = &v_EBcm_G_mps[k];
    in.a_ext_G_mps2[k] = &a_ext_G_mps2[k];
  }
  in.mass_kg = &mass_kg;
  in.thrust_max_n = &thrust_max_n;
  in.n = 1;
  LandingGuidanceOutput out;
  for (int k = 0; k < 3; ++k) out.u_thrust_G[k] = &cmd.u_thrust_G[k];
  out.throttle = &cmd.throttle;
  out.t_go_s = &cmd.t_go_s;
  out.tilt_rad = &cmd.tilt_rad;
  out.flags = &cmd.flags;
  landing_guidance(config, in, out);
  return cmd;
}

void predict_ignition(const IgnitionPredictorConfig& c, const IgnitionPredictorInput& in,
                      const IgnitionPredictorOutput& out) noexcept {
  const double g = c.gravity_mps2;
  const double v_td = c.touchdown_speed_mps;
  const double dt = c.coast_step_s;
  const int n_steps = static_cast<int>(std::ceil(c.horizon_s / dt));
  const double half_cda = 0.5 * c.drag_area_m2;
  const double sin_tilt = std::sin(c.tilt_max_rad);
  // Blocks of kB lanes, each lane loop over the whole block (a short last block is padded with
  // copies of its first lane, whose results are dropped): every lane runs the same vector code, so
  // a lane's result does not depend on the batch or its position in it.
  constexpr int kB = 8;
  for (int b = 0; b < in.n; b += kB) {
    const int nb = std::min(kB, in.n - b);
    alignas(64) double pN[kB], pE[kB], pD[kB], vN[kB], vE[kB], vD[kB], m[kB], thrust[kB], mdot[kB];
    for (int l = 0; l < kB; ++l) {
      const int i = b + (l < nb ? l : 0);
      pN[l] = in.p_PBcm_G_m[0][i], pE[l] = in.p_PBcm_G_m[1][i], pD[l] = in.p_PBcm_G_m[2][i];
      vN[l] = in.v_EBcm_G_mps[0][i], vE[l] = in.v_EBcm_G_mps[1][i], vD[l] = in.v_EBcm_G_mps[2][i];
      m[l] = in.mass_kg[i], thrust[l] = in.thrust_max_n[i], mdot[l] = in.mass_flow_max_kgps[i];
    }
    // The throttle if lit now, and the coast's state: height, downward speed, throttle at the last
    // point, time; whether the crossing was found (or the lane is done: crossing or pad).
    alignas(64) double k_now[kB], tb_now[kB], v_h2[kB], h[kB], s[kB], k_prev[kB], t_ign[kB], h_ign[kB], s_ign[kB];
    alignas(64) double found[kB], done[kB];
    const auto throttle_at = [&](auto iterations, double hh, double ss, int l, double& t_b) {
      const double ratio = std::sqrt(1.0 + v_h2[l] / simd_math::max_num(ss * ss, 1e-12));
      return constant_burn_throttle<decltype(iterations)::value>(hh, ss, ratio, m[l], thrust[l], mdot[l], v_td, g,
                                                                 c.drag_area_m2, c.density_pad_kgpm3,
                                                                 c.temperature_pad_kelvin, c.throttle_nominal, t_b);
    };
#pragma omp simd
    for (int l = 0; l < kB; ++l) {
      v_h2[l] = vN[l] * vN[l] + vE[l] * vE[l];  // horizontal speed^2, held over the coast
      h[l] = -pD[l];
      s[l] = vD[l];
      double t_b = 0.0;
      k_now[l] = throttle_at(std::integral_constant<int, 3>{}, h[l], s[l], l, t_b);
      tb_now[l] = t_b;
      k_prev[l] = k_now[l];
      found[l] = k_now[l] >= c.throttle_nominal ? 1.0 : 0.0;
      done[l] = found[l];
      t_ign[l] = 0.0, h_ign[l] = h[l], s_ign[l] = s[l];
    }
    // Vertical coast (gravity + drag, midpoint rule), searching the first point where the
    // constant-burn throttle reaches the nominal one; linear interpolation inside the step. Near the
    // crossing k = throttle_nominal, so the mean mass uses it and two fixed-point passes suffice.
    // A lane stops at the crossing or below the pad (its state is then held); the block stops when
    // all its lanes have.
    const auto ds_dt = [&](double hh, double ss, int l) {
      const double rho = troposphere_density_simd(simd_math::max_num(hh, 0.0), c.density_pad_kgpm3, c.temperature_pad_kelvin);
      return g - half_cda * rho * ss * std::sqrt(ss * ss + v_h2[l]) / m[l];
    };
    for (int step = 0; step < n_steps; ++step) {
      const double t = static_cast<double>(step) * dt;
#pragma omp simd
      for (int l = 0; l < kB; ++l) {
        const double hl = h[l], sl = s[l];
        const double s_mid = sl + 0.5 * dt * ds_dt(hl, sl, l);
        const double h_mid = hl - 0.5 * dt * sl;
        const double h_new = hl - dt * s_mid;
        const double s_new = sl + dt * ds_dt(h_mid, s_mid, l);
        double tb_unused = 0.0;
        const double k_new = throttle_at(std::integral_constant<int, 2>{}, h_new, s_new, l, tb_unused);
        const bool live = done[l] == 0.0;
        // One comparison each, used unconditionally (a float compare left inside a branch can trap,
        // which keeps g++ from if-converting the loop). A NaN height ends the lane's search: it
        // finds no crossing either way.
        const bool above = h_new > 0.0;
        const bool cross = live & (k_new >= c.throttle_nominal) & above;
        const double w_raw = (c.throttle_nominal - k_prev[l]) / (k_new - k_prev[l]);
        const double w = w_raw < 0.0 ? 0.0 : (w_raw > 1.0 ? 1.0 : w_raw);  // std::clamp, as selects
        t_ign[l] = cross ? t + w * dt : t_ign[l];
        h_ign[l] = cross ? hl + w * (h_new - hl) : h_ign[l];
        s_ign[l] = cross ? sl + w * (s_new - sl) : s_ign[l];
        found[l] = cross ? 1.0 : found[l];
        h[l] = live ? h_new : hl;
        s[l] = live ? s_new : sl;
        k_prev[l] = live ? k_new : k_prev[l];
        done[l] = live & (cross | !above) ? 1.0 : done[l];
      }
      bool all_done = true;
      for (int l = 0; l < kB; ++l) all_done = all_done && done[l] != 0.0;
      if (all_done) break;
    }
    for (int l = 0; l < nb; ++l) {
      const int i = b + l;
      const bool valid = finite(pN[l]) && finite(pE[l]) && finite(pD[l]) && finite(vN[l]) && finite(vE[l]) &&
                         finite(vD[l]) && finite(m[l]) && finite(thrust[l]) && finite(mdot[l]) && m[l] > 0.0 &&
                         thrust[l] > 0.0 && mdot[l] > 0.0;
      const bool descending = vD[l] > 0.0 && -pD[l] > 0.0;
      const bool was_found = found[l] != 0.0;
      const double tb_nominal = 2.0 * h_ign[l] / std::max(s_ign[l] + v_td, kMinClosingSpeed_mps);

      // Lateral divert: null the horizontal velocity at A, then rest-to-rest over what is left.
      const double a_div = c.divert_efficiency * c.throttle_nominal * thrust[l] / m[l] * sin_tilt;
      const double v_h = std::sqrt(v_h2[l]);
      const double drift = v_h / (2.0 * a_div);  // [s] times v gives the stopping distance
      const double rN = pN[l] + vN[l] * drift, rE = pE[l] + vE[l] * drift;
      const double t_div = v_h / a_div + 2.0 * std::sqrt(std::sqrt(rN * rN + rE * rE) / a_div);
      const double divert_ratio = (t_div + c.lateral_lead_s) / std::max(tb_now[l], 1e-9);
      const bool vertical_due = k_now[l] >= c.throttle_nominal;
      const bool divert_due = divert_ratio >= 1.0 && k_now[l] >= c.throttle_min_ignite;

      std::uint32_t flags = 0;
      flags |= (vertical_due || divert_due) ? ignition_flag::kIgniteNow : 0u;
      flags |= (divert_due && !vertical_due) ? ignition_flag::kDivertLimited : 0u;
      flags |= (divert_ratio > c.divert_short_ratio) ? ignition_flag::kDivertShort : 0u;
      flags |= (k_now[l] > c.throttle_late) ? ignition_flag::kLate : 0u;
      flags |= (k_now[l] > c.throttle_max) ? ignition_flag::kInfeasible : 0u;
      flags |= was_found ? 0u : ignition_flag::kNoIgnitionInHorizon;
      flags = descending ? flags : ignition_flag::kNotDescending | ignition_flag::kNoIgnitionInHorizon;
      flags = valid ? flags : ignition_flag::kInvalidInput;
      const bool ok = valid && descending;
      const bool ok_found = ok && was_found;
      out.throttle_now[i] = ok ? k_now[l] : kNaN;
      out.time_to_ignition_s[i] = ok_found ? t_ign[l] : kNaN;
      out.height_ignition_m[i] = ok_found ? h_ign[l] : kNaN;
      out.speed_ignition_mps[i] = ok_found ? s_ign[l] : kNaN;
      out.burn_time_s[i] = ok_found ? tb_nominal : kNaN;
      if (out.divert_ratio != nullptr) out.divert_ratio[i] = ok ? divert_ratio : kNaN;
      out.flags[i] = flags;
    }
  }
}

IgnitionPrediction predict_ignition_one(const IgnitionPredictorConfig& config, const Eigen::Vector3d& p_PBcm_G_m,
                                        const Eigen::Vector3d& v_EBcm_G_mps, double mass_kg, double thrust_max_n,
                                        double mass_flow_max_kgps) noexcept {
  IgnitionPrediction r{};
  IgnitionPredictorInput in;
  for (int k = 0; k < 3; ++k) {
    in.p_PBcm_G_m[k] = &p_PBcm_G_m[k];
    in.v_EBcm_G_mps[k] = &v_EBcm_G_mps[k];
  }
  in.mass_kg = &mass_kg;
  in.thrust_max_n = &thrust_max_n;
  in.mass_flow_max_kgps = &mass_flow_max_kgps;
  in.n = 1;
  IgnitionPredictorOutput out;
  out.throttle_now = &r.throttle_now;
  out.time_to_ignition_s = &r.time_to_ignition_s;
  out.height_ignition_m = &r.height_ignition_m;
  out.speed_ignition_mps = &r.speed_ignition_mps;
  out.burn_time_s = &r.burn_time_s;
  out.divert_ratio = &r.divert_ratio;
  out.flags = &r.flags;
  predict_ignition(config, in, out);
  return r;
}

}  // namespace touchdown::core::gnc
