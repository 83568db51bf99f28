#pragma once
/// Mission files (`data/missions/*.toml`, docs/mission_format.md): a booster flight from liftoff to
/// a propulsive landing on a target, with the phase parameters, guidance, navigation and control
/// settings, scheduled failures and run settings that `touchdown fly MISSION.toml`, the campaign
/// runner and `touchdown replay` share.
///
///     name = "asds"
///     vehicle = "../vehicles/booster.toml"    # relative to this file
///     [environment]                           # as in a scenario file (earth, gravity, atmosphere, wind)
///     [launch]   lat_deg, lon_deg, alt_m, azimuth_deg
///     [target]   name, lat_deg, lon_deg, alt_m, [target.deck]
///     [upper_stage]  mass_kg, cg_x_m, ...     # second stage + payload mass simulator, separated after MECO
///     [ascent] [coast] [boostback] [entry_burn] [descent] [landing_burn] [navigation] [control] [run]
///     [limits]                                # outcome criteria (core/outcome.h parse_outcome_criteria)
///     [[failures]] engine = 3, t_s = 60.0     # engine-out events
///
/// Parsing is strict (unknown keys, wrong types, unphysical values), every problem reported with
/// file:line:column, key, value and the expectation, all at once (InputError).
#include <filesystem>
#include <string>
#include <vector>

#include "core/attitude_control.h"
#include "core/landing_guidance.h"
#include "core/gnss_model.h"
#include "core/imu_model.h"
#include "core/landing_guidance.h"
#include "core/landing_legs.h"
#include "core/nav_filter.h"
#include "core/outcome.h"
#include "core/scenario_config.h"

