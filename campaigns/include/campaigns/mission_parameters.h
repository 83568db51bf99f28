#pragma once
/// The dispersible parameters of a mission flight and the map from one run's draws to the
/// mission engine's per-run inputs (core::LaneInputs). Documented in docs/campaign_runner.md
/// ("Parameters") and, with the default values and their sources, docs/campaign_defaults.md.
///
/// Registered parameters (registration order = draw column order; n_e = the vehicle's engines):
///
/// | name | unit | nominal | LaneInputs field |
/// |---|---|---|---|
/// | engine_thrust_scale[n_e]          | 1   | 1 | engine_flow_scale = thrust / isp scale |
/// | engine_isp_scale[n_e]             | 1   | 1 | engine_isp_scale (exhaust velocity) |
/// | engine_misalignment_pitch_rad[n_e]| rad | 0 | engine_misalignment_pitch_rad |
/// | engine_misalignment_yaw_rad[n_e]  | rad | 0 | engine_misalignment_yaw_rad |
/// | dry_mass_delta_kg                 | kg  | 0 | dry_mass_delta_kg |
/// | propellant_load_scale             | 1   | 1 | propellant_load_scale |
/// | cg_offset_y_m, cg_offset_z_m      | m   | 0 | cg_offset_y_m, cg_offset_z_m |
/// | inertia_scale                     | 1   | 1 | inertia_scale |
/// | ca_scale, cn_scale                | 1   | 1 | ca_scale, cn_scale |
/// | density_scale                     | 1   | 1 | density_scale |
/// | cm_scale                          | 1   | 1 | cm_scale (pitch/yaw moment, on top of cn_scale) |
/// | grid_fin_scale                    | 1   | 1 | grid_fin_scale (fin force coefficients) |
/// | wind_surface_speed_mps            | m/s | 0 | wind (profile model below) |
/// | wind_jet_speed_mps                | m/s | 0 | wind |
/// | wind_jet_altitude_m               | m   | 12000 | wind |
/// | wind_jet_direction_rad            | rad | 3 pi / 2 (from the west) | wind |
/// | wind_veer_rad                     | rad | 0 | wind |
/// | target_offset_north_m, target_offset_east_m | m | 0 | target_offset_* |
/// | wind_forecast_error_north_mps, wind_forecast_error_east_mps | m/s | 0 | wind_forecast_error_N_mps |
///
/// Engine thrust: the Merlin-like engine model's momentum thrust is mdot * v_e, so a thrust scale
/// T and an Isp (exhaust velocity) scale I are flown as a mass-flow scale T / I and an exhaust
/// velocity scale I: the pressure thrust (p_e - p_a) A_e is not scaled.
///
/// Events (any name; the kind decides): an `engine_failure` event that occurs adds
/// core::EngineFailure{engine, time}; a `gnss_dropout` event adds one core::GnssDropout
/// [start, start + duration) per outage (zero-length outages are dropped).
///
/// Sensor errors (IMU turn-on biases, scale factors, misalignments, Gauss-Markov biases and white
/// noise; GNSS noise) are not draw columns: the sensor models draw them from the run's
/// RunNormalSource (campaigns/run_noise.h), a pure function of (seed, run index).
///
/// Wind profile model (wind_profile_from_parameters): a steady, horizontal wind built from five
/// draws, relative to the Earth, as a function of geometric altitude z:
/// - Speed. Surface layer z <= 1000 m: the power law U(z) = U_s (max(z, 10 m) / 10 m)^(1/7), with
///   U_s the speed at the 10 m reference height of surface observations (WMO No. 8, 2018, vol. I
///   ch. 5) and the 1/7 exponent of a neutral surface layer over open terrain (Peterson &
///   Hennessey, J. Appl. Meteorol. 17, 1978, 390-394; NASA/TM-2008-215633 uses power laws of this
///   kind for the KSC ground-wind profile). From 1000 m to the jet altitude z_j the
///   speed changes linearly to the jet-stream speed U_j; above, it falls linearly to 0.3 U_j at
///   z_j + 8 km and is held beyond (a tropospheric jet maximum near 10-14 km with weaker winds
///   above: the shape of the Kennedy Space Center upper-air wind profiles in the winds chapter
///   of NASA/TM-2008-215633, Johnson (ed.), "Terrestrial Environment (Climatic) Criteria
///   Guidelines for Use in Aerospace Vehicle Development, 2008 Revision").
/// - Direction (meteorological, the direction the wind blows FROM, clockwise from north): theta_j
///   at and above the jet; below it the direction turns linearly with altitude by `veer` to
///   theta_j + veer at the surface (directional shear: boundary-layer turning and the thermal
///   wind).
/// Validity: a deterministic mean profile per run; gusts, turbulence and the time variation over
/// the flight are not modelled, nor seasonal statistics (the campaign supplies the distributions).
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "campaigns/campaign_spec.h"
#include "campaigns/distributions.h"
#include "core/mission.h"
#include "core/mission_config.h"
#include "core/wind.h"

