#include "campaigns/mission_parameters.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "campaigns/rng.h"
#include "campaigns/run_noise.h"
#include "common/error.h"

namespace touchdown::campaigns {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

int engine_count(const core::MissionConfig& mission) {
  const int n = static_cast<int>(mission.vehicle().engines.p_BoGimbal_B_m.size());
  return std::max(n, 1);
}

/// Names and bounds in registration order (one place, so the two lists cannot drift apart).
struct Entry {
  ParameterInfo info;
  ParameterBounds bounds;
};

std::vector<Entry> entries(const core::MissionConfig& mission) {
  const int n_e = engine_count(mission);
  const std::size_t ne = static_cast<std::size_t>(std::min(n_e, core::LaneInputs::kMaxEngines));
  const core::MassModelConfig& mm = mission.vehicle().mass_model;
  const bool tanks = mission.vehicle().has_mass_model && mm.kind == core::MassModelKind::tanks;
  const double dry_kg = mission.vehicle().has_mass_model ? mm.dry_mass_kg() : mission.vehicle().mass.mass_kg;
  // Largest propellant load scale the tanks hold (a column longer than its tank is unphysical).
  double load_max = kInf;
  if (tanks) {
    for (const core::TankConfig* t : {&mm.lox, &mm.rp1})
      if (t->load_kg > 0)
        load_max = std::min(load_max, kPi * t->radius_m * t->radius_m * t->length_m * t->density_kgpm3 / t->load_kg);
  }
  const double radius_m = tanks ? mm.shell_radius_m : kInf;

  auto scalar = [](std::string name, std::string unit, double nominal, std::string description, ParameterBounds b) {
    ParameterInfo info{std::move(name), std::move(unit), nominal, 1, false, std::move(description)};
    return Entry{std::move(info), std::move(b)};
  };
  auto vector = [&](std::string name, std::string unit, double nominal, std::string description, ParameterBounds b) {
    ParameterInfo info{std::move(name), std::move(unit), nominal, ne, true, std::move(description)};
    return Entry{std::move(info), std::move(b)};
  };
  const std::string dry_text = std::to_string(static_cast<long>(std::lround(dry_kg)));
  std::ostringstream load_text;
  load_text << load_max;
  return {
      vector("engine_thrust_scale", "1", 1.0, "momentum thrust of each engine / nominal (flown as mass flow scale / Isp scale)",
             {0.0, 2.0, true, false, "a thrust scale must be in (0, 2]"}),
      vector("engine_isp_scale", "1", 1.0, "specific impulse (exhaust velocity) of each engine / nominal",
             {0.0, 2.0, true, false, "an Isp scale must be in (0, 2]"}),
      vector("engine_misalignment_pitch_rad", "rad", 0.0, "thrust axis misalignment of each engine, pitch gimbal axis",
             {-0.1, 0.1, false, false, "a misalignment is a small angle, |x| <= 0.1 rad"}),
      vector("engine_misalignment_yaw_rad", "rad", 0.0, "thrust axis misalignment of each engine, yaw gimbal axis",
             {-0.1, 0.1, false, false, "a misalignment is a small angle, |x| <= 0.1 rad"}),
      vector("engine_gimbal_bias_pitch_rad", "rad", 0.0, "gimbal actuator null offset of each engine, pitch axis (before the gimbal limit)",
             {-0.1, 0.1, false, false, "a gimbal bias is a small angle, |x| <= 0.1 rad"}),
      vector("engine_gimbal_bias_yaw_rad", "rad", 0.0, "gimbal actuator null offset of each engine, yaw axis (before the gimbal limit)",
             {-0.1, 0.1, false, false, "a gimbal bias is a small angle, |x| <= 0.1 rad"}),
      scalar("throttle_lag_scale", "1", 1.0, "throttle actuator time constant / nominal (every engine)",
             {0.0, 10.0, true, false, "a lag scale must be in (0, 10]"}),
      scalar("gimbal_lag_scale", "1", 1.0, "gimbal actuator time constant / nominal (every engine)",
             {0.0, 10.0, true, false, "a lag scale must be in (0, 10]"}),
      scalar("grid_fin_lag_scale", "1", 1.0, "grid-fin actuator time constant / nominal (every fin)",
             {0.0, 10.0, true, false, "a lag scale must be in (0, 10]"}),
      scalar("dry_mass_delta_kg", "kg", 0.0, "dry mass added at the dry centre of mass (nominal dry mass " + dry_text + " kg)",
             {-dry_kg, kInf, true, false, "the dry mass (" + dry_text + " kg nominal) must stay > 0"}),
      scalar("propellant_load_scale", "1", 1.0, "LOX and RP-1 loads / nominal",
             {0.0, load_max, true, false,
              load_max < kInf ? "a load scale must be > 0 and fit the tanks (<= " + load_text.str() + ")"
                              : "a load scale must be > 0"}),
      scalar("cg_offset_y_m", "m", 0.0, "lateral offset of the centre of mass along y_B",
             {-radius_m, radius_m, true, true, "a lateral CG offset must lie inside the stage radius"}),
      scalar("cg_offset_z_m", "m", 0.0, "lateral offset of the centre of mass along z_B",
             {-radius_m, radius_m, true, true, "a lateral CG offset must lie inside the stage radius"}),
      scalar("inertia_scale", "1", 1.0, "every inertia tensor element / nominal", {0.0, kInf, true, false, "an inertia scale must be > 0"}),
      scalar("ca_scale", "1", 1.0, "axial force coefficient / nominal", {0.0, kInf, false, false, "a coefficient scale must be >= 0"}),
      scalar("cn_scale", "1", 1.0, "normal force coefficient / nominal", {0.0, kInf, false, false, "a coefficient scale must be >= 0"}),
      scalar("density_scale", "1", 1.0, "atmospheric density / US76 at every altitude", {0.0, kInf, true, false, "a density scale must be > 0"}),
      scalar("cm_scale", "1", 1.0, "static pitch/yaw moment coefficients / nominal (on top of cn_scale)",
             {0.0, kInf, false, false, "a coefficient scale must be >= 0"}),
      scalar("grid_fin_scale", "1", 1.0, "grid-fin force coefficients / nominal", {0.0, kInf, false, false, "a coefficient scale must be >= 0"}),
      scalar("wind_surface_speed_mps", "m/s", 0.0, "wind speed at the 10 m reference height (profile model)",
             {0.0, 200.0, false, false, "a wind speed must be in [0, 200] m/s"}),
      scalar("wind_jet_speed_mps", "m/s", 0.0, "jet-stream wind speed at wind_jet_altitude_m (profile model)",
             {0.0, 200.0, false, false, "a wind speed must be in [0, 200] m/s"}),
      scalar("wind_jet_altitude_m", "m", 12000.0, "altitude of the jet-stream speed maximum (profile model)",
             {2000.0, 20000.0, false, false, "the jet altitude must be in [2000, 20000] m (the profile's shape)"}),
      scalar("wind_jet_direction_rad", "rad", 1.5 * kPi, "direction the jet-stream wind blows from, clockwise from north",
             {-kInf, kInf, true, true, "a direction must be finite"}),
      scalar("wind_veer_rad", "rad", 0.0, "surface wind direction minus jet direction (turning with height)",
             {-kPi, kPi, false, false, "a veer angle must be in [-pi, pi]"}),
      scalar("wind_forecast_error_north_mps", "m/s", 0.0, "error of the GNC's wind forecast, north component, every altitude",
             {-50.0, 50.0, false, false, "a forecast error must be in [-50, 50] m/s"}),
      scalar("wind_forecast_error_east_mps", "m/s", 0.0, "error of the GNC's wind forecast, east component, every altitude",
             {-50.0, 50.0, false, false, "a forecast error must be in [-50, 50] m/s"}),
      scalar("target_offset_north_m", "m", 0.0, "true target (deck) position north of the nominal target",
             {-kInf, kInf, true, true, "an offset must be finite"}),
      scalar("target_offset_east_m", "m", 0.0, "true target (deck) position east of the nominal target",
             {-kInf, kInf, true, true, "an offset must be finite"}),
  };
}

/// [lo, hi] that a draw can take: every value an inverse-CDF draw of a uniform in
/// [2^-54, 1 - 2^-53] reaches (campaigns/rng.h), the standard normal range scaled by `z_gain`
/// (> 1 for a correlated member, whose normal is a combination of several).
std::pair<double, double> support(const Distribution& d, double z_gain) {
  static const double z_lo = standard_normal_quantile(u01_open_53(0));
  static const double z_hi = standard_normal_quantile(u01_open_53(~std::uint64_t{0}));
  const double zl = z_gain * z_lo, zh = z_gain * z_hi;
  if (const auto* c = std::get_if<Constant>(&d)) return {c->value, c->value};
  if (const auto* n = std::get_if<Normal>(&d)) return {n->mean + n->sigma * zl, n->mean + n->sigma * zh};
  if (const auto* t = std::get_if<TruncatedNormal>(&d)) return {std::max(t->min, t->mean + t->sigma * z_lo),
                                                                 std::min(t->max, t->mean + t->sigma * z_hi)};
  if (const auto* u = std::get_if<Uniform>(&d)) return {u->min, u->max};
  if (const auto* l = std::get_if<LogNormal>(&d)) return {l->median * std::exp(l->sigma_ln * z_lo), l->median * std::exp(l->sigma_ln * z_hi)};
  const auto& dc = std::get<DiscreteChoice>(d);
  double lo = kInf, hi = -kInf;
  for (std::size_t i = 0; i < dc.values.size(); ++i)
    if (dc.probabilities[i] > 0) lo = std::min(lo, dc.values[i]), hi = std::max(hi, dc.values[i]);
  return {lo, hi};
}

std::string describe(const Distribution& d) {
  std::ostringstream o;
  if (const auto* n = std::get_if<Normal>(&d)) o << "normal(mean " << n->mean << ", sigma " << n->sigma << ")";
  else if (const auto* t = std::get_if<TruncatedNormal>(&d))
    o << "truncated_normal(mean " << t->mean << ", sigma " << t->sigma << ", [" << t->min << ", " << t->max << "])";
  else if (const auto* u = std::get_if<Uniform>(&d)) o << "uniform[" << u->min << ", " << u->max << "]";
  else if (const auto* l = std::get_if<LogNormal>(&d)) o << "lognormal(median " << l->median << ", sigma_ln " << l->sigma_ln << ")";
  else if (std::holds_alternative<DiscreteChoice>(d)) o << "discrete";
  else o << "constant";
  return o.str();
}

std::string format_bound(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

/// "file:line:column: " of a campaign key path, or "file: " when the text cannot tell.
std::string where(const toml::table* root, const std::string& file, const std::string& table, const std::string& key) {
  if (root) {
    if (const toml::table* t = (*root)[table].as_table()) {
      if (const toml::node* node = t->get(key)) {
        const toml::source_region& s = node->source();
        if (s.begin.line > 0)
          return file + ":" + std::to_string(s.begin.line) + ":" + std::to_string(s.begin.column) + ": ";
      }
    }
  }
  return file + ": ";
}

}  // namespace

ParameterRegistry mission_parameter_registry(const core::MissionConfig& mission) {
  ParameterRegistry registry;
  for (Entry& e : entries(mission)) {
    if (e.info.vector)
      registry.add_vector(e.info.name, e.info.unit, e.info.nominal, e.info.count, e.info.description);
    else
      registry.add_scalar(e.info.name, e.info.unit, e.info.nominal, e.info.description);
  }
  return registry;
}

std::vector<ParameterBounds> mission_parameter_bounds(const core::MissionConfig& mission) {
  std::vector<ParameterBounds> bounds;
  for (Entry& e : entries(mission)) bounds.push_back(std::move(e.bounds));
  return bounds;
}

core::WindProfile wind_profile_from_parameters(const WindProfileParameters& p) {
  TOUCHDOWN_CHECK(std::isfinite(p.surface_speed_mps) && p.surface_speed_mps >= 0, p.surface_speed_mps);
  TOUCHDOWN_CHECK(std::isfinite(p.jet_speed_mps) && p.jet_speed_mps >= 0, p.jet_speed_mps);
  TOUCHDOWN_CHECK(p.jet_altitude_m >= 2000.0 && p.jet_altitude_m <= 20000.0, p.jet_altitude_m);
  TOUCHDOWN_CHECK(std::isfinite(p.jet_direction_rad) && std::isfinite(p.veer_rad), p.jet_direction_rad, p.veer_rad);
  const double z_j = p.jet_altitude_m;
  const double u_top = p.surface_speed_mps * std::pow(kWindSurfaceLayerTop_m / kWindReferenceHeight_m, kWindPowerLawExponent);
  auto speed_raw = [&](double z) {
    if (z <= kWindSurfaceLayerTop_m)
      return p.surface_speed_mps * std::pow(std::max(z, kWindReferenceHeight_m) / kWindReferenceHeight_m, kWindPowerLawExponent);
    if (z <= z_j) return u_top + (p.jet_speed_mps - u_top) * (z - kWindSurfaceLayerTop_m) / (z_j - kWindSurfaceLayerTop_m);
    const double f = std::min(1.0, (z - z_j) / kWindJetDecayDepth_m);
    return p.jet_speed_mps * (1.0 - (1.0 - kWindAboveJetFraction) * f);
  };
  // Non-negative by construction; the max() only absorbs rounding (u_top + (0 - u_top) * 1).
  auto speed = [&](double z) { return std::max(0.0, speed_raw(z)); };
  auto direction_rad = [&](double z) { return p.jet_direction_rad + p.veer_rad * std::max(0.0, 1.0 - z / z_j); };
  // Points: the surface layer on a geometric ladder (the power law is curved there), the rest on
  // the piecewise-linear parts, where linear interpolation between points is exact for the speed.
  std::vector<double> z_m = {0.0, 10.0, 30.0, 100.0, 300.0, 1000.0};
  for (int k = 1; k <= 4; ++k) z_m.push_back(kWindSurfaceLayerTop_m + (z_j - kWindSurfaceLayerTop_m) * k / 4.0);
  z_m.push_back(z_j + 0.5 * kWindJetDecayDepth_m);
  z_m.push_back(z_j + kWindJetDecayDepth_m);
  core::WindProfile profile;
  for (double z : z_m) {
    profile.altitude_m.push_back(z);
    profile.v_wind_N_mps.push_back(core::wind_N_from_meteorological(speed(z), direction_rad(z) * 180.0 / kPi));
  }
  return profile;
}

MissionDispersions::MissionDispersions(const core::MissionConfig& mission, const CampaignSpec& spec,
                                       std::uint64_t master_seed)
    : sampler_(spec.dispersions, master_seed), master_seed_(master_seed), n_engines_(engine_count(mission)) {
  const std::string& file = spec.source_file;
  IssueList issues(file);
  // Positions of keys for the messages (the spec was parsed from this text already).
  std::optional<toml::table> root;
  try {
    root = toml::parse(spec.config_text, file);
  } catch (const toml::parse_error&) {
  }
  const toml::table* r = root ? &*root : nullptr;

  const std::vector<Entry> expected = entries(mission);
  const DispersionModel& model = spec.dispersions;
  TOUCHDOWN_CHECK(model.parameters.size() == expected.size(), "the campaign was parsed with another registry",
                  model.parameters.size(), expected.size());
  // z gain of correlated members: |z'_j| <= sum_k |L_jk| max|z|.
  std::vector<double> z_gain(model.parameters.size(), 1.0);
  for (const CorrelatedGroup& g : model.groups) {
    Eigen::MatrixXd l;
    if (!cholesky_lower(g.correlation, l)) continue;  // campaign_spec rejects these
    for (std::size_t j = 0; j < g.members.size(); ++j)
      z_gain[g.members[j]] = l.row(static_cast<Eigen::Index>(j)).cwiseAbs().sum();
  }
  for (std::size_t i = 0; i < model.parameters.size(); ++i) {
    const ParameterModel& pm = model.parameters[i];
    TOUCHDOWN_CHECK(pm.name == expected[i].info.name, pm.name, expected[i].info.name);
    if (std::holds_alternative<Constant>(pm.distribution)) continue;  // the nominal value
    const ParameterBounds& b = expected[i].bounds;
    const auto [lo, hi] = support(pm.distribution, z_gain[i]);
    const bool lo_bad = b.min_exclusive ? !(lo > b.min) : !(lo >= b.min);
    const bool hi_bad = b.max_exclusive ? !(hi < b.max) : !(hi <= b.max);
    if (!lo_bad && !hi_bad) continue;
    const double v = lo_bad ? lo : hi;
    std::string range = std::string(b.min_exclusive ? "(" : "[") + format_bound(b.min) + ", " + format_bound(b.max) +
                        (b.max_exclusive ? ")" : "]");
    issues.add(where(r, file, "dispersions", pm.name) + "dispersions." + pm.name + ": " + describe(pm.distribution) +
               (z_gain[i] > 1.0 ? " (correlated)" : "") + " can draw " + format_bound(v) + ", outside " + range + ": " +
               b.why + (std::holds_alternative<Normal>(pm.distribution) || std::holds_alternative<TruncatedNormal>(pm.distribution)
                            ? " (normal draws reach about mean +- 8.2 sigma; use a truncated_normal with min/max inside "
                              "the range, or a lognormal for a positive quantity)"
                            : ""));
  }

  // Columns of the results file.
  std::set<std::string> seen;
  for (const DrawColumn& c : sampler_.columns()) {
    std::string name = c.name;
    std::replace(name.begin(), name.end(), '.', '_');
    if (!seen.insert(name).second)
      issues.add(file + ": draw column '" + c.name + "' is stored as '" + name +
                 "', which another column already uses: rename the event");
    result_names_.push_back(std::move(name));
  }

  // Parameter columns (every parameter is registered, so every name exists).
  c_thrust_ = sampler_.column_index("engine_thrust_scale[0]");
  c_isp_ = sampler_.column_index("engine_isp_scale[0]");
  c_mis_pitch_ = sampler_.column_index("engine_misalignment_pitch_rad[0]");
  c_mis_yaw_ = sampler_.column_index("engine_misalignment_yaw_rad[0]");
  c_bias_pitch_ = sampler_.column_index("engine_gimbal_bias_pitch_rad[0]");
  c_bias_yaw_ = sampler_.column_index("engine_gimbal_bias_yaw_rad[0]");
  c_throttle_lag_ = sampler_.column_index("throttle_lag_scale");
  c_gimbal_lag_ = sampler_.column_index("gimbal_lag_scale");
  c_fin_lag_ = sampler_.column_index("grid_fin_lag_scale");
  c_dry_ = sampler_.column_index("dry_mass_delta_kg");
  c_prop_ = sampler_.column_index("propellant_load_scale");
  c_cg_y_ = sampler_.column_index("cg_offset_y_m");
  c_cg_z_ = sampler_.column_index("cg_offset_z_m");
  c_inertia_ = sampler_.column_index("inertia_scale");
  c_ca_ = sampler_.column_index("ca_scale");
  c_cn_ = sampler_.column_index("cn_scale");
  c_density_ = sampler_.column_index("density_scale");
  c_cm_ = sampler_.column_index("cm_scale");
  c_fin_ = sampler_.column_index("grid_fin_scale");
  c_wind_surface_ = sampler_.column_index("wind_surface_speed_mps");
  c_wind_jet_ = sampler_.column_index("wind_jet_speed_mps");
  c_wind_alt_ = sampler_.column_index("wind_jet_altitude_m");
  c_wind_dir_ = sampler_.column_index("wind_jet_direction_rad");
  c_wind_veer_ = sampler_.column_index("wind_veer_rad");
  c_forecast_n_ = sampler_.column_index("wind_forecast_error_north_mps");
  c_forecast_e_ = sampler_.column_index("wind_forecast_error_east_mps");
  c_target_n_ = sampler_.column_index("target_offset_north_m");
  c_target_e_ = sampler_.column_index("target_offset_east_m");
  const auto& cols = sampler_.columns();
  has_wind_ = cols[c_wind_surface_].dispersed || cols[c_wind_jet_].dispersed;
  for (std::size_t i = 0; i < model.parameters.size(); ++i) {
    const ParameterModel& pm = model.parameters[i];
    if ((pm.name == "wind_surface_speed_mps" || pm.name == "wind_jet_speed_mps") &&
        std::holds_alternative<Constant>(pm.distribution) && std::get<Constant>(pm.distribution).value != 0.0)
      has_wind_ = true;
  }

  // Events.
  for (const EventModel& e : model.events) {
    const std::string prefix = e.name + ".";
    if (const auto* f = std::get_if<EngineFailureEvent>(&e.event)) {
      if (f->n_engines > static_cast<std::size_t>(n_engines_))
        issues.add(where(r, file, "events", e.name) + "events." + e.name + ".engines = " + std::to_string(f->n_engines) +
                   ": the vehicle '" + mission.vehicle().name + "' has " + std::to_string(n_engines_) + " engines");
      failure_events_.push_back({sampler_.column_index(prefix + "occurred"), sampler_.column_index(prefix + "engine"),
                                 sampler_.column_index(prefix + "time_s")});
    } else {
      const auto& g = std::get<GnssDropoutEvent>(e.event);
      DropoutColumns d{sampler_.column_index(prefix + "count"), {}, {}};
      for (std::size_t k = 0; k + 1 < g.count_probabilities.size(); ++k) {
        d.start.push_back(sampler_.column_index(prefix + "start_s[" + std::to_string(k) + "]"));
        d.duration.push_back(sampler_.column_index(prefix + "duration_s[" + std::to_string(k) + "]"));
      }
      dropout_events_.push_back(std::move(d));
    }
  }
  issues.throw_if_any();
}

core::LaneInputs MissionDispersions::lane_inputs(std::uint64_t i_run, std::span<const double> x) const {
  TOUCHDOWN_CHECK(x.size() == sampler_.n_columns(), x.size(), sampler_.n_columns());
  core::LaneInputs in;
  in.run_index = i_run;
  const int ne = std::min(n_engines_, core::LaneInputs::kMaxEngines);
  for (int e = 0; e < ne; ++e) {
    const std::size_t ue = static_cast<std::size_t>(e);
    const double isp = x[c_isp_ + ue];
    in.engine_isp_scale[ue] = isp;
    in.engine_flow_scale[ue] = x[c_thrust_ + ue] / isp;
    in.engine_misalignment_pitch_rad[ue] = x[c_mis_pitch_ + ue];
    in.engine_misalignment_yaw_rad[ue] = x[c_mis_yaw_ + ue];
    in.engine_gimbal_bias_pitch_rad[ue] = x[c_bias_pitch_ + ue];
    in.engine_gimbal_bias_yaw_rad[ue] = x[c_bias_yaw_ + ue];
  }
  in.throttle_lag_scale = x[c_throttle_lag_];
  in.gimbal_lag_scale = x[c_gimbal_lag_];
  in.grid_fin_lag_scale = x[c_fin_lag_];
  in.dry_mass_delta_kg = x[c_dry_];
  in.propellant_load_scale = x[c_prop_];
  in.cg_offset_y_m = x[c_cg_y_];
  in.cg_offset_z_m = x[c_cg_z_];
  in.inertia_scale = x[c_inertia_];
  in.ca_scale = x[c_ca_];
  in.cn_scale = x[c_cn_];
  in.density_scale = x[c_density_];
  in.cm_scale = x[c_cm_];
  in.grid_fin_scale = x[c_fin_];
  in.wind_forecast_error_N_mps = Eigen::Vector3d(x[c_forecast_n_], x[c_forecast_e_], 0.0);
  if (has_wind_) {
    in.has_wind = true;
    in.wind = wind_profile_from_parameters(
        {x[c_wind_surface_], x[c_wind_jet_], x[c_wind_alt_], x[c_wind_dir_], x[c_wind_veer_]});
  }
  in.target_offset_north_m = x[c_target_n_];
  in.target_offset_east_m = x[c_target_e_];
  for (const FailureColumns& f : failure_events_)
    if (x[f.occurred] > 0.5) in.failures.push_back({static_cast<int>(x[f.engine]), x[f.time]});
  for (const DropoutColumns& d : dropout_events_) {
    const std::size_t count = static_cast<std::size_t>(x[d.count]);
    for (std::size_t k = 0; k < count && k < d.start.size(); ++k) {
      const double start = x[d.start[k]], duration = x[d.duration[k]];
      if (duration > 0) in.gnss_dropouts.push_back({start, start + duration});
    }
  }
  in.noise = std::make_shared<RunNormalSource>(master_seed_, i_run);
  return in;
}

core::LaneInputs MissionDispersions::lane_inputs(std::uint64_t i_run) const {
  const std::vector<double> draws = sampler_.sample_run(i_run);
  return lane_inputs(i_run, draws);
}

}  // namespace touchdown::campaigns