namespace touchdown::core {

/// A point on the Earth (launch site or target).
struct SiteConfig {
  std::string name;
  double lat_rad = 0;  ///< [rad] geodetic latitude (WGS-84)
  double lon_rad = 0;  ///< [rad] longitude, positive east
  double alt_m = 0;    ///< [m] height above the ellipsoid (target: of the deck surface)
};

/// Second stage and payload carried to MECO as a rigid point mass with inertia on the booster's axis
/// (docs/mission_format.md explains why the reference mission carries one).
struct UpperStageConfig {
  bool present = false;
  double mass_kg = 0;                   ///< [kg]
  double cg_x_m = 0;                    ///< [m] body x of its centre of mass
  double inertia_transverse_kgm2 = 0;   ///< [kg m^2] about its own CG, pitch/yaw
  double inertia_axial_kgm2 = 0;        ///< [kg m^2] about its own CG, roll
  double separation_delay_s = 2.0;      ///< [s] after MECO
};

/// Ascent: vertical rise, pitch kick, gravity turn with a dynamic-pressure throttle bucket, MECO.
struct AscentConfig {
  double azimuth_rad = 1.5707963267948966;  ///< [rad] launch azimuth (flight direction) from north
  double vertical_rise_s = 6.0;     ///< [s] after liftoff: thrust axis along the local vertical
  double pitch_kick_rad = 0.05;     ///< [rad] kick angle from the vertical toward the azimuth
  double pitch_kick_ramp_s = 4.0;   ///< [s] the kick is ramped in over this time, then held
  double pitch_kick_max_s = 20.0;   ///< [s] longest hold before the gravity turn (velocity caught up)
  double qbar_limit_pa = 32000.0;   ///< [Pa] dynamic pressure the bucket holds the flight below
  double bucket_start_fraction = 0.8;  ///< throttle down starts at this fraction of the limit
  double bucket_throttle_min = 0.6; ///< lowest throttle of the bucket
  double axial_accel_limit_mps2 = 49.0;  ///< [m/s^2] throttle limits the thrust acceleration (5 g)
  double meco_propellant_kg = 40000.0;   ///< [kg] MECO at the latest when the engine propellant falls to this
  /// MECO when the booster's predicted impact point (coast, planned entry burn, drag) reaches the
  /// target along the ground track ("range cutoff"); the propellant floor above stays the limit.
  bool meco_on_predicted_impact = false;
  double meco_predict_start_s = 100.0;   ///< [s] first prediction
  double meco_time_max_s = 200.0;        ///< [s] MECO at the latest at this time
  /// Flight-path-angle reference of the gravity turn (empty: pure zero-alpha turn): the thrust axis
  /// is turned off the velocity by gamma_gain * (gamma_ref(h) - gamma), at most gamma_max_aoa_rad,
  /// so that winds and dispersions do not grow into a flat or lofted ascent.
  std::vector<double> gamma_ref_altitude_m;  ///< [m] increasing
  std::vector<double> gamma_ref_rad;         ///< [rad] flight-path angle above the horizontal
  double gamma_gain = 1.0;                   ///< [rad/rad]
  double gamma_max_aoa_rad = 0.0524;         ///< [rad] 3 deg
  /// [Pa rad] load bound of the flight-path-angle hold (0: off): the angle off the velocity may grow
  /// to gamma_qalpha_max_parad / qbar where that exceeds gamma_max_aoa_rad, up to
  /// gamma_max_aoa_low_q_rad (the structural load goes with qbar x alpha, so low in the ascent,
  /// where the turn is set, the hold may use more angle than at maximum dynamic pressure).
  double gamma_qalpha_max_parad = 0.0;
  double gamma_max_aoa_low_q_rad = 0.1396;   ///< [rad] 8 deg
  /// Cross-track loop (pitch kick and gravity turn): the thrust axis is tilted out of its pitch
  /// plane by -(y' + y / cross_track_position_tau_s) / (cross_track_tau_s a), at most
  /// cross_track_max_rad, with y the distance from the ascent plane (the great circle along the
  /// launch azimuth) and a the full-thrust acceleration. 0 turns it off.
  double cross_track_tau_s = 5.0;            ///< [s] velocity time constant
  double cross_track_position_tau_s = 20.0;  ///< [s] position time constant
  double cross_track_max_rad = 0.0524;       ///< [rad] 3 deg
};

/// Coast, flip and RCS attitude hold (phase-plane logic with a deadband).
struct CoastConfig {
  double flip_delay_s = 3.0;               ///< [s] after stage separation
  double slew_rate_max_radps = 0.14;       ///< [rad/s] commanded rate limit of RCS slews (8 deg/s)
  double deadband_rad = 0.035;             ///< [rad] attitude deadband (2 deg)
  double rate_deadband_radps = 0.005;      ///< [rad/s] rate deadband
  double phase_plane_gain_s = 3.0;         ///< [s] switching line e + k w (slew time constant)
  /// Fraction f of the RCS's angular acceleration alpha on an axis that the commanded rate may
  /// need to stop: the rate is at most sqrt(2 f alpha (|theta| - deadband)), a braking curve (0
  /// turns it off, leaving the linear line and the slew limit, which overshot the flip's end by
  /// 10 deg and spent 80 kg of gas coming back).
  double braking_fraction = 0.7;
  double flip_done_error_rad = 0.087;      ///< [rad] flip complete below this pointing error (5 deg)
  double flip_done_rate_radps = 0.02;      ///< [rad/s] ... and this rate
};

/// Boostback burn (return to launch site): steers the predicted impact point onto the target.
struct BoostbackConfig {
  bool enabled = false;
  std::vector<int> engines{0, 1, 5};  ///< engines lit (centre + two opposite ring engines)
  double throttle = 1.0;
  double aim_offset_m = 0.0;          ///< [m] aim this far beyond the target along the boostback ground track
  double cutoff_miss_m = 300.0;       ///< [m] stop when the predicted impact is this close to the aim point
  double max_duration_s = 120.0;      ///< [s]
};

/// Entry burn: a few engines slow the booster in the upper atmosphere.
struct EntryBurnConfig {
  bool enabled = true;
  std::vector<int> engines{0, 1, 5};
  double throttle = 1.0;
  double start_altitude_m = 60000.0;  ///< [m] lit when descending through this altitude
  double end_speed_mps = 700.0;       ///< [m/s] cut when the Earth-relative speed falls below
  double max_duration_s = 40.0;       ///< [s]
  double min_propellant_kg = 8000.0;  ///< [kg] cut when the propellant falls to this (landing-burn reserve)
  double steer_gain = 2.0;            ///< [-] thrust-direction correction per (predicted miss / range-to-go)
  double steer_max_rad = 0.17;        ///< [rad] largest steering angle off retrograde (10 deg)
  /// [s] The steering re-predicts the landing point every second over the burn's last 15 s (at the
  /// present deceleration) and this often before (1: every second throughout).
  double early_predict_period_s = 1.0;
};

/// Aerodynamic descent: grid fins steer the booster toward the target.
/// Aerodynamic descent (grid fins, engines off): the lateral acceleration 3 ZEM / t_go^2 on the
/// predicted ballistic impact point (docs/gnc/mission_phases.md), realised as a tilt to the airflow.
struct DescentConfig {
  double zem_gain = 3.0;              ///< [-] N of a = N ZEM / t_go^2 (3: optimal for a free terminal velocity)
  double min_tgo_s = 4.0;             ///< [s] floor of t_go (bounds the gain near the ground)
  /// The predictor and the drag estimate use the flight's wind profile as a day-of-launch forecast
  /// (a sounding uploaded before launch, as recovery operations do; the forecast error is not
  /// modelled: the GNC knows the profile the run flies). false: the GNC assumes calm air.
  bool wind_forecast = false;
  double tilt_max_rad = 0.17;         ///< [rad] largest commanded angle between body axis and airflow
  double qbar_min_pa = 1500.0;        ///< [Pa] below: no lateral steering (fins ineffective)
  double ballistic_drag_area_m2 = 12.0;  ///< [m^2] C_D A of the booster engine-first (impact predictor)
  double predictor_step_s = 1.0;      ///< [s] impact predictor step (midpoint rule)
  /// [s] Step of the predictor's coast segments more than 12 km above its stop altitude, flown with
  /// the classical RK4 (0: the midpoint rule at predictor_step_s there too). Four evaluations per
  /// step: cheaper than the midpoint rule once it exceeds twice predictor_step_s, and more accurate.
  double predictor_high_step_s = 0.0;
  /// [s] The aerodynamic descent re-predicts its landing point this often (between predictions the
  /// ZEM law counts t_go down from the last one). A multiple of the GNC period is best: the
  /// predictions then fall on the GNC grid at this spacing.
  double predict_period_s = 0.5;
  /// [s] The descent aims the predicted landing point this many seconds of the forecast surface
  /// wind upwind of the target (0: at the target; needs wind_forecast).
  double upwind_aim_s = 0.0;
  /// [s] Time constant of the in-flight correction of the wind forecast (0: off; needs
  /// wind_forecast). In the aerodynamic descent, every 0.2 s while the forecast-relative dynamic
  /// pressure is at least wind_estimate_qbar_min_pa, the lateral specific force the IMU measures is
  /// compared with the body's and the grid fins' models at the forecast-relative airflow; the
  /// horizontal wind change that explains the difference (Gauss-Newton, a 2x2 Jacobian by finite
  /// differences) moves the forecast, at every altitude, by 0.2 s / tau of itself. The predictor,
  /// the aim upwind and the attitude loop's airflow then use the corrected forecast.
  double wind_estimate_tau_s = 0.0;
  double wind_estimate_qbar_min_pa = 3000.0;  ///< [Pa] lowest dynamic pressure of the estimate
};

/// Landing burn on one engine with the closed-loop powered-descent law.
struct LandingBurnConfig {
  int engine = 0;
  gnc::LandingGuidanceConfig guidance;
  gnc::IgnitionPredictorConfig predictor;
  double ignition_lead_s = 0.6;       ///< [s] command ignition this long before the predicted point (start-up transient)
  double legs_deploy_altitude_m = 300.0;  ///< [m] above the deck
  /// Above this height the burn flies a steered gravity turn (thrust against the velocity, tilted
  /// toward the predicted stop point's miss) and hands over to the ZEM/ZEV law below; 0: the law
  /// from ignition.
  double gravity_turn_height_m = 0.0;
  /// The law's aerodynamic-acceleration input is sensed (specific force minus modelled thrust,
  /// filtered) instead of the drag model along the Earth-relative velocity.
  bool sensed_disturbance = false;
  double gravity_turn_steer_gain = 4.0;       ///< [-] tilt per (predicted miss / range to the stop point)
  double gravity_turn_steer_max_rad = 0.087;  ///< [rad] 5 deg
  /// [m] the law aims the leg tips this high above the deck (its plan reaches the touchdown speed
  /// there, leaving the throttle actuator's lag and rate limit a margin in the last metres).
  double aim_height_m = 0.0;
  /// The point whose horizontal position and velocity the ZEM/ZEV law steers: false, the centre of
  /// mass; true, the gimbal's centre of percussion (gnc::percussion_distance_m ahead of the centre
  /// of mass along the thrust axis), which removes the right-half-plane zero of gimballed lateral
  /// control from the loop (docs/gnc/mission_phases.md). The vertical channel keeps the centre of
  /// mass; at touchdown, upright and nearly still, the two points coincide horizontally.
  bool steer_percussion_point = false;
  /// The RCS adds pitch/yaw moment where the attitude loop asks for more than the landing engine's
  /// gimbal can give (the roll phase plane keeps its thrusters): the thrusters whose pitch/yaw
  /// moment points along the excess fire (docs/gnc/mission_phases.md, session 10).
  bool rcs_pitch_yaw_assist = false;
};

/// Navigation settings.
struct NavigationConfig {
  NavMode mode = NavMode::filter;
  ImuConfig imu = ImuConfig::navigation_grade();
  GnssConfig gnss;
  double gnss_gate_chi2 = 33.11;   ///< chi-square(6) gate at 1e-5 (0: off)
  /// Gate lock-out recovery (NavFilterConfig::gnss_gate_reset_fixes): after this many gated fixes
  /// in a row (20: 2 s at 10 Hz, where a false rejection at the 1e-5 gate happens once in 10^5
  /// fixes) the next one is taken with the covariance raised. 0: off.
  int gnss_gate_reset_fixes = 20;
  /// [Hz] rate at which the filter takes the receiver's fixes from liftoff until the entry burn
  /// starts (the fixes whose epoch k / gnss.rate_hz has k a multiple of gnss.rate_hz / this); every
  /// fix from the entry burn on. 0: every fix throughout. The receiver runs at gnss.rate_hz either
  /// way (its error processes and draws are the same). The ascent and the coast are flown on the
  /// IMU between fixes; the entry burn, the descent and the landing, which aim with the estimate,
  /// get the full rate (docs/gnc/navigation.md).
  double gnss_rate_before_entry_hz = 0.0;
  /// [Hz] rate at which the filter takes the receiver's fixes from the entry burn's start until the
  /// landing burn lights (the same rule: epochs k with k a multiple of gnss.rate_hz / this); every
  /// fix from the landing burn on. 0: every fix (docs/gnc/navigation.md).
  double gnss_rate_before_landing_burn_hz = 0.0;
  NavInitialEstimate initial_sigmas;  ///< sigmas only (the mean is the truth at liftoff)
};

/// Control settings.
struct ControlConfig {
  AttitudeControlGains gains;
  double gnc_rate_hz = 50.0;   ///< [Hz] guidance/control update rate (a divisor of the step rate)
  /// [rad/s] lowest pitch/yaw natural frequency after MECO (engine first, the body is statically
  /// stable and the ascent's floor would leave the loop too slow against its aerodynamic moments).
  double descent_wn_floor_radps = 1.5;
};


/// A span of mission time flown at a coarser step (MissionRunConfig::step_windows).
struct StepWindow {
  double from_s = 0.0;   ///< [s] mission time where the window starts (rounded up to the fine grid)
  double until_s = 0.0;  ///< [s] mission time where it ends (rounded down to the fine grid)
  double step_s = 0.0;   ///< [s] step inside the window
};

/// Run settings.
struct MissionRunConfig {
  double step_s = 0.01;          ///< [s] fixed RK4 step
  double output_rate_hz = 10.0;  ///< [Hz] trajectory rows
  double t_start_since_j2000_s = 0.0;
  /// Step windows ([[run.step_windows]]): from from_s to until_s of mission time every lane steps
  /// (and runs its GNC) at step_s instead of the fine step: the windows are the same for every run,
  /// so a run's steps never depend on the other runs of its batch. Meant for the parts of a flight
  /// whose dynamics are slow (the ascent after the pitch-over, the coast between the flip and the
  /// entry burn, the aerodynamic descent); a lane whose phase changes inside a window still flies,
  /// at the coarser rate. Each step_s is a whole multiple of the fine step and a multiple or a
  /// divisor of the GNC period, at most 0.2 s (the navigation filter's largest step); windows are
  /// in increasing time and do not overlap. Empty: the fine step throughout.
  std::vector<StepWindow> step_windows;
};

/// An engine failing at a given time.
struct EngineFailure {
  int engine = 0;   ///< 0 .. n_engines - 1
  double t_s = 0;   ///< [s] mission time
};

/// Everything a mission flight needs.
struct MissionConfig {
  std::string name;
  std::string description;
  std::string source_file;
  std::string config_text;      ///< verbatim mission file
  ScenarioConfig environment;   ///< environment fields and the vehicle (initial/run fields unused)
  SiteConfig launch;
  SiteConfig target;
  DeckConfig deck;
  UpperStageConfig upper_stage;
  AscentConfig ascent;
  CoastConfig coast;
  BoostbackConfig boostback;
  EntryBurnConfig entry_burn;
  DescentConfig descent;
  LandingBurnConfig landing_burn;
  NavigationConfig navigation;
  ControlConfig control;
  OutcomeCriteria limits;       ///< [limits]: outcome criteria, structural limits, time limit
  MissionRunConfig run;
  std::vector<EngineFailure> failures;
  const VehicleConfig& vehicle() const { return environment.vehicle; }
};

/// True if the TOML file is a mission (it has a [launch] table).
bool is_mission_file(const std::filesystem::path& path);

/// Reads a mission file and the vehicle it names. Throws InputError listing every problem.
MissionConfig load_mission(const std::filesystem::path& path);

/// Parses mission text; `file` names it in messages, `folder` resolves the vehicle path.
MissionConfig parse_mission(const std::string& text, const std::string& file, const std::filesystem::path& folder);

}  // namespace touchdown::core