namespace touchdown::campaigns {

/// Physical range a parameter's draws must stay in (checked against the whole support of its
/// distribution before any run; inclusive bounds unless the flags say otherwise).
struct ParameterBounds {
  double min = -std::numeric_limits<double>::infinity();  ///< [parameter unit]
  double max = std::numeric_limits<double>::infinity();   ///< [parameter unit]
  bool min_exclusive = false;
  bool max_exclusive = false;
  std::string why;  ///< reason, for messages ("a mass scale must be > 0")
};

/// The registry of a mission's dispersible parameters (names, units, nominal values, element
/// counts: see the file comment) for parse_campaign.
ParameterRegistry mission_parameter_registry(const core::MissionConfig& mission);

/// Physical bounds of each parameter of mission_parameter_registry(mission), in the same order.
std::vector<ParameterBounds> mission_parameter_bounds(const core::MissionConfig& mission);

/// The five draws of the wind profile model (file comment).
struct WindProfileParameters {
  double surface_speed_mps = 0;   ///< [m/s] U_s at 10 m, >= 0
  double jet_speed_mps = 0;       ///< [m/s] U_j, >= 0
  double jet_altitude_m = 12000;  ///< [m] z_j, in [2000, 20000]
  double jet_direction_rad = 0;   ///< [rad] theta_j, direction the wind blows from, clockwise from north
  double veer_rad = 0;            ///< [rad] surface direction minus jet direction
};

/// Reference height of the surface wind speed [m] and the surface-layer exponent.
inline constexpr double kWindReferenceHeight_m = 10.0;
inline constexpr double kWindSurfaceLayerTop_m = 1000.0;
inline constexpr double kWindPowerLawExponent = 1.0 / 7.0;
/// Above the jet: the speed falls to this fraction of U_j over kWindJetDecayDepth_m.
inline constexpr double kWindAboveJetFraction = 0.3;
inline constexpr double kWindJetDecayDepth_m = 8000.0;

/// The wind profile of the model in the file comment (points from 0 m to z_j + 8 km, NED
/// components, vertical component 0). Precondition (TOUCHDOWN_CHECK): speeds finite and >= 0,
/// jet altitude in [2000, 20000] m, directions finite.
core::WindProfile wind_profile_from_parameters(const WindProfileParameters& parameters);

/// A campaign's dispersions bound to its mission: the sampler and the map from a run's draws to
/// core::LaneInputs.
class MissionDispersions {
 public:
  /// Checks the campaign against the mission and builds the sampler with `master_seed`. Throws
  /// InputError (naming the campaign file, with line:column when the TOML has them) listing every
  /// problem: a distribution whose support leaves the parameter's physical range (e.g. a normal
  /// that can draw a negative inertia scale: the draws reach about mean +- 8.2 sigma), an engine
  /// failure event with more engines than the vehicle has, two draw columns with the same
  /// results-file name.
  MissionDispersions(const core::MissionConfig& mission, const CampaignSpec& spec, std::uint64_t master_seed);

  const DispersionSampler& sampler() const { return sampler_; }
  /// Draw columns (DispersionSampler::columns()).
  const std::vector<DrawColumn>& columns() const { return sampler_.columns(); }
  /// Name of draw column `c` in the results file: the draw name with '.' replaced by '_'
  /// ("engine_out.time_s" -> "engine_out_time_s"; "engine_thrust_scale[3]" unchanged).
  const std::vector<std::string>& result_column_names() const { return result_names_; }
  /// True when a wind parameter is dispersed or has a non-zero nominal speed: every run then flies
  /// its own profile instead of the mission's [environment] wind.
  bool disperses_wind() const { return has_wind_; }

  /// The inputs of run `i_run` from its draws (`draws.size() == columns().size()`), with the
  /// run's sensor noise source RunNormalSource(master_seed, i_run). Pure; thread-safe.
  core::LaneInputs lane_inputs(std::uint64_t i_run, std::span<const double> draws) const;
  /// Same, sampling the draws.
  core::LaneInputs lane_inputs(std::uint64_t i_run) const;

 private:
  DispersionSampler sampler_;
  std::uint64_t master_seed_;
  int n_engines_ = 0;
  std::vector<std::string> result_names_;
  // Column of each parameter's first element.
  std::size_t c_thrust_ = 0, c_isp_ = 0, c_mis_pitch_ = 0, c_mis_yaw_ = 0, c_bias_pitch_ = 0, c_bias_yaw_ = 0,
              c_throttle_lag_ = 0, c_gimbal_lag_ = 0, c_fin_lag_ = 0, c_dry_ = 0, c_prop_ = 0, c_cg_y_ = 0,
              c_cg_z_ = 0, c_inertia_ = 0, c_ca_ = 0, c_cn_ = 0, c_density_ = 0, c_cm_ = 0, c_fin_ = 0, c_forecast_n_ = 0, c_forecast_e_ = 0, c_wind_surface_ = 0, c_wind_jet_ = 0,
              c_wind_alt_ = 0, c_wind_dir_ = 0, c_wind_veer_ = 0, c_target_n_ = 0, c_target_e_ = 0;
  bool has_wind_ = false;
  struct FailureColumns {
    std::size_t occurred, engine, time;
  };
  struct DropoutColumns {
    std::size_t count;
    std::vector<std::size_t> start, duration;
  };
  std::vector<FailureColumns> failure_events_;
  std::vector<DropoutColumns> dropout_events_;
};

}  // namespace touchdown::campaigns
