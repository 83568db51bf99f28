#include "core/mission_config.h"

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string_view>

#include "common/error.h"

namespace touchdown::core {
namespace {

using namespace std::string_view_literals;
using Need = TomlReader::Need;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kNaN() { return std::numeric_limits<double>::quiet_NaN(); }

/// One numeric key of a table: where it goes, the factor from the file's unit to SI, and its check.
struct NumberField {
  std::string_view key;
  double* target;
  double to_si;                          ///< e.g. kDegToRad for *_deg keys
  std::function<bool(double)> ok;        ///< on the file's value
  std::string requirement;               ///< e.g. "> 0"
  std::string_view expected;             ///< quantity and unit, for type errors
};

bool positive(double v) { return v > 0; }
bool non_negative(double v) { return v >= 0; }
bool fraction(double v) { return v > 0 && v <= 1; }
bool unit_interval(double v) { return v >= 0 && v <= 1; }
bool any(double) { return true; }

/// Reads the fields of `table` (all optional: the defaults stay) and rejects unknown keys (the
/// fields' keys plus `extra_keys`).
void read_fields(TomlReader& reader, const toml::table& table, const std::string& prefix,
                 const std::vector<NumberField>& fields, std::vector<std::string_view> extra_keys = {}) {
  std::vector<std::string_view> allowed = std::move(extra_keys);
  for (const NumberField& f : fields) allowed.push_back(f.key);
  reader.reject_unknown_keys(table, prefix, allowed);
  for (const NumberField& f : fields) {
    if (const auto value = reader.number(table, prefix, f.key, Need::optional, f.expected)) {
      if (reader.require(f.ok(*value), table, prefix, f.key, f.requirement)) *f.target = *value * f.to_si;
    }
  }
}

/// A list of engine numbers (1-based in the file, 0-based inside).
void read_engine_list(TomlReader& reader, const toml::table& table, const std::string& prefix, std::string_view key,
                      int n_engines, std::vector<int>& out) {
  const auto values = reader.numbers(table, prefix, key, Need::optional, "engine numbers 1..9");
  if (!values) return;
  std::vector<int> list;
  bool ok = true;
  for (double v : *values) {
    const bool integral = std::floor(v) == v && v >= 1 && v <= n_engines;
    ok = ok && integral;
    if (integral) list.push_back(static_cast<int>(v) - 1);
  }
  if (reader.require(ok && !list.empty(), table, prefix, key,
                     "a non-empty list of engine numbers 1.." + std::to_string(n_engines)))
    out = list;
}

void parse_site(TomlReader& reader, const toml::table& table, const std::string& prefix, SiteConfig& site,
                std::vector<std::string_view> extra) {
  double lat_deg = kNaN(), lon_deg = kNaN();
  extra.push_back("name");
  read_fields(reader, table, prefix,
              {{"lat_deg", &lat_deg, 1.0, [](double v) { return v >= -90 && v <= 90; }, "in [-90, 90] deg", "latitude in degrees"},
               {"lon_deg", &lon_deg, 1.0, [](double v) { return v >= -180 && v <= 360; }, "in [-180, 360] deg", "longitude in degrees"},
               {"alt_m", &site.alt_m, 1.0, [](double v) { return v > -500 && v < 1e4; }, "in (-500, 10000) m",
                "height above the WGS-84 ellipsoid in m"}},
              extra);
  if (const auto name = reader.string(table, prefix, "name", Need::optional, "the site's name")) site.name = *name;
  if (!table.contains("lat_deg")) reader.add(&table, TomlReader::join(prefix, "lat_deg"), "missing required key (latitude in degrees)");
  if (!table.contains("lon_deg")) reader.add(&table, TomlReader::join(prefix, "lon_deg"), "missing required key (longitude in degrees)");
  site.lat_rad = lat_deg * kDegToRad;
  site.lon_rad = lon_deg * kDegToRad;
}

void parse_upper_stage(TomlReader& reader, const toml::table& t, UpperStageConfig& u) {
  u.present = true;
  read_fields(reader, t, "upper_stage",
              {{"mass_kg", &u.mass_kg, 1.0, positive, "> 0 kg", "mass in kg"},
               {"cg_x_m", &u.cg_x_m, 1.0, any, "a body x in m", "body x of its CG in m"},
               {"inertia_transverse_kgm2", &u.inertia_transverse_kgm2, 1.0, non_negative, ">= 0", "kg m^2"},
               {"inertia_axial_kgm2", &u.inertia_axial_kgm2, 1.0, non_negative, ">= 0", "kg m^2"},
               {"separation_delay_s", &u.separation_delay_s, 1.0, non_negative, ">= 0 s", "seconds after MECO"}});
  if (!t.contains("mass_kg")) reader.add(&t, "upper_stage.mass_kg", "missing required key (mass in kg)");
  if (!t.contains("cg_x_m")) reader.add(&t, "upper_stage.cg_x_m", "missing required key (body x of its CG in m)");
}

void parse_ascent(TomlReader& reader, const toml::table& t, AscentConfig& a) {
  read_fields(reader, t, "ascent",
              {{"azimuth_deg", &a.azimuth_rad, kDegToRad, [](double v) { return v >= 0 && v < 360; }, "in [0, 360) deg",
                "launch azimuth in degrees from north"},
               {"vertical_rise_s", &a.vertical_rise_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"pitch_kick_deg", &a.pitch_kick_rad, kDegToRad, [](double v) { return v >= 0 && v < 45; }, "in [0, 45) deg", "degrees"},
               {"pitch_kick_ramp_s", &a.pitch_kick_ramp_s, 1.0, positive, "> 0 s", "seconds"},
               {"pitch_kick_max_s", &a.pitch_kick_max_s, 1.0, positive, "> 0 s", "seconds"},
               {"qbar_limit_pa", &a.qbar_limit_pa, 1.0, positive, "> 0 Pa", "dynamic pressure in Pa"},
               {"bucket_start_fraction", &a.bucket_start_fraction, 1.0, [](double v) { return v > 0 && v < 1; }, "in (0, 1)", "fraction"},
               {"bucket_throttle_min", &a.bucket_throttle_min, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"axial_accel_limit_g", &a.axial_accel_limit_mps2, 9.80665, positive, "> 0 g", "acceleration in g0"},
               {"meco_propellant_kg", &a.meco_propellant_kg, 1.0, non_negative, ">= 0 kg", "propellant in kg"},
               {"meco_time_max_s", &a.meco_time_max_s, 1.0, positive, "> 0 s", "seconds"},
               {"meco_predict_start_s", &a.meco_predict_start_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"gamma_gain", &a.gamma_gain, 1.0, non_negative, ">= 0", "gain (rad/rad)"},
               {"gamma_max_aoa_deg", &a.gamma_max_aoa_rad, kDegToRad, [](double v) { return v >= 0 && v <= 10; },
                "in [0, 10] deg", "degrees"},
               {"gamma_qalpha_max_kpa_deg", &a.gamma_qalpha_max_parad, 1e3 * kDegToRad, non_negative, ">= 0 kPa deg (0: off)",
                "kPa deg"},
               {"gamma_max_aoa_low_q_deg", &a.gamma_max_aoa_low_q_rad, kDegToRad, [](double v) { return v >= 0 && v <= 15; },
                "in [0, 15] deg", "degrees"},
               {"cross_track_tau_s", &a.cross_track_tau_s, 1.0, non_negative, ">= 0 s (0: off)", "seconds"},
               {"cross_track_position_tau_s", &a.cross_track_position_tau_s, 1.0, positive, "> 0 s", "seconds"},
               {"cross_track_max_deg", &a.cross_track_max_rad, kDegToRad, [](double v) { return v >= 0 && v <= 10; },
                "in [0, 10] deg", "degrees"}},
              {"gamma_ref_altitude_m", "gamma_ref_deg", "meco_on_predicted_impact"});
  if (const auto on = reader.boolean(t, "ascent", "meco_on_predicted_impact", Need::optional, "true or false"))
    a.meco_on_predicted_impact = *on;
  const auto alts = reader.numbers(t, "ascent", "gamma_ref_altitude_m", Need::optional, "altitudes in m");
  const auto gammas = reader.numbers(t, "ascent", "gamma_ref_deg", Need::optional, "flight-path angles in degrees");
  if (alts.has_value() != gammas.has_value()) {
    reader.add(&t, "ascent.gamma_ref_deg", "gamma_ref_altitude_m and gamma_ref_deg must be given together");
  } else if (alts) {
    bool ok = alts->size() == gammas->size() && alts->size() >= 2;
    for (std::size_t k = 1; ok && k < alts->size(); ++k) ok = (*alts)[k] > (*alts)[k - 1];
    for (double g : *gammas) ok = ok && g > 0 && g <= 90;
    if (reader.require(ok, t, "ascent", "gamma_ref_deg",
                       "as many values as gamma_ref_altitude_m (>= 2, strictly increasing altitudes), each in (0, 90] deg")) {
      a.gamma_ref_altitude_m = *alts;
      for (double g : *gammas) a.gamma_ref_rad.push_back(g * kDegToRad);
    }
  }
}

void parse_coast(TomlReader& reader, const toml::table& t, CoastConfig& c) {
  read_fields(reader, t, "coast",
              {{"flip_delay_s", &c.flip_delay_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"slew_rate_max_dps", &c.slew_rate_max_radps, kDegToRad, positive, "> 0 deg/s", "deg/s"},
               {"deadband_deg", &c.deadband_rad, kDegToRad, positive, "> 0 deg", "degrees"},
               {"rate_deadband_dps", &c.rate_deadband_radps, kDegToRad, positive, "> 0 deg/s", "deg/s"},
               {"phase_plane_gain_s", &c.phase_plane_gain_s, 1.0, positive, "> 0 s", "seconds"},
               {"flip_done_error_deg", &c.flip_done_error_rad, kDegToRad, positive, "> 0 deg", "degrees"},
               {"flip_done_rate_dps", &c.flip_done_rate_radps, kDegToRad, positive, "> 0 deg/s", "deg/s"},
               {"braking_fraction", &c.braking_fraction, 1.0, unit_interval, "in [0, 1]", "fraction"}});
}

void parse_boostback(TomlReader& reader, const toml::table& t, BoostbackConfig& b, int n_engines) {
  if (const auto on = reader.boolean(t, "boostback", "enabled", Need::optional, "true or false")) b.enabled = *on;
  read_fields(reader, t, "boostback",
              {{"throttle", &b.throttle, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"aim_offset_m", &b.aim_offset_m, 1.0, any, "a distance in m", "m"},
               {"cutoff_miss_m", &b.cutoff_miss_m, 1.0, positive, "> 0 m", "m"},
               {"max_duration_s", &b.max_duration_s, 1.0, positive, "> 0 s", "seconds"}},
              {"enabled", "engines"});
  read_engine_list(reader, t, "boostback", "engines", n_engines, b.engines);
}

void parse_entry(TomlReader& reader, const toml::table& t, EntryBurnConfig& e, int n_engines) {
  if (const auto on = reader.boolean(t, "entry_burn", "enabled", Need::optional, "true or false")) e.enabled = *on;
  read_fields(reader, t, "entry_burn",
              {{"throttle", &e.throttle, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"start_altitude_m", &e.start_altitude_m, 1.0, positive, "> 0 m", "m"},
               {"end_speed_mps", &e.end_speed_mps, 1.0, positive, "> 0 m/s", "m/s"},
               {"max_duration_s", &e.max_duration_s, 1.0, positive, "> 0 s", "seconds"},
               {"min_propellant_kg", &e.min_propellant_kg, 1.0, non_negative, ">= 0 kg", "propellant in kg"},
               {"steer_gain", &e.steer_gain, 1.0, non_negative, ">= 0", "gain"},
               {"steer_max_deg", &e.steer_max_rad, kDegToRad, [](double v) { return v >= 0 && v < 45; }, "in [0, 45) deg", "degrees"},
               {"early_predict_period_s", &e.early_predict_period_s, 1.0, [](double v) { return v >= 1 && v <= 5; }, "in [1, 5] s", "seconds"}},
              {"enabled", "engines"});
  read_engine_list(reader, t, "entry_burn", "engines", n_engines, e.engines);
}

void parse_descent(TomlReader& reader, const toml::table& t, DescentConfig& d) {
  read_fields(reader, t, "descent",
              {{"tilt_max_deg", &d.tilt_max_rad, kDegToRad, [](double v) { return v > 0 && v < 30; }, "in (0, 30) deg", "degrees"},
               {"qbar_min_pa", &d.qbar_min_pa, 1.0, non_negative, ">= 0 Pa", "Pa"},
               {"ballistic_drag_area_m2", &d.ballistic_drag_area_m2, 1.0, positive, "> 0 m^2", "C_D A in m^2"},
               {"predictor_step_s", &d.predictor_step_s, 1.0, [](double v) { return v > 0 && v <= 5; }, "in (0, 5] s", "seconds"},
               {"predictor_high_step_s", &d.predictor_high_step_s, 1.0, [](double v) { return v >= 0 && v <= 20; }, "in [0, 20] s (0: off)", "seconds"},
               {"predict_period_s", &d.predict_period_s, 1.0, [](double v) { return v > 0 && v <= 5; }, "in (0, 5] s", "seconds"},
               {"zem_gain", &d.zem_gain, 1.0, [](double v) { return v >= 0 && v <= 10; }, "in [0, 10]", "gain"},
               {"min_tgo_s", &d.min_tgo_s, 1.0, positive, "> 0 s", "seconds"},
               {"upwind_aim_s", &d.upwind_aim_s, 1.0, [](double v) { return v >= -10 && v <= 10; }, "in [-10, 10] s", "seconds"},
               {"wind_estimate_tau_s", &d.wind_estimate_tau_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"wind_estimate_qbar_min_pa", &d.wind_estimate_qbar_min_pa, 1.0, positive, "> 0 Pa", "Pa"}},
              {"wind_forecast"});
  if (const auto on = reader.boolean(t, "descent", "wind_forecast", Need::optional, "true or false")) d.wind_forecast = *on;
  if (d.wind_estimate_tau_s > 0.0 && !d.wind_forecast)
    reader.add(t.get("wind_estimate_tau_s"), "descent.wind_estimate_tau_s", "needs descent.wind_forecast = true (the estimate corrects the forecast)");
  if (d.upwind_aim_s != 0.0 && !d.wind_forecast)
    reader.add(t.get("upwind_aim_s"), "descent.upwind_aim_s", "needs descent.wind_forecast = true (the aim offset is the forecast surface wind)");
}

void parse_landing(TomlReader& reader, const toml::table& t, LandingBurnConfig& l, int n_engines) {
  double engine = l.engine + 1;
  gnc::LandingGuidanceConfig& g = l.guidance;
  gnc::IgnitionPredictorConfig& p = l.predictor;
  read_fields(reader, t, "landing_burn",
              {{"engine", &engine, 1.0, [&](double v) { return std::floor(v) == v && v >= 1 && v <= n_engines; },
                "an engine number 1.." + std::to_string(n_engines), "engine number"},
               {"ignition_lead_s", &l.ignition_lead_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"legs_deploy_altitude_m", &l.legs_deploy_altitude_m, 1.0, positive, "> 0 m", "m"},
               {"gravity_turn_height_m", &l.gravity_turn_height_m, 1.0, non_negative, ">= 0 m (0: off)", "m"},
               {"gravity_turn_steer_gain", &l.gravity_turn_steer_gain, 1.0, non_negative, ">= 0", "gain"},
               {"gravity_turn_steer_max_deg", &l.gravity_turn_steer_max_rad, kDegToRad, [](double v) { return v >= 0 && v <= 30; },
                "in [0, 30] deg", "degrees"},
               {"aim_height_m", &l.aim_height_m, 1.0, [](double v) { return v >= 0 && v < 50; }, "in [0, 50) m", "m"},
               {"throttle_nominal", &p.throttle_nominal, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"throttle_late", &p.throttle_late, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"throttle_min_ignite", &p.throttle_min_ignite, 1.0, fraction, "in (0, 1]", "throttle fraction"},
               {"divert_efficiency", &p.divert_efficiency, 1.0, fraction, "in (0, 1]", "fraction"},
               {"drag_area_m2", &p.drag_area_m2, 1.0, non_negative, ">= 0 m^2", "C_D A in m^2"},
               {"tilt_max_deg", &g.tilt_max_rad, kDegToRad, [](double v) { return v > 0 && v < 45; }, "in (0, 45) deg", "degrees"},
               {"tilt_terminal_deg", &g.tilt_terminal_rad, kDegToRad, [](double v) { return v >= 0 && v < 45; }, "in [0, 45) deg", "degrees"},
               {"terminal_altitude_m", &g.terminal_altitude_m, 1.0, non_negative, ">= 0 m", "m"},
               {"blend_altitude_m", &g.blend_altitude_m, 1.0, non_negative, ">= 0 m", "m"},
               {"glide_slope_deg", &g.glide_slope_rad, kDegToRad, [](double v) { return v >= 0 && v < 90; }, "in [0, 90) deg", "degrees"},
               {"touchdown_speed_mps", &g.touchdown_speed_mps, 1.0, positive, "> 0 m/s", "m/s"},
               {"lateral_lead_s", &g.lateral_lead_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"lateral_min_tgo_s", &g.lateral_min_tgo_s, 1.0, positive, "> 0 s", "seconds"},
               {"lateral_brake_mps2", &g.lateral_brake_mps2, 1.0, non_negative, ">= 0 m/s^2 (0: off)", "m/s^2"},
               {"lateral_brake_lag_s", &g.lateral_brake_lag_s, 1.0, non_negative, ">= 0 s", "seconds"}},
              {"sensed_disturbance", "schedule_bounds_divert_only", "steer_percussion_point", "rcs_pitch_yaw_assist"});
  if (const auto on = reader.boolean(t, "landing_burn", "sensed_disturbance", Need::optional, "true or false"))
    l.sensed_disturbance = *on;
  if (const auto on = reader.boolean(t, "landing_burn", "schedule_bounds_divert_only", Need::optional, "true or false"))
    g.schedule_bounds_divert_only = *on;
  if (const auto on = reader.boolean(t, "landing_burn", "steer_percussion_point", Need::optional, "true or false"))
    l.steer_percussion_point = *on;
  if (const auto on = reader.boolean(t, "landing_burn", "rcs_pitch_yaw_assist", Need::optional, "true or false"))
    l.rcs_pitch_yaw_assist = *on;
  l.engine = static_cast<int>(engine) - 1;
  p.tilt_max_rad = g.tilt_max_rad;
  p.lateral_lead_s = g.lateral_lead_s;
  p.touchdown_speed_mps = g.touchdown_speed_mps;
}

void parse_navigation(TomlReader& reader, const toml::table& t, NavigationConfig& nav) {
  static constexpr std::array kModes = {"filter"sv, "perfect"sv};
  static constexpr std::array kImus = {"navigation_grade"sv, "tactical_grade"sv, "perfect"sv};
  GnssConfig& g = nav.gnss;
  double reset_fixes = nav.gnss_gate_reset_fixes;
  read_fields(reader, t, "navigation",
              {{"gnss_rate_hz", &g.rate_hz, 1.0, positive, "> 0 Hz", "Hz"},
               {"gnss_latency_s", &g.latency_s, 1.0, non_negative, ">= 0 s", "seconds"},
               {"gnss_sigma_horizontal_m", &g.sigma_north_east_m, 1.0, non_negative, ">= 0 m", "m"},
               {"gnss_sigma_vertical_m", &g.sigma_down_m, 1.0, non_negative, ">= 0 m", "m"},
               {"gnss_sigma_velocity_mps", &g.sigma_velocity_mps, 1.0, non_negative, ">= 0 m/s", "m/s"},
               {"gnss_gate_chi2", &nav.gnss_gate_chi2, 1.0, non_negative, ">= 0", "chi-square threshold"},
               {"gnss_rate_before_entry_hz", &nav.gnss_rate_before_entry_hz, 1.0, non_negative, ">= 0 Hz (0: every fix)", "Hz"},
               {"gnss_rate_before_landing_burn_hz", &nav.gnss_rate_before_landing_burn_hz, 1.0, non_negative,
                ">= 0 Hz (0: every fix)", "Hz"},
               {"gnss_gate_reset_fixes", &reset_fixes, 1.0,
                [](double v) { return v >= 0 && v <= 1e6 && v == std::floor(v); }, "an integer in [0, 1000000]",
                "a count of GNSS fixes"}},
              {"mode", "imu"});
  nav.gnss_gate_reset_fixes = static_cast<int>(reset_fixes);
  if (const auto mode = reader.choice(t, "navigation", "mode", Need::optional, kModes))
    nav.mode = *mode == "perfect" ? NavMode::perfect : NavMode::filter;
  if (const auto imu = reader.choice(t, "navigation", "imu", Need::optional, kImus)) {
    nav.imu = *imu == "tactical_grade" ? ImuConfig::tactical_grade()
              : *imu == "perfect"      ? ImuConfig::perfect()
                                       : ImuConfig::navigation_grade();
  }
}

void parse_control(TomlReader& reader, const toml::table& t, ControlConfig& c) {
  AttitudeControlGains& g = c.gains;
  read_fields(reader, t, "control",
              {{"gnc_rate_hz", &c.gnc_rate_hz, 1.0, positive, "> 0 Hz", "Hz"},
               {"zeta", &g.zeta, 1.0, positive, "> 0", "damping ratio"},
               {"wn_floor_radps", &g.wn_floor_radps, 1.0, positive, "> 0 rad/s", "rad/s"},
               {"wn_ceiling_radps", &g.wn_ceiling_radps, 1.0, positive, "> 0 rad/s", "rad/s"},
               {"aero_margin", &g.aero_margin, 1.0, positive, "> 0", "factor"},
               {"error_ref_deg", &g.error_ref_rad, kDegToRad, positive, "> 0 deg", "degrees"},
               {"ki_fraction", &g.ki_fraction, 1.0, non_negative, ">= 0", "fraction"},
               {"braking_fraction", &g.braking_fraction, 1.0, [](double v) { return v >= 0 && v <= 1; }, "in [0, 1] (0: off)", "fraction"},
               {"roll_wn_radps", &g.roll_wn_radps, 1.0, positive, "> 0 rad/s", "rad/s"},
               {"descent_wn_floor_radps", &c.descent_wn_floor_radps, 1.0, positive, "> 0 rad/s", "rad/s"}});
}

/// Calls `each(table, prefix)` for every table of the array of tables `key` of `parent` (named
/// `name` in messages, e.g. "run.step_windows"), prefix "name[k]"; reports a non-array or a
/// non-table element as expecting `what` (e.g. "from_s, until_s and step_s").
template <typename Each>
void for_each_array_table(TomlReader& reader, const toml::table& parent, std::string_view key, const std::string& name,
                          const std::string& what, Each&& each) {
  const toml::node* node = parent.get(key);
  if (!node) return;
  const toml::array* arr = node->as_array();
  if (!arr) {
    reader.add(node, name, "expected an array of tables [[" + name + "]] with " + what);
    return;
  }
  for (std::size_t k = 0; k < arr->size(); ++k) {
    const std::string prefix = name + "[" + std::to_string(k) + "]";
    if (const toml::table* t = (*arr)[k].as_table()) {
      each(*t, prefix);
    } else {
      reader.add(&(*arr)[k], prefix, "expected a table with " + what);
    }
  }
}

void parse_run(TomlReader& reader, const toml::table& t, MissionRunConfig& r) {
  read_fields(reader, t, "run",
              {{"step_s", &r.step_s, 1.0, [](double v) { return v > 0 && v <= 0.05; }, "in (0, 0.05] s", "seconds"},
               {"output_rate_hz", &r.output_rate_hz, 1.0, positive, "> 0 Hz", "Hz"},
               {"t_start_since_j2000_s", &r.t_start_since_j2000_s, 1.0, any, "seconds", "seconds since J2000"}},
              {"step_windows"});
  for_each_array_table(reader, t, "step_windows", "run.step_windows", "from_s, until_s and step_s",
                       [&](const toml::table& w, const std::string& prefix) {
                         StepWindow win{kNaN(), kNaN(), kNaN()};
                         read_fields(reader, w, prefix,
                                     {{"from_s", &win.from_s, 1.0, non_negative, ">= 0 s", "mission time in seconds"},
                                      {"until_s", &win.until_s, 1.0, non_negative, ">= 0 s", "mission time in seconds"},
                                      {"step_s", &win.step_s, 1.0, [](double v) { return v > 0 && v <= 1.0; },
                                       "in (0, 1] s", "seconds"}});
                         for (const char* key : {"from_s", "until_s", "step_s"})
                           if (!w.contains(key)) reader.add(&w, prefix + "." + key, "missing required key");
                         if (std::isfinite(win.from_s) && std::isfinite(win.until_s) && std::isfinite(win.step_s))
                           r.step_windows.push_back(win);
                       });
}

void parse_failures(TomlReader& reader, const toml::table& root, std::vector<EngineFailure>& out, int n_engines) {
  for_each_array_table(reader, root, "failures", "failures", "engine and t_s", [&](const toml::table& t, const std::string& prefix) {
    double engine = kNaN(), t_s = kNaN();
    read_fields(reader, t, prefix,
                {{"engine", &engine, 1.0, [&](double v) { return std::floor(v) == v && v >= 1 && v <= n_engines; },
                  "an engine number of the vehicle (1..9)", "engine number"},
                 {"t_s", &t_s, 1.0, non_negative, ">= 0 s", "mission time in seconds"}});
    if (!t.contains("engine")) reader.add(&t, prefix + ".engine", "missing required key (engine number 1..9)");
    if (!t.contains("t_s")) reader.add(&t, prefix + ".t_s", "missing required key (mission time in seconds)");
    if (std::isfinite(engine) && std::isfinite(t_s)) out.push_back({static_cast<int>(engine) - 1, t_s});
  });
}

}  // namespace

bool is_mission_file(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  const toml::table table = parse_toml_text(text, path.string());
  return table.contains("launch");
}

MissionConfig parse_mission(const std::string& text, const std::string& file, const std::filesystem::path& folder) {
  const toml::table root = parse_toml_text(text, file);
  IssueList issues(file);
  TomlReader reader(file, issues);
  MissionConfig m;
  m.source_file = file;
  m.config_text = text;
  static constexpr std::array kAllowed = {"name"sv,        "description"sv, "vehicle"sv,    "environment"sv, "launch"sv,
                                          "target"sv,      "upper_stage"sv, "ascent"sv,     "coast"sv,       "boostback"sv,
                                          "entry_burn"sv,  "descent"sv,     "landing_burn"sv, "navigation"sv, "control"sv,
                                          "limits"sv,      "run"sv,         "failures"sv};
  reader.reject_unknown_keys(root, "", kAllowed);
  if (const auto name = reader.string(root, "", "name", Need::required, "the mission's name")) m.name = *name;
  if (const auto d = reader.string(root, "", "description", Need::optional, "free text")) m.description = *d;

  // Vehicle (path relative to the mission's folder).
  if (const auto vehicle = reader.string(root, "", "vehicle", Need::required, "path of the vehicle file")) {
    const std::filesystem::path p = std::filesystem::path(*vehicle).is_absolute() ? std::filesystem::path(*vehicle)
                                                                                  : folder / *vehicle;
    if (!std::filesystem::exists(p)) {
      reader.add(root.get("vehicle"), "vehicle = \"" + *vehicle + "\"",
                 "no such vehicle file '" + p.string() + "' (paths are relative to the mission's folder)");
    } else {
      try {
        m.environment.vehicle = load_vehicle(p);
      } catch (const InputError& e) {
        issues.add(e.what());
      }
    }
  }
  const VehicleConfig& veh = m.environment.vehicle;
  const int n_engines = veh.has_engines ? static_cast<int>(veh.engines.p_BoGimbal_B_m.size()) : 9;

  if (const toml::table* env = reader.table(root, "", "environment", Need::optional))
    parse_environment(reader, *env, m.environment);
  if (const toml::table* t = reader.table(root, "", "launch", Need::required)) parse_site(reader, *t, "launch", m.launch, {});
  if (const toml::table* t = reader.table(root, "", "target", Need::required)) {
    parse_site(reader, *t, "target", m.target, {"deck"});
    if (const toml::table* deck = reader.table(*t, "target", "deck", Need::optional))
      m.deck = parse_deck(*deck, "target.deck", reader);
  }
  if (const toml::table* t = reader.table(root, "", "upper_stage", Need::optional)) parse_upper_stage(reader, *t, m.upper_stage);
  if (const toml::table* t = reader.table(root, "", "ascent", Need::optional)) parse_ascent(reader, *t, m.ascent);
  if (const toml::table* t = reader.table(root, "", "coast", Need::optional)) parse_coast(reader, *t, m.coast);
  if (const toml::table* t = reader.table(root, "", "boostback", Need::optional)) parse_boostback(reader, *t, m.boostback, n_engines);
  if (const toml::table* t = reader.table(root, "", "entry_burn", Need::optional)) parse_entry(reader, *t, m.entry_burn, n_engines);
  if (const toml::table* t = reader.table(root, "", "descent", Need::optional)) parse_descent(reader, *t, m.descent);
  if (const toml::table* t = reader.table(root, "", "landing_burn", Need::optional))
    parse_landing(reader, *t, m.landing_burn, n_engines);
  if (const toml::table* t = reader.table(root, "", "navigation", Need::optional)) parse_navigation(reader, *t, m.navigation);
  if (const toml::table* t = reader.table(root, "", "control", Need::optional)) parse_control(reader, *t, m.control);
  if (const toml::table* t = reader.table(root, "", "limits", Need::optional))
    m.limits = parse_outcome_criteria(*t, "limits", reader);
  if (const toml::table* t = reader.table(root, "", "run", Need::optional)) parse_run(reader, *t, m.run);
  parse_failures(reader, root, m.failures, n_engines);

  // Cross-field checks.
  if (veh.has_engines) {
    const EngineConfig& e = veh.engines.engine;
    m.landing_burn.guidance.throttle_min = e.throttle_min;
    m.landing_burn.guidance.throttle_max = e.throttle_max;
    m.landing_burn.predictor.throttle_max = e.throttle_max;
  }
  if (m.ascent.bucket_throttle_min < veh.engines.engine.throttle_min && veh.has_engines)
    reader.add(root.get("ascent"), "ascent.bucket_throttle_min",
               "must be >= the engines' minimum throttle " + std::to_string(veh.engines.engine.throttle_min));
  const double rate = 1.0 / m.run.step_s;
  if (std::fabs(rate / m.control.gnc_rate_hz - std::round(rate / m.control.gnc_rate_hz)) > 1e-6)
    reader.add(root.get("control"), "control.gnc_rate_hz",
               "must divide the step rate 1/run.step_s = " + std::to_string(rate) + " Hz");
  {
    const toml::node* windows = root.get("run") && root.get("run")->as_table() ? root.get("run")->as_table()->get("step_windows")
                                                                                : nullptr;
    const double gnc_steps = rate / m.control.gnc_rate_hz;
    for (std::size_t k = 0; k < m.run.step_windows.size(); ++k) {
      const StepWindow& w = m.run.step_windows[k];
      const std::string where = "run.step_windows[" + std::to_string(k) + "]";
      const double ratio = w.step_s / m.run.step_s;
      if (std::fabs(ratio - std::round(ratio)) > 1e-6 || std::round(ratio) < 1)
        reader.add(windows, where + ".step_s", "must be a whole multiple of run.step_s = " + std::to_string(m.run.step_s) + " s");
      else if (std::fmod(std::round(ratio), std::round(gnc_steps)) != 0 && std::fmod(std::round(gnc_steps), std::round(ratio)) != 0)
        reader.add(windows, where + ".step_s",
                   "must be a multiple or a divisor of the GNC period 1/control.gnc_rate_hz = " +
                       std::to_string(1.0 / m.control.gnc_rate_hz) + " s");
      if (!(w.until_s > w.from_s)) reader.add(windows, where + ".until_s", "must be > from_s (the window's start)");
      if (k > 0 && !(w.from_s >= m.run.step_windows[k - 1].until_s))
        reader.add(windows, where + ".from_s",
                   "must be >= the previous window's until_s = " + std::to_string(m.run.step_windows[k - 1].until_s) +
                       " s (windows in increasing time, not overlapping)");
    }
  }
  for (const auto& [key, sparse] : {std::pair<const char*, double>{"gnss_rate_before_entry_hz", m.navigation.gnss_rate_before_entry_hz},
                                    {"gnss_rate_before_landing_burn_hz", m.navigation.gnss_rate_before_landing_burn_hz}}) {
    if (!(sparse > 0.0)) continue;
    const double every = m.navigation.gnss.rate_hz / sparse;
    if (!(every >= 1.0 - 1e-9) || std::fabs(every - std::round(every)) > 1e-6)
      reader.add(root.get("navigation"), std::string("navigation.") + key,
                 "must divide the receiver's rate navigation.gnss_rate_hz = " + std::to_string(m.navigation.gnss.rate_hz) +
                     " Hz (a whole number of its fixes per fix taken)");
  }
  if (m.environment.earth.shape != EarthShape::wgs84_ellipsoid)
    reader.add(root.get("environment"), "environment.earth", "a mission flies over the WGS-84 ellipsoid");
  if (issues.size() == 0) {
    try {
      gnc::validate(m.landing_burn.guidance, file + ": landing_burn");
      gnc::validate(m.landing_burn.predictor, file + ": landing_burn");
      validate_imu_config(m.navigation.imu, file + ": navigation.imu");
      validate_gnss_config(m.navigation.gnss, file + ": navigation");
    } catch (const InputError& e) {
      issues.add(e.what());
    }
  }
  issues.throw_if_any();
  m.environment.source_file = file;
  m.environment.config_text = text;
  m.environment.t_start_since_j2000_s = m.run.t_start_since_j2000_s;
  m.environment.rk4_step_s = m.run.step_s;
  return m;
}

MissionConfig load_mission(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return parse_mission(text, path.string(), path.parent_path());
}

}  // namespace touchdown::core
