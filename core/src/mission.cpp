#include "core/mission.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/atmosphere.h"
#include "core/attitude_control.h"
#include "core/body_aero.h"
#include "core/fast_geodesy.h"
#include "core/flight.h"
#include "core/grid_fins.h"
#include "core/lateral_force_inversion.h"
#include "core/landing_legs.h"
#include "core/mass_model.h"
#include "core/nav_filter.h"
#include "core/normal_quantile.h"
#include "core/propulsion.h"
#include "core/rcs.h"
#include "core/rigid_body.h"
#include "core/rk4.h"

namespace touchdown::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kG0 = kStandardGravity_mps2;
/// [m] Height above the deck below which the aerodynamic descent asks the landing-burn ignition
/// predictor (its troposphere model) whether to light; above, it steers by the impact predictor.
constexpr double kIgnitionHandover_m = 10000.0;

double clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

/// Unit vector, or `fallback` for a (near) zero vector.
Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Vec3(v / n) : fallback;
}

/// [same unit as v_N] A local North-East-Down vector `v_N` in E axes, at the point whose geodetic
/// latitude and longitude have the sines and cosines sl, cl, so, co: north = (-sl co, -sl so, cl),
/// east = (-so, co, 0), down = -(cl co, cl so, sl) (the columns of R_EN, core/frames.h). For the
/// wind forecast, which the predictor and the GNC evaluate at every step.
Vec3 ned_to_E(double sl, double cl, double so, double co, const Vec3& v_N) {
  return Vec3(-sl * co, -sl * so, cl) * v_N.x() + Vec3(-so, co, 0.0) * v_N.y() - Vec3(cl * co, cl * so, sl) * v_N.z();
}

/// Standard normals from a run's key: the deterministic default noise of a lane (the campaign
/// passes its own counter-based source through LaneInputs::noise).
std::shared_ptr<const NormalSource> default_noise() {
  static const auto source = std::make_shared<HashNormalSource>(0x7d0c5eedULL);
  return source;
}

/// Point-mass state for the impact predictor.
struct PointState {
  Vec3 p_E_m;
  Vec3 v_E_mps;
  double mass_kg;
};

}  // namespace

const char* to_string(MissionPhase phase) {
  switch (phase) {
    case MissionPhase::prelaunch: return "prelaunch";
    case MissionPhase::vertical_rise: return "vertical_rise";
    case MissionPhase::pitch_kick: return "pitch_kick";
    case MissionPhase::gravity_turn: return "gravity_turn";
    case MissionPhase::meco_coast: return "meco_coast";
    case MissionPhase::flip: return "flip";
    case MissionPhase::boostback: return "boostback";
    case MissionPhase::coast: return "coast";
    case MissionPhase::entry_burn: return "entry_burn";
    case MissionPhase::aero_descent: return "aero_descent";
    case MissionPhase::landing_burn: return "landing_burn";
    case MissionPhase::finished: return "finished";
    case MissionPhase::kCount: break;
  }
  return "unknown";
}

const char* to_string(MissionEvent event) {
  switch (event) {
    case MissionEvent::liftoff: return "liftoff";
    case MissionEvent::throttle_down: return "throttle_down";
    case MissionEvent::throttle_up: return "throttle_up";
    case MissionEvent::meco: return "meco";
    case MissionEvent::stage_separation: return "stage_separation";
    case MissionEvent::flip_start: return "flip_start";
    case MissionEvent::flip_end: return "flip_end";
    case MissionEvent::boostback_start: return "boostback_start";
    case MissionEvent::boostback_end: return "boostback_end";
    case MissionEvent::grid_fin_deploy: return "grid_fin_deploy";
    case MissionEvent::entry_burn_start: return "entry_burn_start";
    case MissionEvent::entry_burn_end: return "entry_burn_end";
    case MissionEvent::landing_burn_start: return "landing_burn_start";
    case MissionEvent::legs_deploy: return "legs_deploy";
    case MissionEvent::touchdown: return "touchdown";
    case MissionEvent::engine_cutoff: return "engine_cutoff";
    case MissionEvent::engine_failure: return "engine_failure";
    case MissionEvent::kCount: break;
  }
  return "unknown";
}

std::vector<ColumnSpec> mission_columns(int n_engines, int n_fins) {
  std::vector<ColumnSpec> c = flight_columns();
  c.push_back({"phase", "1", "mission phase code (names in the phase_legend attribute)"});
  c.push_back({"propellant_kg", "kg", "engine propellant left (LOX + RP-1)"});
  c.push_back({"prop_lox_kg", "kg", "liquid oxygen left"});
  c.push_back({"prop_rp1_kg", "kg", "RP-1 left"});
  c.push_back({"rcs_gas_kg", "kg", "RCS nitrogen left"});
  c.push_back({"thrust_n", "N", "total main-engine thrust magnitude at ambient pressure"});
  c.push_back({"axial_g", "1", "specific force along the body x axis in units of g0"});
  for (int e = 0; e < n_engines; ++e)
    c.push_back({"throttle_e" + std::to_string(e + 1), "1", "engine " + std::to_string(e + 1) +
                                                               " throttle times run level (0 off .. 1 full)"});
  for (int e = 0; e < n_engines; ++e)
    c.push_back({"gimbal_pitch_e" + std::to_string(e + 1) + "_deg", "deg", "engine gimbal pitch angle"});
  for (int e = 0; e < n_engines; ++e)
    c.push_back({"gimbal_yaw_e" + std::to_string(e + 1) + "_deg", "deg", "engine gimbal yaw angle"});
  for (int f = 0; f < n_fins; ++f)
    c.push_back({"fin" + std::to_string(f + 1) + "_deg", "deg", "grid fin deflection"});
  c.push_back({"rcs_firing", "1", "number of RCS thrusters firing"});
  c.push_back({"att_err_deg", "deg", "angle between the commanded and the estimated thrust axis (attitude control error)"});
  c.push_back({"moment_cmd_knm", "kN m", "magnitude of the pitch/yaw moment commanded by attitude control"});
  c.push_back({"authority_knm", "kN m", "pitch/yaw moment available to attitude control (engines and/or grid fins)"});
  c.push_back({"cone_deg", "deg", "largest angle to the airflow the effectors can hold (engine first, 0 when unused)"});
  c.push_back({"lateral_accel_cmd_mps2", "m/s^2", "horizontal acceleration asked by the descent guidance"});
  c.push_back({"target_n_m", "m", "position of Bcm north of the target (pad frame G)"});
  c.push_back({"target_e_m", "m", "position of Bcm east of the target"});
  c.push_back({"target_up_m", "m", "height of Bcm above the target plane"});
  c.push_back({"nav_pos_err_m", "m", "navigation position error |p_est - p_true|"});
  c.push_back({"nav_vel_err_mps", "m/s", "navigation velocity error |v_est - v_true|"});
  c.push_back({"nav_att_err_deg", "deg", "navigation attitude error angle"});
  return c;
}

// -------------------------------------------------------------------------------------------------
// Engine internals
// -------------------------------------------------------------------------------------------------

struct MissionBatch::Impl {
  MissionConfig m;
  std::vector<LaneInputs> in;
  MissionOptions options;
  int n = 0;   ///< real lanes
  int np = 0;  ///< padded lanes
  EarthModel earth;
  FastEllipsoid ellipsoid;
  double omega = 0;

  std::unique_ptr<RigidBodyDynamics> dyn;
  BatchState x;
  std::unique_ptr<Rk4Batch> rk4;
  std::unique_ptr<EngineCluster> engines;
  std::unique_ptr<Rcs> rcs;
  std::unique_ptr<MassModel> mass;
  std::unique_ptr<GridFins> fins;
  int n_engines = 0, n_fins = 0;
  BodyLoadsView loads;
  std::vector<std::uint8_t> active;
  long evaluations = 0;

  // Pad geometry: nominal target (what guidance aims at) and the true deck of each lane.
  Vec3 p_target_E;  ///< nominal
  Mat3 R_EG;        ///< G axes at the nominal target
  std::vector<Vec3> p_deck_E;  ///< per lane: nominal + offset
  /// per lane: the grid-fin descent's aim, the target less descent.upwind_aim_s of the forecast
  /// surface wind (horizontal in G; the target itself without a forecast)
  std::vector<Vec3> p_descent_aim_E;
  // In-flight wind-forecast correction (estimate_wind): per hypothesis (forecast, +1 m/s north,
  // +1 m/s east) the body-axis air velocity, and the fins' loads there; the lanes estimated.
  std::array<std::array<std::vector<double>, 3>, 3> west_vair;
  std::vector<double> west_rho, west_mach, west_qbar;
  std::array<std::array<std::vector<double>, 3>, 3> west_body;  ///< the body's force per hypothesis
  std::vector<std::uint8_t> west_use;
  std::vector<BodyLoads> west_loads;
  Vec3 p_launch_E;
  Mat3 R_EL;        ///< NED at the launch site
  /// Unit normal of the ascent plane (the great circle through the launch site along the launch
  /// azimuth, fixed in ECEF), pointing left of the flight direction.
  Vec3 n_ascent_E;

  // Navigation per lane.
  std::vector<std::shared_ptr<const NormalSource>> noise;
  std::vector<std::unique_ptr<ImuModel>> imu;
  std::vector<std::unique_ptr<GnssReceiver>> gnss;
  /// Navigation filter of every lane (one batch over lanes, core/nav_filter.h) and its per-step
  /// inputs: IMU samples, which lanes propagate, the GNSS fixes each lane polled this step.
  std::unique_ptr<NavFilterBatch> nav;
  BodyCoefficients body_ix;  ///< CA, CN, Cm of the vehicle's aero table (set in the constructor)
  double gimbal_sin_max = 0.0;              ///< sin of the engines' gimbal limit
  std::vector<double> engine_roll_arm_m;    ///< [m] distance of each gimbal point from the body x axis
  std::vector<ImuSample> nav_samples;
  /// The IMUs' white-noise uniforms and normals of this step, 6 per lane (sense_and_navigate), and
  /// whether the lane's IMU gave them (ImuModel::next_white_uniforms).
  std::vector<double> imu_white_u, imu_white_z;
  std::vector<std::uint8_t> imu_white_given;
  std::vector<std::uint8_t> nav_active;
  std::vector<std::array<GnssFix, kGnssMaxPendingFixes>> nav_fixes;
  std::vector<int> nav_fix_count;
  std::vector<const GnssFix*> nav_fix_ptr;
  std::vector<GnssUpdateResult> nav_fix_result;

  // Per-lane GNC state.
  std::vector<MissionPhase> phase;
  std::vector<double> t_phase;      ///< [s] phase entry time
  std::vector<double> t_liftoff;
  std::vector<std::uint8_t> upper_attached;
  std::vector<std::uint8_t> throttled_down;
  std::vector<std::uint8_t> out_of_propellant;
  std::vector<double> last_predict_t;
  std::vector<Vec3> imu_prev_w_B;  // true angular rate at the last step's end (gyro interpolation)
  /// [m/s^2] specific force over the last step, body axes, one column of padded lanes per axis: its
  /// four RK4 stages with the method's weights (1, 2, 2, 1) / 6, the mean the accelerometer integrates.
  std::vector<double> imu_f_B_mps2;
  std::vector<Vec3> predicted_impact_E;
  std::vector<double> predicted_tof_s;
  std::vector<double> prediction_t;  ///< [s] time of the state predicted_impact_E / predicted_tof_s were flown from
  std::vector<std::uint8_t> meco_cut_now;  ///< the last range-cutoff prediction came down past the target
  /// A landing-point prediction a lane asked for in this GNC step, and what its result is for. The
  /// first prediction of a phase is flown at once (the phase needs a landing point to steer by);
  /// the periodic ones after it are collected over the GNC pass of all lanes and flown together at
  /// its end (flush_predictions), their results used from the next step on, as a flight computer's
  /// background task delivers them one GNC cycle after the state it was given.
  enum class PredictUse : std::uint8_t { store, store_point, range_cutoff, boostback };
  struct PredictRequest {
    int lane = 0;
    PredictUse use = PredictUse::store;
    /// The requesting phase: a result that arrives after the phase ended is dropped.
    MissionPhase phase = MissionPhase::prelaunch;
    PointState s0{Vec3::Zero(), Vec3::Zero(), 0.0};
    bool with_entry_burn = false;
    bool with_landing_burn = false;
    double stop_alt_m = 0.0;
    double lit_throttle = -1.0;
    double t_s = 0.0;  ///< the state's time
    // range_cutoff: a = along-track unit vector; boostback: a = east_h, b = north_h, c = up, x = thrust acceleration.
    Vec3 a = Vec3::Zero(), b = Vec3::Zero(), c = Vec3::Zero();
    double x = 0.0;
    // Result.
    bool ok = false;
    Vec3 impact_E = Vec3::Zero();
    double tof_s = kNaN;
  };
  std::vector<PredictRequest> predictions;
  /// Flies the requests predictions[from..] and applies their results (apply_prediction), then drops them.
  void flush_predictions(std::size_t from);
  /// Applies request k (for boostback, k and the two after it).
  void apply_prediction(std::size_t k);
  /// Drag scale estimated in flight: measured specific force over the predictor's drag model while
  /// the engines are off (corrects the predictions for C_A, density and head-wind errors).
  std::vector<double> drag_scale;
  std::vector<double> last_range_past_m;  ///< [m] predicted impact past the target at the last prediction
  std::vector<double> meco_planned_t;     ///< [s] interpolated range-cutoff time
  std::vector<double> meco_next_predict_t;  ///< [s] when the range cutoff predicts next
  /// Wind profile the GNC's predictor assumes for each lane (null: calm; DescentConfig::wind_forecast).
  std::vector<const WindProfile*> forecast_wind;
  std::vector<WindProfile> forecast_profiles;  ///< per lane: the flown profile plus the forecast error
  /// Non-gravitational, non-thrust acceleration sensed in the landing burn (G axes, filtered).
  std::vector<Vec3> a_ext_sensed_G;
  std::vector<int> cone_prev_deg;  ///< holdable cone of the lane's last GNC step [deg] (-1: none)
  std::array<double, 31> cone_cos{};  ///< cos of the holdable cone's whole degrees 0..30
  std::vector<Vec3> boostback_dir_E;      ///< horizontal thrust direction of the boostback (last solve)
  std::vector<double> boostback_cut_t;    ///< [s] planned boostback cutoff (last solve)
  std::vector<std::size_t> next_failure;
  std::vector<std::vector<EngineFailure>> failures;
  std::vector<std::vector<int>> entry_engines;  ///< per lane: the entry burn's engines (failed ones replaced)
  // Control arrays (size np).
  std::vector<double> dir_x, dir_y, dir_z, roll_err, w_x, w_y, w_z, i_xx, i_yy, i_zz, stiffness, max_yz, max_x;
  std::vector<double> int_y, int_z, mom_x, mom_y, mom_z, err_angle, wn, wn_floor;
  std::vector<double> eng_mx, eng_my, eng_mz, fin_mx, fin_my, fin_mz, p_amb;
  std::vector<double> fin_auth_yz, fin_auth_x, ff_x, ff_y, ff_z, eng_auth_yz, cone_rad, lateral_cmd;
  /// The feedforward's inputs per lane, set by gnc_lane: the airflow the GNC believes (body axes),
  /// its Mach number and dynamic pressure; lanes with ff_on = 0 get none (body_aero_lanes()).
  std::vector<double> ff_vb_x, ff_vb_y, ff_vb_z, ff_mach, ff_qbar, ff_mom_x, ff_mom_y, ff_mom_z;
  std::vector<std::uint8_t> ff_on, ff_set;  ///< ff_set: gnc_lane set the inputs this GNC step
  /// The stiffness schedule's refresh (body_aero_lanes()): lanes due, their total angle of
  /// attack, Mach number, CG x, and dynamic pressure now.
  std::vector<std::uint8_t> stiff_due;
  std::vector<double> stiff_alpha, stiff_mach, stiff_cg_x, stiff_qbar, stiff_one;
  BodyAeroScratch ff_scratch;
  std::vector<double> fin_auth_new_yz, fin_auth_new_x;  ///< control_authority()'s output for the refreshed lanes
  std::vector<double> stiffness_per_pa;  ///< [N m / rad / Pa] held aerodynamic stiffness schedule (NaN: none yet)
  std::vector<std::uint8_t> fin_auth_due;    ///< lanes whose fin authority is refreshed this GNC step
  std::vector<std::uint8_t> fin_auth_valid;  ///< lane has a fin authority since its fins became active
  std::vector<std::uint8_t> use_engines_for_control;
  std::vector<std::uint8_t> fins_take_feedforward;
  std::vector<std::uint8_t> fins_active;  ///< lane steers with its grid fins this GNC step  ///< powered with fins out: fins cancel the body aero moment
  std::vector<MissionRecord> rec;
  std::vector<std::unique_ptr<TrajectoryRecorder>> traj;

  std::vector<Vec3> rcs_moments_scratch;
  std::vector<int> all_engines;        ///< 0 .. n_engines - 1
  std::vector<double> lowest_tip_m;    ///< per lane: lowest leg tip above the nominal deck plane, this step
  std::vector<double> truth_alt_m;     ///< per lane: geodetic altitude of the true CG, this step (check_end)
  /// Per lane, this GNC step: the geodesy of the navigation estimate's position (sin/cos of latitude
  /// and longitude, altitude) and US76 there, for gnc_lane (geodesy_and_air_lanes()).
  std::vector<double> est_sl, est_cl, est_so, est_co, est_alt, est_temp_k, est_pres_pa, est_rho, est_a_sound;
  // Engine-first drag area C_A(Mach, 180 deg) S of the body from the aero table, on a Mach grid
  // (impact predictor).
  double drag_mach_step = 0.1;
  std::vector<double> drag_area_by_mach;
  /// Lateral force area [m^2] of the vehicle flying engine first, tilted by `deg` whole degrees
  /// to the airflow, with its CG at body x `cg_x_m`: the force perpendicular to the airflow, positive
  /// toward the side the engine end leans to, over qbar. Body: S (C_A sin th + C_N cos th) of the
  /// table at 180 deg - th (C_A < 0 there: the axial force points from the engines to the nose).
  /// With grid fins, plus the force the fins must exert at their centre of pressure to trim the
  /// body's moment about the CG, M_y = q S (l C_m + (x_ref - x_cg) C_N): -cos th M_y / (q (x_fin -
  /// x_cg)). The body terms nearly cancel at a few degrees and the fins' trim force opposes the
  /// body's, so the curve changes sign near 8 deg for the default vehicle: the descent steering
  /// inverts the whole curve instead of using a slope.
  double drag_area_m2(double mach) const {
    const double u = std::max(mach, 0.0) / drag_mach_step;
    const std::size_t k = std::min(static_cast<std::size_t>(u), drag_area_by_mach.size() - 2);
    const double f = std::min(u - static_cast<double>(k), 1.0);
    return drag_area_by_mach[k] + f * (drag_area_by_mach[k + 1] - drag_area_by_mach[k]);
  }
  static constexpr int kLiftTiltDeg = 30;
  struct LiftCoefficients {
    double ca = 0, cn = 0, cm = 0;
  };
  std::vector<std::array<LiftCoefficients, kLiftTiltDeg + 1>> lift_by_mach;
  double lift_area_m2(double mach, int deg, double cg_x_m, bool with_fins) const {
    const double u = std::max(mach, 0.0) / drag_mach_step;
    const std::size_t k = std::min(static_cast<std::size_t>(u), lift_by_mach.size() - 2);
    const double f = std::min(u - static_cast<double>(k), 1.0);
    const std::size_t d = static_cast<std::size_t>(std::clamp(deg, 0, kLiftTiltDeg));
    const LiftCoefficients& lo = lift_by_mach[k][d];
    const LiftCoefficients& hi = lift_by_mach[k + 1][d];
    const double ca = lo.ca + f * (hi.ca - lo.ca), cn = lo.cn + f * (hi.cn - lo.cn), cm = lo.cm + f * (hi.cm - lo.cm);
    const double th = static_cast<double>(d) * std::numbers::pi / 180.0;
    double area = lift_ref_area_m2 * (ca * std::sin(th) + cn * std::cos(th));
    const double arm_fin = fin_x_cp_m - cg_x_m;
    if (with_fins && arm_fin > 1.0) {
      const double m_y = lift_ref_area_m2 * (lift_ref_length_m * cm + (lift_mrp_x_m - cg_x_m) * cn);
      area -= std::cos(th) * m_y / arm_fin;
    }
    return area;
  }
  double lift_ref_area_m2 = 0, lift_ref_length_m = 0, lift_mrp_x_m = 0, fin_x_cp_m = 0;
  /// The holdable cone's model: the body table's CA, CN, Cm at 180 deg - d (whole degrees d in
  /// [0, kLiftTiltDeg]) on the table's own Mach breakpoints, so that linear interpolation in Mach
  /// is the table's multilinear interpolation (to rounding): body_aero_moment_B_nm at those angles
  /// without a table lookup per bisection step.
  std::vector<double> cone_mach;
  std::vector<std::array<LiftCoefficients, kLiftTiltDeg + 1>> cone_coef;
  Vec3 lift_mrp_B_m = Vec3::Zero();
  bool cone_model = false;  ///< the table has CA, CN, Cm and a moment reference point
  /// The cone table's Mach interval of `mach` (clamped to the table's range) and the weight of its
  /// upper end.
  struct ConeMach {
    std::size_t lo = 0, hi = 0;
    double w = 0;
  };
  ConeMach cone_mach_at(double mach) const {
    const std::size_t n_mach = cone_mach.size();
    if (n_mach < 2) return {};
    const double mc = std::clamp(mach, cone_mach.front(), cone_mach.back());
    const auto above = static_cast<std::size_t>(std::upper_bound(cone_mach.begin(), cone_mach.end(), mc) - cone_mach.begin());
    const std::size_t lo = std::min(above, n_mach - 1) - 1;
    return {lo, lo + 1, (mc - cone_mach[lo]) / (cone_mach[lo + 1] - cone_mach[lo])};
  }
  /// [N m] Magnitude of body_aero_moment_B_nm at 180 deg - deg total angle of attack with the
  /// crossflow along +z_B, dynamic pressure qbar_pa and CG cg_B_m, from the cone table.
  double cone_moment_nm(const ConeMach& at, int deg, double qbar_pa, const Vec3& cg_B_m) const {
    if (!cone_model || !(qbar_pa > 0.0)) return 0.0;
    const LiftCoefficients& lo = cone_coef[at.lo][static_cast<std::size_t>(deg)];
    const LiftCoefficients& hi = cone_coef[at.hi][static_cast<std::size_t>(deg)];
    const double ca = lo.ca + at.w * (hi.ca - lo.ca), cn = lo.cn + at.w * (hi.cn - lo.cn), cm = lo.cm + at.w * (hi.cm - lo.cm);
    const double qs = qbar_pa * lift_ref_area_m2;
    return (Vec3(0.0, qs * lift_ref_length_m * cm, 0.0) + (lift_mrp_B_m - cg_B_m).cross(Vec3(-qs * ca, 0.0, -qs * cn))).norm();
  }
  // Dry-mass dispersion: a point mass at this body x (the structure's CG).
  double dry_cg_x_m = 15.0;
  // The ignition predictor as the trigger uses it: the descent only asks whether the nominal
  // ignition point is at most ignition_lead_s away, so the coast search stops one coast step past
  // the lead instead of at horizon_s (30 s: up to 60 steps per lane per GNC step). Every decision
  // is the same bit for bit: a crossing at t <= lead lies in the first ceil(lead / step) steps,
  // and one found later or not at all both mean "not yet" (tests/core/landing_guidance_test.cpp).
  gnc::IgnitionPredictorConfig ignition_trigger;
  /// The trigger's predictions for this GNC step, flown for all aerodynamic-descent lanes below the
  /// handover height in one vectorised call before the lanes' GNC (ignition_predictions_lanes), with
  /// the inputs they were flown from: ign_in rows p (3), v (3), mass, thrust, mass flow; ign_slot
  /// each lane's index in them (-1: none this step).
  std::array<std::vector<double>, 9> ign_in;
  std::vector<int> ign_slot;
  std::vector<double> ign_throttle, ign_time, ign_height, ign_speed, ign_burn, ign_divert;
  std::vector<std::uint32_t> ign_flags;

  Impl(const MissionConfig& mission, std::vector<LaneInputs> lanes, MissionOptions opts);
  void set_mass_properties();
  void compute_loads(double h);
  void sense_and_navigate(double t, double h, int substeps);
  void gnc(double t, double h_gnc);
  void gnc_lane(int i, double t, double h_gnc);
  /// Lane i's position relative to the touchdown point in the flat pad frame G, with the height
  /// above the deck from the navigation estimate's altitude (est_alt) and the aim point's height
  /// (the CG where the leg tips touch the deck upright, plus the aim height), and its velocity in G.
  void pad_state_G(int i, Vec3& p_PBcm_G_m, Vec3& v_EBcm_G_mps) const;
  /// [m] Height above the pad P of the point Q guidance aims lane i's centre of mass at: where the
  /// CG is when the leg tips touch the deck upright (h_td = cg_x - tip_x), plus the aim height.
  double aim_height_m(int i) const {
    return dyn->cg_B_m(0)[i] - m.vehicle().landing_legs->tip_x_m + m.landing_burn.aim_height_m;
  }
  /// The landing-burn trigger's predictions (ign_*) for this GNC step, after geodesy_and_air_lanes.
  void ignition_predictions_lanes();
  /// The trigger's prediction for lane i from these inputs: this step's batched one when it was
  /// flown from the same inputs (the same bits: predict_ignition gives a lane the same result in
  /// any batch), else flown now.
  gnc::IgnitionPrediction ignition_prediction(int i, const Vec3& p_PBcm_G_m, const Vec3& v_EBcm_G_mps, double mass_kg,
                                              double thrust_max_n, double mass_flow_max_kgps) const;
  /// est_* for lanes [0, n): the navigation estimates' geodesy and US76 in one vectorised pass (the
  /// same inline functions gnc_lane called lane by lane until session 17, the same values).
  void geodesy_and_air_lanes();
  /// After the lanes' GNC: the feedforward moments (ff_*) and the stiffness refreshes due
  /// (stiff_*) of all lanes, each in batched table lookups.
  void body_aero_lanes();
  /// truth_alt_m for lanes [0, n) from the true state (vectorised).
  void truth_altitude_lanes();
  /// RCS phase plane toward body direction d_B (roll axis only: rate damping), for a GNC step h_gnc.
  void rcs_phase_plane(int i, const Vec3& d_B, bool roll_only, const Vec3& w_B, double h_gnc);
  void rcs_pitch_yaw_assist(int i, double excess_y_nm, double excess_z_nm);
  void estimate_wind(double h_est);
  void check_end(int i, double t);
  void finish(int i, double t, Outcome outcome, const std::string& reason);
  void event(int i, MissionEvent e, double t, const std::string& note = "");
  void record_row(int i, double t);
  /// The entry burn's engines for lane i after its failures: the configured set, where a failed
  /// engine of an opposite pair (outer engines symmetric about the axis) takes its partner out too
  /// and the working opposite pair nearest in azimuth outside the set comes in, so that the burn
  /// keeps its thrust and stays balanced; a failed engine without a partner (the centre) is
  /// dropped.
  std::vector<int> entry_engines_after_failures(int i) const;
  /// Point-mass prediction to the altitude `stop_alt_m` (ellipsoid): position and time.
  /// With `with_landing_burn`, the landing burn is flown too (lit when stopping at the throttle
  /// planned by the ignition predictor needs all of it; thrust against the velocity, a gravity-turn
  /// descent) and the prediction ends where it stops or reaches `stop_alt_m`.
  bool predict_impact(int i, const PointState& s0, bool with_entry_burn, Vec3& impact_E, double& tof_s,
                      double stop_alt_m, bool with_landing_burn = false, double lit_throttle = -1.0) const;
  /// predict_impact for requests req[0..n) (lane, state, options), flown together; results in
  /// their ok / impact_E / tof_s. Each result is the one predict_impact gives for that request alone.
  void predict_impacts(PredictRequest* req, std::size_t n) const;
};

MissionBatch::Impl::Impl(const MissionConfig& mission, std::vector<LaneInputs> lanes, MissionOptions opts)
    : m(mission), in(std::move(lanes)), options(std::move(opts)) {
  n = static_cast<int>(in.size());
  TOUCHDOWN_CHECK(n >= 1, n);
  np = padded_lane_count(n);
  ignition_trigger = m.landing_burn.predictor;
  ignition_trigger.horizon_s =
      std::min(ignition_trigger.horizon_s, m.landing_burn.ignition_lead_s + ignition_trigger.coast_step_s);
  const VehicleConfig& v = m.vehicle();
  if (!v.has_engines || !v.has_mass_model || !v.has_rcs || !v.aero_table)
    throw InputError(m.source_file + ": vehicle '" + v.name +
                     "' cannot fly a mission: it needs [engines], [rcs], a mass model and an [aero] database");
  body_ix = body_coefficients(*v.aero_table);
  gimbal_sin_max = std::sin(v.engines.engine.gimbal_max_rad);
  for (const Vec3& g : v.engines.p_BoGimbal_B_m) engine_roll_arm_m.push_back(std::hypot(g.y(), g.z()));
  earth = m.environment.earth;
  ellipsoid = fast_ellipsoid(earth);
  omega = earth.omega_radps();

  ScenarioConfig sc = m.environment;
  RigidBodyModel model = rigid_body_model(sc);
  dyn = std::make_unique<RigidBodyDynamics>(model, np);
  x = BatchState(np, kNumRigidStates);
  rk4 = std::make_unique<Rk4Batch>(np, kNumRigidStates);
  engines = std::make_unique<EngineCluster>(v.engines, np);
  n_engines = engines->n_engines();
  for (int e = 0; e < n_engines; ++e) all_engines.push_back(e);
  rcs = std::make_unique<Rcs>(v.rcs, np);
  mass = std::make_unique<MassModel>(v.mass_model, np, v.rcs.propellant_kg);
  if (v.grid_fins) {
    fins = std::make_unique<GridFins>(*v.grid_fins, np);
    n_fins = v.grid_fins->count;
  }
  if (!v.landing_legs)
    throw InputError(m.source_file + ": vehicle '" + v.name + "' has no [landing_legs] (touchdown is detected at the leg tips)");
  for (int a = 0; a < 3; ++a) {
    loads.force_B_n[a] = dyn->external_force_B_n(a);
    loads.moment_B_nm[a] = dyn->external_moment_B_nm(a);
    loads.pressure_area_B_m2[a] = dyn->pressure_area_B_m2(a);
    loads.pressure_moment_B_m3[a] = dyn->pressure_moment_B_m3(a);
  }
  loads.mass_flow_out_kgps = dyn->mass_flow_out_kgps();
  loads.n = np;
  active.assign(static_cast<std::size_t>(np), 0);

  // Sites.
  p_target_E = ecef_from_geodetic(earth, {m.target.lat_rad, m.target.lon_rad, m.target.alt_m});
  R_EG = R_EN(earth, m.target.lat_rad, m.target.lon_rad);
  p_launch_E = ecef_from_geodetic(earth, {m.launch.lat_rad, m.launch.lon_rad, m.launch.alt_m});
  R_EL = R_EN(earth, m.launch.lat_rad, m.launch.lon_rad);
  {
    const Vec3 az_L_E = R_EL.col(0) * std::cos(m.ascent.azimuth_rad) + R_EL.col(1) * std::sin(m.ascent.azimuth_rad);
    n_ascent_E = p_launch_E.cross(az_L_E).normalized();
  }
  {
    const MassPropertiesAt dry = mass->at(0.0, 0.0, 0.0);
    dry_cg_x_m = dry.p_BoBcm_B_m.x();
    const aerodb::AeroTable& table = *v.aero_table;
    const int i_ca = table.coefficient_index("CA");
    std::array<double, aerodb::AeroTable::kMaxCoefficients> c{};
    for (int k = 0; k <= 100; ++k) {
      table.lookup_one(k * drag_mach_step, std::numbers::pi, 0.0, std::span<double>(c.data(), table.n_coefficients()),
                       aerodb::OutOfRange::kClamp);
      const double ca = i_ca >= 0 ? c[static_cast<std::size_t>(i_ca)] : 0.0;
      // Deployed grid fins at zero deflection add their axial force (count x area x |C_A(Mach, 0)|):
      // 5-15 % of the body's drag, and the descent's prediction is sensitive to a few per cent.
      double fin_area = 0.0;
      if (v.grid_fins && v.grid_fins->table) {
        const aerodb::AeroTable& ft = *v.grid_fins->table;
        const int f_ca = ft.coefficient_index("CA");
        std::array<double, aerodb::AeroTable::kMaxCoefficients> cf{};
        ft.lookup_one(k * drag_mach_step, 0.0, 0.0, std::span<double>(cf.data(), ft.n_coefficients()), aerodb::OutOfRange::kClamp);
        if (f_ca >= 0) fin_area = v.grid_fins->count * v.grid_fins->area_m2 * std::fabs(cf[static_cast<std::size_t>(f_ca)]);
      }
      drag_area_by_mach.push_back(std::fabs(ca) * table.metadata().ref_area_m2 + fin_area);
      std::array<LiftCoefficients, kLiftTiltDeg + 1> row{};
      const int i_cn = table.coefficient_index("CN"), i_cm = table.coefficient_index("Cm");
      for (int d = 0; d <= kLiftTiltDeg && i_ca >= 0 && i_cn >= 0; ++d) {
        table.lookup_one(k * drag_mach_step, std::numbers::pi - d * std::numbers::pi / 180.0, 0.0,
                         std::span<double>(c.data(), table.n_coefficients()), aerodb::OutOfRange::kClamp);
        row[static_cast<std::size_t>(d)] = {c[static_cast<std::size_t>(i_ca)], c[static_cast<std::size_t>(i_cn)],
                                            i_cm >= 0 ? c[static_cast<std::size_t>(i_cm)] : 0.0};
      }
      lift_by_mach.push_back(row);
    }
    {
      const int i_cn = table.coefficient_index("CN"), i_cm = table.coefficient_index("Cm");
      cone_mach = table.axes().front().values;
      for (const double mach : cone_mach) {
        std::array<LiftCoefficients, kLiftTiltDeg + 1> row{};
        for (int d = 0; d <= kLiftTiltDeg && i_ca >= 0 && i_cn >= 0 && i_cm >= 0; ++d) {
          table.lookup_one(mach, std::numbers::pi - d * std::numbers::pi / 180.0, 0.0,
                           std::span<double>(c.data(), table.n_coefficients()), aerodb::OutOfRange::kClamp);
          row[static_cast<std::size_t>(d)] = {c[static_cast<std::size_t>(i_ca)], c[static_cast<std::size_t>(i_cn)],
                                              c[static_cast<std::size_t>(i_cm)]};
        }
        cone_coef.push_back(row);
      }
      if (table.metadata().mrp_B_m) {
        const auto& mrp = *table.metadata().mrp_B_m;
        lift_mrp_B_m = Vec3(mrp[0], mrp[1], mrp[2]);
      }
      cone_model = i_ca >= 0 && i_cn >= 0 && i_cm >= 0 && table.metadata().mrp_B_m.has_value();
    }
    lift_ref_area_m2 = table.metadata().ref_area_m2;
    lift_ref_length_m = table.metadata().ref_length_m;
    lift_mrp_x_m = table.metadata().mrp_B_m ? (*table.metadata().mrp_B_m)[0] : 0.0;
    fin_x_cp_m = v.grid_fins ? v.grid_fins->x_cp_m : 0.0;
  }

  const auto lane_in = [&](int i) -> const LaneInputs& { return in[static_cast<std::size_t>(std::min(i, n - 1))]; };
  const std::size_t unp = static_cast<std::size_t>(np);
  phase.assign(unp, MissionPhase::prelaunch);
  t_phase.assign(unp, 0.0);
  t_liftoff.assign(unp, kNaN);
  upper_attached.assign(unp, m.upper_stage.present ? 1 : 0);
  throttled_down.assign(unp, 0);
  out_of_propellant.assign(unp, 0);
  last_predict_t.assign(unp, -1e9);
  imu_prev_w_B.assign(unp, Vec3::Constant(kNaN));
  imu_f_B_mps2.assign(3 * unp, 0.0);
  predicted_impact_E.assign(unp, Vec3::Zero());
  predicted_tof_s.assign(unp, kNaN);
  prediction_t.assign(unp, kNaN);
  meco_cut_now.assign(unp, 0);
  drag_scale.assign(unp, 1.0);
  last_range_past_m.assign(unp, kNaN);
  meco_planned_t.assign(unp, std::numeric_limits<double>::infinity());
  meco_next_predict_t.assign(unp, -std::numeric_limits<double>::infinity());
  boostback_dir_E.assign(unp, Vec3::Zero());
  a_ext_sensed_G.assign(unp, Vec3(kNaN, kNaN, kNaN));
  cone_prev_deg.assign(unp, -1);
  for (std::size_t d = 0; d < cone_cos.size(); ++d) cone_cos[d] = std::cos(static_cast<double>(d) * std::numbers::pi / 180.0);
  forecast_wind.assign(unp, nullptr);
  forecast_profiles.assign(unp, WindProfile::calm());
  for (auto& hyp : west_vair)
    for (auto& a : hyp) a.assign(unp, 0.0);
  west_rho.assign(unp, 0.0);
  west_mach.assign(unp, 0.0);
  west_qbar.assign(unp, 0.0);
  for (auto& hyp : west_body)
    for (auto& axis : hyp) axis.assign(unp, 0.0);
  west_use.assign(unp, 0);
  for (int k = 0; k < 3; ++k) west_loads.emplace_back(np);
  boostback_cut_t.assign(unp, std::numeric_limits<double>::infinity());
  next_failure.assign(unp, 0);
  failures.resize(unp);
  entry_engines.assign(unp, m.entry_burn.engines);
  for (auto* a : {&dir_x, &dir_y, &dir_z, &roll_err, &w_x, &w_y, &w_z, &i_xx, &i_yy, &i_zz, &stiffness, &max_yz, &max_x,
                  &int_y, &int_z, &mom_x, &mom_y, &mom_z, &err_angle, &wn, &wn_floor, &eng_mx, &eng_my, &eng_mz, &fin_mx, &fin_my,
                  &fin_mz, &p_amb, &fin_auth_yz, &fin_auth_x, &ff_x, &ff_y, &ff_z, &eng_auth_yz, &cone_rad, &lateral_cmd,
                  &fin_auth_new_yz, &fin_auth_new_x, &ff_vb_x, &ff_vb_y, &ff_vb_z, &ff_mach, &ff_qbar, &ff_mom_x,
                  &ff_mom_y, &ff_mom_z, &truth_alt_m, &est_sl, &est_cl, &est_so, &est_co, &est_alt,
                  &est_temp_k, &est_pres_pa, &est_rho, &est_a_sound})
    a->assign(unp, 0.0);
  fin_auth_due.assign(unp, 0);
  ff_on.assign(unp, 0);
  ff_set.assign(unp, 0);
  stiff_due.assign(unp, 0);
  for (auto* a : {&stiff_alpha, &stiff_mach, &stiff_cg_x, &stiff_qbar}) a->assign(unp, 0.0);
  stiff_one.assign(unp, 1.0);
  stiffness_per_pa.assign(unp, kNaN);
  fin_auth_valid.assign(unp, 0);
  use_engines_for_control.assign(unp, 1);
  fins_take_feedforward.assign(unp, 0);
  fins_active.assign(unp, 0);
  for (auto& a : ign_in) a.reserve(unp);
  ign_slot.assign(unp, -1);
  rec.resize(unp);
  lowest_tip_m.assign(unp, 0.0);
  traj.resize(unp);
  p_deck_E.resize(unp);
  p_descent_aim_E.assign(unp, p_target_E);
  noise.resize(unp);
  imu.resize(unp);
  gnss.resize(unp);
  nav_samples.assign(unp, ImuSample{});
  imu_white_u.assign(6 * unp, 0.5);
  imu_white_z.assign(6 * unp, 0.0);
  imu_white_given.assign(unp, 0);
  nav_active.assign(unp, 0);
  nav_fixes.resize(unp);
  nav_fix_count.assign(unp, 0);
  nav_fix_ptr.assign(unp, nullptr);
  nav_fix_result.assign(unp, GnssUpdateResult::ignored);

  // Initial state: on the pad, upright (body x up), body z toward the launch azimuth's opposite
  // side so that the pitch kick is a rotation about body y; at rest relative to the Earth.
  ScenarioConfig init = m.environment;
  init.initial.lat_rad = m.launch.lat_rad;
  init.initial.lon_rad = m.launch.lon_rad;
  init.initial.v_EBcm_N_mps = Vec3::Zero();
  init.initial.euler = EulerAngles{m.ascent.azimuth_rad, std::numbers::pi / 2.0, 0.0};
  init.initial.w_B_radps = Vec3::Zero();
  init.initial.rates_relative_to_earth = true;
  const MassPropertiesAt full = full_load_mass_properties(v.mass_model, v.rcs.propellant_kg);
  // Standing on the pad on its (stowed) leg tips.
  init.initial.alt_m = m.launch.alt_m + full.p_BoBcm_B_m.x() - v.landing_legs->tip_x_m;

  const double gyro_sigma = m.navigation.imu.gyro_bias_sigma_radps();
  const double accel_sigma = m.navigation.imu.accel_bias_sigma_mps2();
  for (int i = 0; i < np; ++i) {
    const LaneInputs& li = lane_in(i);
    const std::size_t ui = static_cast<std::size_t>(i);
    // Per-lane dispersions.
    for (int e = 0; e < n_engines && e < LaneInputs::kMaxEngines; ++e) {
      engines->flow_scale(e)[i] = li.engine_flow_scale[static_cast<std::size_t>(e)];
      engines->exhaust_velocity_scale(e)[i] = li.engine_isp_scale[static_cast<std::size_t>(e)];
      engines->misalignment_pitch_rad(e)[i] = li.engine_misalignment_pitch_rad[static_cast<std::size_t>(e)];
      engines->misalignment_yaw_rad(e)[i] = li.engine_misalignment_yaw_rad[static_cast<std::size_t>(e)];
      engines->gimbal_bias_pitch_rad(e)[i] = li.engine_gimbal_bias_pitch_rad[static_cast<std::size_t>(e)];
      engines->gimbal_bias_yaw_rad(e)[i] = li.engine_gimbal_bias_yaw_rad[static_cast<std::size_t>(e)];
    }
    engines->throttle_time_constant_scale()[i] = li.throttle_lag_scale;
    engines->gimbal_time_constant_scale()[i] = li.gimbal_lag_scale;
    mass->lox_kg()[i] *= li.propellant_load_scale;
    mass->rp1_kg()[i] *= li.propellant_load_scale;
    dyn->ca_scale()[i] = li.ca_scale;
    dyn->cn_scale()[i] = li.cn_scale;
    dyn->density_scale()[i] = li.density_scale;
    dyn->cm_scale()[i] = li.cm_scale;
    if (fins) {
      fins->coefficient_scale()[i] = li.grid_fin_scale;
      fins->time_constant_scale()[i] = li.grid_fin_lag_scale;
    }
    if (li.has_wind) dyn->set_lane_wind(i, li.wind);
    if (m.descent.wind_forecast) {
      forecast_profiles[ui] = li.has_wind ? li.wind : m.environment.wind;
      for (Vec3& w : forecast_profiles[ui].v_wind_N_mps) w += li.wind_forecast_error_N_mps;
      forecast_wind[ui] = &forecast_profiles[ui];
      // The aim may sit upwind of the target by descent.upwind_aim_s of the forecast surface wind
      // (10 m above the target): the landing burn then ends with the wind behind its divert. Near
      // the deck a booster downwind of its target must lean into the wind, at 20-50 deg to an
      // airflow that the slowing descent turns downwind, and the body's lift there pushes it back;
      // above 10 m/s of surface wind half of those runs failed, against an eighth of the runs that
      // came in from upwind (seed 606, docs/gnc/mission_phases.md, session 11).
      Vec3 w_G = forecast_profiles[ui].at(m.target.alt_m + 10.0);
      w_G.z() = 0.0;
      p_descent_aim_E[ui] = p_target_E - m.descent.upwind_aim_s * (R_EG * w_G);
    }
    p_deck_E[ui] = p_target_E + R_EG * Vec3(li.target_offset_north_m, li.target_offset_east_m, 0.0);
    failures[ui] = m.failures;
    failures[ui].insert(failures[ui].end(), li.failures.begin(), li.failures.end());
    std::sort(failures[ui].begin(), failures[ui].end(),
              [](const EngineFailure& a, const EngineFailure& b) { return a.t_s < b.t_s; });
    for (const EngineFailure& f : failures[ui])
      if (f.engine < 0 || f.engine >= n_engines)
        throw InputError(m.source_file + ": failure of engine " + std::to_string(f.engine + 1) +
                         ": the vehicle has engines 1.." + std::to_string(n_engines));

    initial_state(init, x.view(), i);

    // Navigation: sensors and filter keyed by the run index.
    noise[ui] = li.noise ? li.noise : default_noise();
    const std::uint64_t key = li.run_index;
    const ImuErrors errors = sample_imu_errors(m.navigation.imu, *noise[ui], key, 100);
    imu[ui] = std::make_unique<ImuModel>(m.navigation.imu, errors, *noise[ui], key, 100, m.run.step_s);
    GnssConfig gc = m.navigation.gnss;
    gc.dropouts.insert(gc.dropouts.end(), li.gnss_dropouts.begin(), li.gnss_dropouts.end());
    gnss[ui] = std::make_unique<GnssReceiver>(gc, earth, *noise[ui], key, 200);
    NavFilterConfig fc;
    fc.mode = m.navigation.mode;
    fc.imu = m.navigation.imu;
    fc.gravity = model.gravity;
    fc.earth = earth;
    fc.gnss_gate_chi2 = m.navigation.gnss_gate_chi2;
    fc.gnss_gate_reset_fixes = m.navigation.gnss_gate_reset_fixes;
    NavInitialEstimate ie = m.navigation.initial_sigmas;
    ie.t_s = 0.0;
    ie.p_EBcm_E_m = Vec3(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    ie.v_EBcm_E_mps = Vec3(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i));
    ie.q_EB = Quat(x.at(kQw, i), x.at(kQx, i), x.at(kQy, i), x.at(kQz, i));
    ie.sigma_gyro_bias_radps = Vec3::Constant(gyro_sigma);
    ie.sigma_accel_bias_mps2 = Vec3::Constant(accel_sigma);
    if (!nav) nav = std::make_unique<NavFilterBatch>(fc, np);  // fc is the same for every lane
    nav->reset(i, ie);

    if (i < n && !options.record_trajectory.empty() && options.record_trajectory[ui]) {
      traj[ui] = std::make_unique<TrajectoryRecorder>(mission_columns(n_engines, n_fins));
    }
  }
  set_mass_properties();
  // initial_state placed the mass model's CG; the composite CG (upper stage, dispersions) differs:
  // move each lane along the local vertical so that the leg tips stand on the pad.
  for (int i = 0; i < np; ++i) {
    const double dz = dyn->cg_B_m(0)[i] - full.p_BoBcm_B_m.x();
    const Vec3 p(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    const Vec3 up = -R_EL.col(2);
    const Vec3 q = p + dz * up;
    for (int a = 0; a < 3; ++a) x.at(kPx + a, i) = q[a];
  }
  for (int i = 0; i < np; ++i) {
    NavInitialEstimate ie = m.navigation.initial_sigmas;
    ie.p_EBcm_E_m = Vec3(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    ie.v_EBcm_E_mps = Vec3(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i));
    ie.q_EB = Quat(x.at(kQw, i), x.at(kQx, i), x.at(kQy, i), x.at(kQz, i));
    ie.sigma_gyro_bias_radps = Vec3::Constant(gyro_sigma);
    ie.sigma_accel_bias_mps2 = Vec3::Constant(accel_sigma);
    nav->reset(i, ie);
  }
}

void MissionBatch::Impl::set_mass_properties() {
  mass->evaluate(rcs->propellant_kg(), engines->total_mass_flow_kgps(), rcs->mass_flow_kgps());
  const UpperStageConfig& us = m.upper_stage;
  for (int i = 0; i < np; ++i) {
    const LaneInputs& li = in[static_cast<std::size_t>(std::min(i, n - 1))];
    // Parts: mass model (m1, c1, I1), dry-mass delta (point), upper stage (m3, c3, I3).
    const double m1 = mass->mass_kg()[i];
    const Vec3 c1(mass->cg_B_m(0)[i], mass->cg_B_m(1)[i], mass->cg_B_m(2)[i]);
    Mat3 I1;
    I1 << mass->inertia_kgm2(kIxx)[i], mass->inertia_kgm2(kIxy)[i], mass->inertia_kgm2(kIxz)[i],
        mass->inertia_kgm2(kIxy)[i], mass->inertia_kgm2(kIyy)[i], mass->inertia_kgm2(kIyz)[i],
        mass->inertia_kgm2(kIxz)[i], mass->inertia_kgm2(kIyz)[i], mass->inertia_kgm2(kIzz)[i];
    const double m2 = li.dry_mass_delta_kg;
    const Vec3 c2(dry_cg_x_m, 0.0, 0.0);
    const double m3 = upper_attached[static_cast<std::size_t>(i)] ? us.mass_kg : 0.0;
    const Vec3 c3(us.cg_x_m, 0.0, 0.0);
    Mat3 I3 = Mat3::Zero();
    I3.diagonal() << us.inertia_axial_kgm2, us.inertia_transverse_kgm2, us.inertia_transverse_kgm2;
    I3 *= m3 > 0 ? 1.0 : 0.0;
    const double M = m1 + m2 + m3;
    Vec3 cg = (m1 * c1 + m2 * c2 + m3 * c3) / M;
    auto shift = [&](double mk, const Vec3& ck) {
      const Vec3 d = ck - cg;
      return Mat3(mk * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
    };
    Mat3 I = I1 + shift(m1, c1) + shift(m2, c2) + I3 + shift(m3, c3);
    I *= li.inertia_scale;
    cg.y() += li.cg_offset_y_m;
    cg.z() += li.cg_offset_z_m;
    const double di[6] = {mass->dinertia_dmass_m2(kIxx)[i], mass->dinertia_dmass_m2(kIyy)[i],
                          mass->dinertia_dmass_m2(kIzz)[i], mass->dinertia_dmass_m2(kIxy)[i],
                          mass->dinertia_dmass_m2(kIxz)[i], mass->dinertia_dmass_m2(kIyz)[i]};
    const double iv[6] = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
    for (int c = 0; c < 6; ++c) {
      dyn->inertia_ref_kgm2(c)[i] = iv[c];
      dyn->dinertia_dmass_m2(c)[i] = di[c] * li.inertia_scale;
    }
    dyn->mass_ref_kg()[i] = M;
    for (int a = 0; a < 3; ++a) dyn->cg_B_m(a)[i] = cg[a];
    if (active[static_cast<std::size_t>(i)] || phase[static_cast<std::size_t>(i)] == MissionPhase::prelaunch)
      x.at(kMass, i) = M;
  }
}

void MissionBatch::Impl::compute_loads(double h) {
  for (int a = 0; a < 3; ++a) {
    std::fill(loads.force_B_n[a], loads.force_B_n[a] + np, 0.0);
    std::fill(loads.moment_B_nm[a], loads.moment_B_nm[a] + np, 0.0);
    std::fill(loads.pressure_area_B_m2[a], loads.pressure_area_B_m2[a] + np, 0.0);
    std::fill(loads.pressure_moment_B_m3[a], loads.pressure_moment_B_m3[a] + np, 0.0);
  }
  std::fill(loads.mass_flow_out_kgps, loads.mass_flow_out_kgps + np, 0.0);
  const CgArrays cg{dyn->cg_B_m(0), dyn->cg_B_m(1), dyn->cg_B_m(2)};
  engines->add_loads(cg, loads, h);
  rcs->step(h, cg, loads);
  if (fins) {
    fins->add_loads({dyn->air_velocity_B_mps(0), dyn->air_velocity_B_mps(1), dyn->air_velocity_B_mps(2)},
                    dyn->density_kgpm3(), dyn->mach(), cg, loads, {x.col(kWx), x.col(kWy), x.col(kWz)});
  }
}

void MissionBatch::Impl::sense_and_navigate(double t, double h, int substeps) {
  // Sensors lane by lane, then the navigation filter of all lanes at once (propagation, then the
  // GNSS fixes each lane's receiver delivered, in their order: a lane's sequence is the one a
  // filter of its own would see).
  const bool perfect = m.navigation.mode == NavMode::perfect;
  if (!perfect) {
    // The IMUs' white noise, 6 normals per lane and step: the uniforms lane by lane, their inverse
    // CDFs for all lanes in whole batches (the values each IMU draws itself: the batch function
    // gives the scalar function's bits). One lane at a time, the batches held 6 of their 16 slots.
    for (int i = 0; i < n; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      double* u = imu_white_u.data() + 6 * ui;
      imu_white_given[ui] = phase[ui] != MissionPhase::finished && imu[ui]->next_white_uniforms(u) ? 1 : 0;
      if (!imu_white_given[ui])
        for (int k = 0; k < 6; ++k) u[k] = 0.5;
    }
    const int total = 6 * n;
    for (int off = 0; off < total; off += kMaxQuantileBatch)
      standard_normal_quantiles(imu_white_u.data() + off, imu_white_z.data() + off,
                                std::min(kMaxQuantileBatch, total - off));
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    nav_active[ui] = 0;
    if (phase[ui] == MissionPhase::finished) continue;
    nav_active[ui] = 1;
    const Vec3 p(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    const Vec3 v(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i));
    const Quat q = Quat(x.at(kQw, i), x.at(kQx, i), x.at(kQy, i), x.at(kQz, i)).normalized();
    const Vec3 w(x.at(kWx, i), x.at(kWy, i), x.at(kWz, i));
    const std::size_t unp = static_cast<std::size_t>(np);
    Vec3 f_B(imu_f_B_mps2[ui], imu_f_B_mps2[unp + ui], imu_f_B_mps2[2 * unp + ui]);
    if (!active[ui]) {
      // Held on the pad: the specific force is the reaction to gravity and the centrifugal term.
      const Vec3 g_E = gravitation_E(dyn->model().gravity, p) + Vec3(omega * omega * p.x(), omega * omega * p.y(), 0.0);
      f_B = -(q.conjugate() * g_E);
    }
    if (perfect) {
      NavTruth truth;
      truth.t_s = t;
      truth.p_EBcm_E_m = p;
      truth.v_EBcm_E_mps = v;
      truth.q_EB = q;
      truth.w_IB_B_radps = w;
      truth.f_B_mps2 = f_B;
      nav->set_truth(i, truth);
      continue;
    }
    // The IMU samples at its own rate 1/h_imu (h = substeps h_imu): over a coarse step the mean
    // of its samples is the measurement over the step (white noise N / sqrt(h), biases averaged),
    // drawn at once (ImuModel::measure_mean: one draw per triad, not one per sample).
    // The specific force is the step's mean: the RK4 stages' values with the method's weights (the
    // loads are held over the step, but the mass, the air data and the aero force move). The last
    // stage alone leads the mean by h/2 df/dt; in the ascent (the propellant burning off at 4 g,
    // df/dt ~ 0.7 m/s^3) the filter took that for a velocity error of 0.17 m/s at 0.04 s steps
    // and 0.33 m/s at 0.1 s, where the chi-square gate rejected 20 GNSS fixes in a row (session 14).
    // The angular rate is a state that moves within the step:
    // each gyro sample sees it interpolated linearly between the step's start and end, so their
    // mean is the mean of the two (the trapezoid rule). The end value alone puts the gyro h/2
    // ahead of the body, an attitude error of (change of rate) x h/2 that no longer cancels when
    // the step changes during a rotation: a flip ending inside the 0.1 s coast window left
    // 0.07 deg, which the 4 g entry burn turned into a 290 m navigation error (default campaign
    // run 41, session 6).
    Vec3& w0 = imu_prev_w_B[ui];
    if (!w0.allFinite()) w0 = w;
    const ImuSample sample = imu[ui]->measure_mean(t - h, substeps, f_B, (w0 + 0.5 * (w - w0)).eval(),
                                                   imu_white_given[ui] ? imu_white_z.data() + 6 * ui : nullptr);
    w0 = w;
    nav_samples[ui] = sample;
  }
  if (perfect) return;
  nav->propagate(nav_samples.data(), nav_active.data(), h);
  int most_fixes = 0;
  const auto keep_every = [&](double rate_hz) {  // receiver epochs per fix taken (0 Hz: every fix)
    return rate_hz > 0.0 ? static_cast<std::uint64_t>(std::llround(m.navigation.gnss.rate_hz / rate_hz)) : std::uint64_t{1};
  };
  const std::uint64_t sparse_every = keep_every(m.navigation.gnss_rate_before_entry_hz);
  const std::uint64_t descent_every = keep_every(m.navigation.gnss_rate_before_landing_burn_hz);
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    nav_fix_count[ui] = 0;
    if (!nav_active[ui]) continue;
    const Vec3 p(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    const Vec3 v(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i));
    // Before the entry burn the receiver gives one fix in `sparse_every` (by epoch, so the same
    // fixes whatever the step; navigation.gnss_rate_before_entry_hz), from the step the burn starts
    // one in `descent_every` (navigation.gnss_rate_before_landing_burn_hz), every fix from the step
    // the landing burn lights: a receiver set to a lower output rate until then. (Until session 16
    // the rule was applied where a fix was delivered, and the receiver drew every epoch's fix: 2 %
    // of the CPU.)
    const std::uint64_t every = phase[ui] < MissionPhase::entry_burn     ? sparse_every
                                : phase[ui] < MissionPhase::landing_burn ? descent_every
                                                                         : 1;
    gnss[ui]->observe(t, p, v, every);
    int& count = nav_fix_count[ui];
    while (count < kGnssMaxPendingFixes && gnss[ui]->poll(t, nav_fixes[ui][static_cast<std::size_t>(count)])) ++count;
    most_fixes = std::max(most_fixes, count);
  }
  for (int k = 0; k < most_fixes; ++k) {
    for (int i = 0; i < np; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      nav_fix_ptr[ui] = i < n && k < nav_fix_count[ui] ? &nav_fixes[ui][static_cast<std::size_t>(k)] : nullptr;
    }
    nav->update_gnss(nav_fix_ptr.data(), nav_fix_result.data());
    for (int i = 0; i < n; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      if (nav_fix_ptr[ui] == nullptr || nav_fix_result[ui] != GnssUpdateResult::reset) continue;
      std::ostringstream note;
      note.setf(std::ios::fixed);
      note.precision(2);
      note << "t = " << t << " s: navigation: " << m.navigation.gnss_gate_reset_fixes
           << " GNSS fixes in a row rejected by the gate; position and velocity covariance raised, fix applied";
      rec[ui].event_notes.push_back(note.str());
    }
  }
}

std::vector<int> MissionBatch::Impl::entry_engines_after_failures(int i) const {
  const std::vector<Vec3>& pos = m.vehicle().engines.p_BoGimbal_B_m;
  auto failed = [&](int e) { return engines->failed(e)[i] > 0.5; };
  auto lateral = [&](int e) { return Eigen::Vector2d(pos[static_cast<std::size_t>(e)].y(), pos[static_cast<std::size_t>(e)].z()); };
  // Opposite engine of e: the one at -lateral(e) (within 1 cm), none for the centre.
  auto opposite = [&](int e) {
    const Eigen::Vector2d r = lateral(e);
    if (r.norm() < 0.01) return -1;
    for (int k = 0; k < n_engines; ++k)
      if (k != e && (lateral(k) + r).norm() < 0.01) return k;
    return -1;
  };
  std::vector<int> set = m.entry_burn.engines;
  auto in_set = [&](int e) { return std::find(set.begin(), set.end(), e) != set.end(); };
  for (std::size_t j = 0; j < set.size(); ++j) {
    const int e = set[j];
    if (!failed(e)) continue;
    const int partner = opposite(e);
    set.erase(set.begin() + static_cast<std::ptrdiff_t>(j));
    --j;
    if (partner < 0 || !in_set(partner)) continue;
    // The working opposite pair outside the set nearest in azimuth to the failed engine.
    int best = -1;
    double best_cos = -2.0;
    for (int k = 0; k < n_engines; ++k) {
      const int o = opposite(k);
      if (o < 0 || in_set(k) || in_set(o) || failed(k) || failed(o) || k == e || o == e) continue;
      const double c = lateral(k).normalized().dot(lateral(e).normalized());
      if (c > best_cos) {
        best_cos = c;
        best = k;
      }
    }
    if (best >= 0) {
      set[static_cast<std::size_t>(std::find(set.begin(), set.end(), partner) - set.begin())] = best;
      set.push_back(opposite(best));
    }
  }
  std::sort(set.begin(), set.end());
  return set;
}

void MissionBatch::Impl::flush_predictions(std::size_t from) {
  if (from < predictions.size()) predict_impacts(predictions.data() + from, predictions.size() - from);
  for (std::size_t k = from; k < predictions.size(); k += predictions[k].use == PredictUse::boostback ? 3 : 1)
    apply_prediction(k);
  predictions.resize(from);
}

void MissionBatch::Impl::apply_prediction(std::size_t k) {
  const PredictRequest& r = predictions[k];
  const std::size_t ui = static_cast<std::size_t>(r.lane);
  if (phase[ui] != r.phase) return;  // the phase ended in the step that asked
  const double t = r.t_s;
  switch (r.use) {
    case PredictUse::store:
      if (r.ok) predicted_impact_E[ui] = r.impact_E;
      predicted_tof_s[ui] = r.ok ? r.tof_s : kNaN;
      prediction_t[ui] = t;
      break;
    case PredictUse::store_point:
      if (r.ok) predicted_impact_E[ui] = r.impact_E;
      break;
    case PredictUse::range_cutoff: {
      // MECO at the interpolated time the predicted impact's along-track distance past the target
      // crosses zero; past it already: at the next step.
      if (r.ok) {
        const double past = (r.impact_E - p_target_E).dot(r.a);
        if (past >= 0.0) {
          meco_cut_now[ui] = 1;
        } else if (std::isfinite(last_range_past_m[ui]) && past > last_range_past_m[ui]) {
          const double rate = (past - last_range_past_m[ui]) / (t - last_predict_t[ui]);
          meco_planned_t[ui] = t + (-past) / rate;
        }
        last_range_past_m[ui] = past;
      }
      last_predict_t[ui] = t;
      const double to_cross = std::isfinite(meco_planned_t[ui]) ? meco_planned_t[ui] - t : 0.0;
      meco_next_predict_t[ui] = t + std::clamp(0.4 * to_cross, 0.5, 6.0);
      break;
    }
    case PredictUse::boostback: {
      // The velocity change that puts the predicted point on the target (J^-1 miss, J from the
      // +1 m/s east and north predictions) and the cutoff time it needs at the thrust acceleration.
      const PredictRequest& re = predictions[k + 1];
      const PredictRequest& rn = predictions[k + 2];
      if (!(r.ok && re.ok && rn.ok)) break;
      const Vec3& east_h = r.a;
      const Vec3& north_h = r.b;
      auto horizontal = [&](const Vec3& a) { return Vec3(a - a.dot(r.c) * r.c); };
      predicted_impact_E[ui] = r.impact_E;
      const Vec3 miss_E = horizontal(p_target_E - r.impact_E);
      const Vec3 de = horizontal(re.impact_E - r.impact_E), dn = horizontal(rn.impact_E - r.impact_E);
      Eigen::Matrix2d J;
      J << de.dot(east_h), dn.dot(east_h), de.dot(north_h), dn.dot(north_h);
      const Eigen::Vector2d b(miss_E.dot(east_h), miss_E.dot(north_h));
      if (std::fabs(J.determinant()) > 1e-6) {
        const Eigen::Vector2d dv = J.inverse() * b;  // [m/s] east, north
        const Vec3 dv_E = dv.x() * east_h + dv.y() * north_h;
        boostback_dir_E[ui] = unit_or(dv_E, boostback_dir_E[ui]);
        boostback_cut_t[ui] = t + dv_E.norm() / r.x;
      }
      break;
    }
  }
}

bool MissionBatch::Impl::predict_impact(int i, const PointState& s0, bool with_entry_burn, Vec3& impact_E,
                                        double& tof_s, double stop_alt_m, bool with_landing_burn,
                                        double lit_throttle) const {
  PredictRequest r;
  r.lane = i;
  r.s0 = s0;
  r.with_entry_burn = with_entry_burn;
  r.with_landing_burn = with_landing_burn;
  r.stop_alt_m = stop_alt_m;
  r.lit_throttle = lit_throttle;
  predict_impacts(&r, 1);
  impact_E = r.impact_E;
  tof_s = r.tof_s;
  return r.ok;
}

void MissionBatch::Impl::predict_impacts(PredictRequest* req, std::size_t n_req) const {
  // Point mass over the rotating Earth: gravity, Coriolis and centrifugal terms, drag C_D A (engine
  // first) with US76 density, and optionally the planned entry burn (retrograde, full thrust of its
  // engines) between its start altitude and end speed. Fixed-step midpoint rule (classical RK4 in
  // the high coast). The requests fly together, step by step: every round evaluates the
  // environment (geodesy, forecast wind, US76, gravitation, drag) at the one point each unfinished
  // prediction waits for, in vectorised loops over the predictions, and then advances each
  // prediction's own steps (step sizes, burns, landing-burn trigger) up to the next point it needs.
  // A prediction's result depends only on its own request, whatever else flies with it.
  const double h_coast = m.descent.predictor_step_s;
  const EngineConfig& ec = m.vehicle().engines.engine;
  const LandingBurnConfig& lb = m.landing_burn;
  // The landing burn's step. 1 s since session 18 (0.5 s before): the predictions of 16 runs moved
  // 0.3 m further from a 0.125 s reference on average (6.5 m for the entry burn's, 3.9 m for the
  // descent's), for 7 fewer steps in each of the about 75 predictions per run that fly the burn.
  constexpr double kLandingBurnStep_s = 1.0;
  // Coast steps (no burn) more than kHighCoastHeight_m above the stop altitude: the classical RK4
  // at descent.predictor_high_step_s (0: off), four environment evaluations per step where the
  // midpoint rule takes two per predictor_step_s. At 6 s against 2 s (session 18) the predictions
  // moved 3.5 / 5.5 / 3.1 m (mean) from a 0.25 s midpoint reference for the range cutoff / entry
  // burn / descent, against 3.5 / 6.3 / 3.6 m with the midpoint rule alone, for two thirds of the
  // cost of those steps. Below this height the landing burn's trigger is evaluated at step starts
  // and interpolated between them: those steps stay short.
  constexpr double kHighCoastHeight_m = 12000.0;
  constexpr int kMaxSteps = 4000;
  const double h_high = m.descent.predictor_high_step_s;

  // The environment at a point: computed once per point and reused for the thrust variants at the
  // start of a step; the end of a step is the start of the next.
  struct PointEnv {
    double alt = 0;
    Vec3 v_air = Vec3::Zero();
    Vec3 a_coast = Vec3::Zero();  // gravitation + Coriolis/centrifugal + drag
    double speed = 0, airspeed = 0;
  };
  // The landing burn's ignition and end fall between step starts, where its trigger and the sink
  // rate are evaluated: both are interpolated linearly in time between the last two step starts, so
  // that the steps need not be short for them (0.25 s steps in the last 6 km were 40 % of a
  // descent prediction's work). Ignition: the step that crossed the trigger is flown again up to
  // the interpolated crossing, and the burn starts there. End: the point where the sink rate
  // falls to 1 m/s. The previous step start:
  struct StepStart {
    bool valid = false;  // a coast step (no entry burn), usable for the ignition interpolation
    PointState s{Vec3::Zero(), Vec3::Zero(), 0.0};
    double t = 0, h = 0, trigger = 0, sink = 0;
    PointEnv e;
  };
  // One prediction in flight. `wait` is what the point it waits for is: the step's end (which is
  // also the next step's start) or an RK4 / midpoint stage inside the step.
  enum class Wait : std::uint8_t { step_end, stage2, stage3, stage4, midpoint };
  struct Flight {
    // Constants of the request.
    int n_entry = 0;
    double entry_budget_kg = 0, entry_thrust = 0, entry_flow = 0;
    double landing_thrust = 0, landing_flow = 0, stop_alt = 0, k_drag = 1;
    bool with_landing_burn = false;
    const WindProfile* wind = nullptr;
    // State.
    PointState s{Vec3::Zero(), Vec3::Zero(), 0.0};
    double t = 0, h = 0, burn_t = 0, entry_burned_kg = 0;
    double h_limit = std::numeric_limits<double>::infinity();
    bool burning_done = false, landing = false, partial = false, prev_landing = false, started = false;
    bool done = false;
    int steps = 0;
    StepStart prev;
    PointEnv e0;  // environment at s
    // The step in progress.
    Wait wait = Wait::step_end;
    bool burn = false;
    double alt0 = 0, flow = 0;
    Vec3 a0 = Vec3::Zero(), v2 = Vec3::Zero(), a2 = Vec3::Zero(), v3 = Vec3::Zero(), a3 = Vec3::Zero();
    Vec3 p_next = Vec3::Zero(), v_next = Vec3::Zero();
    // The point the flight waits for.
    Vec3 q_p = Vec3::Zero(), q_v = Vec3::Zero();
    double q_mass = 0;
  };
  std::vector<Flight> fl(n_req);
  for (std::size_t j = 0; j < n_req; ++j) {
    const PredictRequest& r = req[j];
    Flight& f = fl[j];
    const int i = r.lane;
    // The lane's entry-burn engines (an engine failure may have changed them) and the propellant the
    // burn may use before its reserve cut (min_propellant_kg): an engine-out ascent burns longer and
    // leaves less, and a prediction that flew the whole burn anyway put MECO late and the landing
    // kilometres long (2000 runs, session 7: every engine-out run missed).
    f.n_entry = static_cast<int>(entry_engines[static_cast<std::size_t>(i)].size());
    f.entry_budget_kg = std::max(0.0, mass->lox_kg()[i] + mass->rp1_kg()[i] - m.entry_burn.min_propellant_kg);
    f.entry_thrust = f.n_entry * m.entry_burn.throttle * ec.mass_flow_max_kgps * ec.exhaust_velocity_mps;
    f.entry_flow = f.n_entry * m.entry_burn.throttle * ec.mass_flow_max_kgps;
    f.burning_done = !r.with_entry_burn || !m.entry_burn.enabled;
    // Landing burn: the landing engine at the predictor's planned throttle (sea-level thrust).
    // (lit_throttle >= 0: already burning at that throttle.)
    const double landing_throttle = r.lit_throttle >= 0.0 ? r.lit_throttle : lb.predictor.throttle_nominal;
    f.landing_thrust = r.with_landing_burn ? landing_throttle * engines->full_thrust_n(lb.engine, i, 101325.0) : 0.0;
    f.landing_flow = landing_throttle * ec.mass_flow_max_kgps;
    f.landing = r.with_landing_burn && r.lit_throttle >= 0.0;
    f.with_landing_burn = r.with_landing_burn;
    f.stop_alt = r.stop_alt_m;
    f.k_drag = drag_scale[static_cast<std::size_t>(i)];
    f.wind = forecast_wind[static_cast<std::size_t>(i)];
    f.s = r.s0;
    f.q_p = r.s0.p_E_m;
    f.q_v = r.s0.v_E_mps;
    f.q_mass = r.s0.mass_kg;
  }

  auto accel_from = [&](const Flight& f, const PointEnv& e, const Vec3& v, double mass_kg, bool burn) {
    Vec3 a = e.a_coast;
    if (burn && e.speed > 1.0) a -= f.entry_thrust / mass_kg * v / e.speed;
    // The landing burn's thrust against the forecast-relative airflow: the booster flies inside the
    // holdable cone around it (engine first, statically stable), so in a 10 m/s head wind its
    // thrust brakes the ground speed harder than a burn against the Earth-relative velocity.
    if (f.landing && e.airspeed > 1e-3) a -= f.landing_thrust / mass_kg * e.v_air / e.airspeed;
    return a;
  };
  auto finish = [&](std::size_t j, bool ok, const Vec3& impact, double tof) {
    fl[j].done = true;
    req[j].ok = ok;
    if (ok) {
      req[j].impact_E = impact;
      req[j].tof_s = tof;
    }
  };
  // A step from f.s with environment f.e0 (the body of the former one-prediction loop up to the
  // stage points); false when the prediction ended (impact, or the step budget).
  auto begin_step = [&](std::size_t j) {
    Flight& f = fl[j];
    for (;;) {
      if (f.steps++ >= kMaxSteps) {
        finish(j, false, Vec3::Zero(), 0.0);
        return;
      }
      f.h = h_coast;
      const PointEnv& e0 = f.e0;
      f.alt0 = e0.alt;
      f.a0 = accel_from(f, e0, f.s.v_E_mps, f.s.mass_kg, false);
      double trigger = -std::numeric_limits<double>::infinity();  // >= 0: stopping needs the whole burn
      double sink_now = 0;
      if (f.with_landing_burn) {
        const double sink = -f.s.v_E_mps.dot(f.s.p_E_m.normalized());
        sink_now = sink;
        const double height = f.alt0 - f.stop_alt;
        if (!f.landing && !f.partial && sink > 0 && height < 10000.0 && height > 0) {
          trigger = sink * sink / (2.0 * height) - (f.landing_thrust / f.s.mass_kg + f.a0.dot(f.s.p_E_m.normalized()));
          if (trigger >= 0.0) {
            if (f.prev.valid && std::isfinite(f.prev.trigger) && f.prev.trigger < 0.0) {
              // Crossed inside the last step: fly it again up to the crossing.
              f.h_limit = std::max(f.prev.h * f.prev.trigger / (f.prev.trigger - trigger), 1e-3);
              f.s = f.prev.s;
              f.t = f.prev.t;
              f.e0 = f.prev.e;
              f.prev.valid = false;
              f.partial = true;
              continue;
            }
            f.landing = true;
          }
        }
        if (f.landing && sink < 1.0) {
          const double fr = f.prev_landing && f.prev.sink > 1.0 ? (f.prev.sink - 1.0) / (f.prev.sink - sink) : 1.0;
          const Vec3 impact = f.prev_landing ? Vec3(f.prev.s.p_E_m + fr * (f.s.p_E_m - f.prev.s.p_E_m)) : f.s.p_E_m;
          finish(j, true, impact, f.prev_landing ? f.prev.t + fr * (f.t - f.prev.t) : f.t);
          return;
        }
      }
      // Entry-burn window (decided at the start of the step). The step is cut to land on the burn's
      // start altitude, end speed and longest duration (a 1 s step would move the burn's end by up to
      // 60 m/s: kilometres at the ground).
      const Vec3 up = f.s.p_E_m.normalized();
      const double sink = -f.s.v_E_mps.dot(up);
      const bool high = h_high > 0.0 && !f.landing && f.alt0 - f.stop_alt > kHighCoastHeight_m;
      double hs = high ? h_high : f.h;
      f.burn = false;
      if (!f.burning_done && sink > 0 && f.alt0 < m.entry_burn.start_altitude_m + 1e-6) {
        const double speed0 = f.s.v_E_mps.norm();
        f.burn = speed0 > m.entry_burn.end_speed_mps + 0.05 && f.burn_t < m.entry_burn.max_duration_s - 1e-6 &&
                 f.entry_burned_kg < f.entry_budget_kg - 1e-6 && f.n_entry > 0;
        if (!f.burn) {
          f.burning_done = true;
        } else {
          hs = f.h;
          const double decel = f.entry_thrust / f.s.mass_kg - f.a0.dot(f.s.v_E_mps / speed0);
          if (decel > 0) hs = std::min(hs, std::max((speed0 - m.entry_burn.end_speed_mps) / decel, 0.01));
          hs = std::min(hs, m.entry_burn.max_duration_s - f.burn_t);
          hs = std::min(hs, (f.entry_budget_kg - f.entry_burned_kg) / f.entry_flow);
        }
      } else if (!f.burning_done && sink > 0) {
        // To just past the burn's start altitude, falling with the present vertical acceleration
        // (gravity, nearly: the positive root of dz = sink t + a t^2 / 2, in the form without
        // cancellation). Until session 18 the fall was at the present sink rate: gravity carried the
        // step's end 0.5 g h^2 past the start (20 m at 2 s), and the range cutoff's predictions were
        // 9 m from the reference on average instead of 3.5 m.
        const double dz = std::max(f.alt0 - m.entry_burn.start_altitude_m, 0.0);
        const double a_down = -f.a0.dot(up);
        const double t_start =
            a_down > 0.0 ? 2.0 * dz / (sink + std::sqrt(sink * sink + 2.0 * a_down * dz)) : dz / sink;
        hs = std::min(hs, t_start + 1e-3);
      }
      if (f.landing) hs = std::min(hs, kLandingBurnStep_s);
      hs = std::min(hs, f.h_limit);
      f.h_limit = std::numeric_limits<double>::infinity();
      f.h = hs;
      f.flow = (f.burn ? f.entry_flow : 0.0) + (f.landing ? f.landing_flow : 0.0);
      if (f.with_landing_burn) {
        f.prev.valid = !f.burn && !f.landing && !f.partial;
        f.prev.s = f.s;
        f.prev.t = f.t;
        f.prev.h = f.h;
        f.prev.trigger = trigger;
        f.prev.sink = sink_now;
        f.prev.e = f.e0;
        f.prev_landing = f.landing;
      }
      const double h = f.h;
      const Vec3& p = f.s.p_E_m;
      const Vec3& v = f.s.v_E_mps;
      if (high && !f.burn) {  // RK4 (no thrust, constant mass)
        f.v2 = v + 0.5 * h * f.a0;
        f.q_p = p + 0.5 * h * v;
        f.q_v = f.v2;
        f.q_mass = f.s.mass_kg;
        f.wait = Wait::stage2;
      } else {  // midpoint rule
        const Vec3 a0b = f.burn || f.landing ? accel_from(f, e0, v, f.s.mass_kg, f.burn) : f.a0;
        f.v2 = v + 0.5 * h * a0b;  // v_mid
        f.q_p = p + 0.5 * h * v;
        f.q_v = f.v2;
        f.q_mass = f.s.mass_kg - 0.5 * h * f.flow;
        f.wait = Wait::midpoint;
      }
      return;
    }
  };
  // The step's end is known: wait for its environment.
  auto end_step = [&](Flight& f, const Vec3& p_next, const Vec3& v_next) {
    f.p_next = p_next;
    f.v_next = v_next;
    if (f.burn) {
      f.burn_t += f.h;
      f.entry_burned_kg += f.h * f.entry_flow;
    }
    f.q_p = p_next;
    f.q_v = v_next;
    f.q_mass = f.s.mass_kg - f.h * f.flow;
    f.wait = Wait::step_end;
  };
  auto consume = [&](std::size_t j, const PointEnv& e) {
    Flight& f = fl[j];
    const double h = f.h;
    const Vec3& p = f.s.p_E_m;
    const Vec3& v = f.s.v_E_mps;
    switch (f.wait) {
      case Wait::step_end:
        if (f.started) {
          if (e.alt <= f.stop_alt) {
            const double fr = (f.alt0 - f.stop_alt) / std::max(f.alt0 - e.alt, 1e-9);
            finish(j, true, Vec3(p + fr * (f.p_next - p)), f.t + fr * h);
            return;
          }
          f.s.p_E_m = f.p_next;
          f.s.v_E_mps = f.v_next;
          f.s.mass_kg -= h * f.flow;
          f.t += h;
          if (f.partial) {  // at the interpolated ignition point
            f.partial = false;
            f.landing = true;
          }
        }
        f.started = true;
        f.e0 = e;
        begin_step(j);
        return;
      case Wait::stage2:
        f.a2 = accel_from(f, e, f.q_v, f.q_mass, f.burn);
        f.v3 = v + 0.5 * h * f.a2;
        f.q_p = p + 0.5 * h * f.v2;
        f.q_v = f.v3;
        f.wait = Wait::stage3;
        return;
      case Wait::stage3: {
        f.a3 = accel_from(f, e, f.q_v, f.q_mass, f.burn);
        const Vec3 v4 = v + h * f.a3;
        f.q_p = p + h * f.v3;
        f.q_v = v4;
        f.wait = Wait::stage4;
        return;
      }
      case Wait::stage4: {
        const Vec3 a4 = accel_from(f, e, f.q_v, f.q_mass, f.burn);
        const Vec3& v4 = f.q_v;
        end_step(f, p + (h / 6.0) * (v + 2.0 * f.v2 + 2.0 * f.v3 + v4),
                 v + (h / 6.0) * (f.a0 + 2.0 * f.a2 + 2.0 * f.a3 + a4));
        return;
      }
      case Wait::midpoint: {
        const Vec3 a_mid = accel_from(f, e, f.q_v, f.q_mass, f.burn);
        end_step(f, p + h * f.v2, v + h * a_mid);
        return;
      }
    }
  };

  // Rounds: the environment at every waiting point, then each flight advances.
  // The waiting points and their environment, one array per component over the flights in flight.
  struct Scratch {
    std::vector<double> px, py, pz, vx, vy, vz, mass, k_drag, alt, sl, cl, so, co;
    std::vector<double> ax, ay, az, gx, gy, gz, speed, airspeed;  // air velocity, coast acceleration
    void resize(std::size_t k) {
      for (auto* a : {&px, &py, &pz, &vx, &vy, &vz, &mass, &k_drag, &alt, &sl, &cl, &so, &co, &ax, &ay, &az, &gx, &gy,
                      &gz, &speed, &airspeed})
        a->resize(k);
    }
  } w;
  std::vector<std::size_t> live;
  live.reserve(n_req);
  for (std::size_t j = 0; j < n_req; ++j) live.push_back(j);
  const Us76TableView atm = us76_table().view();
  const GravityField& grav = dyn->model().gravity;
  const bool vacuum = m.environment.atmosphere == AtmosphereChoice::vacuum;
  const double om = omega;
  const FastEllipsoid el = ellipsoid;
  const double* drag_table = drag_area_by_mach.data();
  const std::size_t drag_last = drag_area_by_mach.size() - 2;
  const double drag_step = drag_mach_step;
  while (!live.empty()) {
    const std::size_t nl = live.size();
    // Padded to whole vectors of 8 with copies of the first point (their values are not used), so
    // that every point is evaluated by the loops' vector bodies: a round has a few points, which a
    // loop of nl would leave to its scalar remainder.
    constexpr std::size_t kVec = 8;
    const std::size_t nv = (nl + kVec - 1) / kVec * kVec;
    w.resize(nv);
    for (std::size_t l = 0; l < nv; ++l) {
      const Flight& f = fl[live[l < nl ? l : 0]];
      w.px[l] = f.q_p.x(), w.py[l] = f.q_p.y(), w.pz[l] = f.q_p.z();
      w.vx[l] = f.q_v.x(), w.vy[l] = f.q_v.y(), w.vz[l] = f.q_v.z();
      w.mass[l] = f.q_mass;
      w.k_drag[l] = f.k_drag;
    }
    {
      double* __restrict alt = w.alt.data();
      double* __restrict sl = w.sl.data();
      double* __restrict cl = w.cl.data();
      double* __restrict so = w.so.data();
      double* __restrict co = w.co.data();
      const double* __restrict px = w.px.data();
      const double* __restrict py = w.py.data();
      const double* __restrict pz = w.pz.data();
      for (std::size_t b = 0; b < nv; b += kVec) {
#pragma omp simd
        for (std::size_t l = b; l < b + kVec; ++l)
          fast_geodetic(el, px[l], py[l], pz[l], sl[l], cl[l], so[l], co[l], alt[l]);
      }
    }
    // The forecast wind (each lane's own profile: a search, one prediction at a time).
    for (std::size_t l = 0; l < nv; ++l) {
      if (l >= nl) {  // padding: the first point's
        w.ax[l] = w.ax[0], w.ay[l] = w.ay[0], w.az[l] = w.az[0];
        continue;
      }
      const Flight& f = fl[live[l]];
      Vec3 v_air(w.vx[l], w.vy[l], w.vz[l]);
      if (f.wind) v_air -= ned_to_E(w.sl[l], w.cl[l], w.so[l], w.co[l], f.wind->at(w.alt[l]));
      w.ax[l] = v_air.x(), w.ay[l] = v_air.y(), w.az[l] = v_air.z();
    }
    {
      const double* __restrict px = w.px.data();
      const double* __restrict py = w.py.data();
      const double* __restrict pz = w.pz.data();
      const double* __restrict vx = w.vx.data();
      const double* __restrict vy = w.vy.data();
      const double* __restrict vz = w.vz.data();
      const double* __restrict mass_kg = w.mass.data();
      const double* __restrict k_drag = w.k_drag.data();
      const double* __restrict alt = w.alt.data();
      const double* __restrict wx = w.ax.data();
      const double* __restrict wy = w.ay.data();
      const double* __restrict wz = w.az.data();
      double* __restrict gx = w.gx.data();
      double* __restrict gy = w.gy.data();
      double* __restrict gz = w.gz.data();
      double* __restrict speed = w.speed.data();
      double* __restrict airspeed = w.airspeed.data();
      // Whole vectors of kVec (a fixed trip count: the vectoriser's cost model sends a loop of a
      // few iterations to its scalar version).
      for (std::size_t b = 0; b < nv; b += kVec) {
#pragma omp simd
        for (std::size_t l = b; l < b + kVec; ++l) {
          double temp_k, pres_pa, rho, a_sound;
          const double z = alt[l] < kUs76MinAltitude_m                     // std::clamp, as before
                               ? kUs76MinAltitude_m
                               : (kUs76MaxAltitude_m < alt[l] ? kUs76MaxAltitude_m : alt[l]);
          atm.eval(z, temp_k, pres_pa, rho, a_sound);
          if (vacuum) rho = 0.0;
          speed[l] = std::sqrt(vx[l] * vx[l] + vy[l] * vy[l] + vz[l] * vz[l]);
          double ax, ay, az;
          gravitation_E(grav, px[l], py[l], pz[l], ax, ay, az);
          ax += 2.0 * om * vy[l] + om * om * px[l];
          ay += -2.0 * om * vx[l] + om * om * py[l];
          az += 0.0;  // as the former Vec3 sum (it turns -0 into +0)
          const double as = std::sqrt(wx[l] * wx[l] + wy[l] * wy[l] + wz[l] * wz[l]);
          airspeed[l] = as;
          // drag_area_m2(as / a_sound), inline.
          const double mach = as / a_sound;
          const double u = (mach < 0.0 ? 0.0 : mach) / drag_step;  // std::max(mach, 0.0), as drag_area_m2
          const std::size_t cell_raw = static_cast<std::size_t>(u);
          const std::size_t cell = cell_raw < drag_last ? cell_raw : drag_last;
          const double fr_raw = u - static_cast<double>(cell);
          const double fr = 1.0 < fr_raw ? 1.0 : fr_raw;  // std::min(fr_raw, 1.0)
          const double cda = drag_table[cell] + fr * (drag_table[cell + 1] - drag_table[cell]);
          const double drag = 0.5 * rho * k_drag[l] * cda * as / mass_kg[l];
          gx[l] = ax - drag * wx[l];
          gy[l] = ay - drag * wy[l];
          gz[l] = az - drag * wz[l];
        }
      }
    }
    for (std::size_t l = 0; l < nl; ++l) {
      PointEnv e;
      e.alt = w.alt[l];
      e.v_air = Vec3(w.ax[l], w.ay[l], w.az[l]);
      e.a_coast = Vec3(w.gx[l], w.gy[l], w.gz[l]);
      e.speed = w.speed[l];
      e.airspeed = w.airspeed[l];
      consume(live[l], e);
    }
    std::size_t kept = 0;
    for (std::size_t l = 0; l < nl; ++l)
      if (!fl[live[l]].done) live[kept++] = live[l];
    live.resize(kept);
  }
}

void MissionBatch::Impl::event(int i, MissionEvent e, double t, const std::string& note) {
  MissionRecord& r = rec[static_cast<std::size_t>(i)];
  double& slot = r.event_t_s[static_cast<std::size_t>(e)];
  if (std::isnan(slot)) slot = t;
  std::ostringstream line;
  line.setf(std::ios::fixed);
  line.precision(2);
  line << "t = " << t << " s: " << to_string(e);
  if (!note.empty()) line << " (" << note << ")";
  r.event_notes.push_back(line.str());
}

void MissionBatch::Impl::finish(int i, double t, Outcome outcome, const std::string& reason) {
  const std::size_t ui = static_cast<std::size_t>(i);
  MissionRecord& r = rec[ui];
  r.outcome = outcome;
  r.reason = reason;
  r.t_end_s = t;
  r.propellant_left_kg = mass->lox_kg()[i] + mass->rp1_kg()[i];
  r.rcs_gas_left_kg = rcs->propellant_kg()[i];
  const Vec3 p(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
  r.nav_error_at_touchdown_m = (nav->estimate(i).p_EBcm_E_m - p).norm();
  phase[ui] = MissionPhase::finished;
  active[ui] = 0;
  for (int e = 0; e < n_engines; ++e) engines->ignition_command(e)[i] = 0.0;
  for (int j = 0; j < rcs->n_thrusters(); ++j) rcs->command(j)[i] = 0.0;
}

void MissionBatch::Impl::check_end(int i, double t) {
  const std::size_t ui = static_cast<std::size_t>(i);
  if (phase[ui] == MissionPhase::finished) return;
  MissionRecord& r = rec[ui];
  for (int k = 0; k < kNumRigidStates; ++k) {
    if (!std::isfinite(x.at(k, i))) {
      finish(i, t, Outcome::numerical_failure, "the state became non-finite (" + std::string(k < 3 ? "position" : "state") +
                                                   " component " + std::to_string(k) + ")");
      return;
    }
  }
  // Maxima (true air data of the last derivative evaluation).
  const double qbar = dyn->qbar_pa()[i];
  const double axial_g = std::fabs(dyn->specific_force_B_mps2(0)[i]) / kG0;
  if (active[ui]) {
    if (qbar > r.max_qbar_pa) {
      r.max_qbar_pa = qbar;
      r.t_max_qbar_s = t;
    }
    if (phase[ui] < MissionPhase::meco_coast && qbar > r.max_qbar_ascent_pa) {
      r.max_qbar_ascent_pa = qbar;
      r.t_max_qbar_ascent_s = t;
    }
    if (axial_g > r.max_axial_g) {
      r.max_axial_g = axial_g;
      r.t_max_axial_g_s = t;
    }
  }
  const OutcomeCriteria& crit = m.limits;
  {
    InFlightSample sample;
    sample.t_s = t;
    sample.qbar_pa = qbar;
    sample.axial_specific_force_mps2 = active[ui] ? dyn->specific_force_B_mps2(0)[i] : 0.0;
    // A tank that runs dry ends the burn even if the other still holds propellant.
    sample.propellant_kg = mass->depleted()[i] > 0.5 ? 0.0 : mass->lox_kg()[i] + mass->rp1_kg()[i];
    bool commanded = false;
    for (int e = 0; e < n_engines; ++e) commanded = commanded || engines->ignition_command(e)[i] > 0.5;
    sample.engine_commanded = commanded;
    const Outcome o = in_flight_outcome(sample, crit);
    if (o != Outcome::in_flight) {
      finish(i, t, o, in_flight_reason(o, sample, crit));
      return;
    }
  }
  // Contact: lowest leg tip at the deck plane, or the CG at the deck's altitude anywhere.
  if (active[ui]) {
    const Vec3 p(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
    const Quat q = Quat(x.at(kQw, i), x.at(kQx, i), x.at(kQy, i), x.at(kQz, i)).normalized();
    const Vec3 cg(dyn->cg_B_m(0)[i], dyn->cg_B_m(1)[i], dyn->cg_B_m(2)[i]);
    const LandingLegConfig& legs = *m.vehicle().landing_legs;
    const double lowest = lowest_tip_m[ui];
    const double alt = truth_alt_m[ui];  // truth_altitude_lanes(), this step
    // Near the target the deck plane decides (leg tips); anywhere else the ground is the ellipsoid
    // at the target's height (the tangent plane G leaves the surface by d^2 / 2R far away).
    const Vec3 p_G_lane = R_EG.transpose() * (p - p_deck_E[ui]);
    // Near the target: within 5 km horizontally (squared: no hypot per lane and step).
    const bool near = p_G_lane.x() * p_G_lane.x() + p_G_lane.y() * p_G_lane.y() < 5000.0 * 5000.0;
    const bool descending_phase = phase[ui] >= MissionPhase::meco_coast;
    const double below_cg_m = cg.x() - legs.tip_x_m;
    if ((descending_phase && near && lowest <= 0.0) || alt - below_cg_m <= m.target.alt_m - 1.0 ||
        (descending_phase && !near && alt - below_cg_m <= m.target.alt_m)) {
      const PadFrame pad{p_deck_E[ui], R_EG.transpose()};
      Mat3 inertia;
      inertia << dyn->inertia_ref_kgm2(kIxx)[i], dyn->inertia_ref_kgm2(kIxy)[i], dyn->inertia_ref_kgm2(kIxz)[i],
          dyn->inertia_ref_kgm2(kIxy)[i], dyn->inertia_ref_kgm2(kIyy)[i], dyn->inertia_ref_kgm2(kIyz)[i],
          dyn->inertia_ref_kgm2(kIxz)[i], dyn->inertia_ref_kgm2(kIyz)[i], dyn->inertia_ref_kgm2(kIzz)[i];
      const double g_local = gravitation_E(dyn->model().gravity, p_deck_E[ui]).norm();
      const TouchdownState st = touchdown_state_from_ecef(pad, p, Vec3(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i)), q,
                                                          Vec3(x.at(kWx, i), x.at(kWy, i), x.at(kWz, i)), omega, cg,
                                                          x.at(kMass, i), inertia, g_local);
      r.touched_down = true;
      r.touchdown = classify_touchdown(st, legs, m.deck, crit);
      const Vec3 centre = st.p_PBcm_G_m + st.R_GB * (footprint_centre_B_m(legs) - cg);
      r.touchdown_north_m = centre.x();
      r.touchdown_east_m = centre.y();
      event(i, MissionEvent::touchdown, t);
      event(i, MissionEvent::engine_cutoff, t);
      finish(i, t, r.touchdown.outcome, r.touchdown.reason);
      return;
    }
  }
  if (t >= m.limits.max_time_s) finish(i, t, Outcome::timeout, "no touchdown within the mission time limit");
}

// -------------------------------------------------------------------------------------------------
// Guidance and control
// -------------------------------------------------------------------------------------------------

void MissionBatch::Impl::rcs_pitch_yaw_assist(int i, double excess_y_nm, double excess_z_nm) {
  // Fire each thruster whose pitch/yaw moment about the CG is within 60 deg of the excess the
  // gimbal cannot give, once the excess is a quarter of one thruster's moment (no chatter on
  // rounding). The opposed pairs on the +-y (+-z) blocks give pure pitch (yaw): the roll phase
  // plane's own firings are kept.
  const Vec3 cg(dyn->cg_B_m(0)[i], dyn->cg_B_m(1)[i], dyn->cg_B_m(2)[i]);
  const RcsConfig& rc = rcs->config();
  const double excess = std::hypot(excess_y_nm, excess_z_nm);
  for (std::size_t j = 0; j < rc.thrusters.size(); ++j) {
    const Vec3 mj = (rc.thrusters[j].p_BoThruster_B_m - cg).cross(rc.thrusters[j].direction_B * rc.thrust_n);
    const double myz = std::hypot(mj.y(), mj.z());
    if (!(myz > 0.0) || excess < 0.25 * myz) continue;
    const double cosine = (mj.y() * excess_y_nm + mj.z() * excess_z_nm) / (myz * excess);
    if (cosine > 0.5) rcs->command(static_cast<int>(j))[i] = 1.0;
  }
}

void MissionBatch::Impl::rcs_phase_plane(int i, const Vec3& d_B, bool roll_only, const Vec3& w_B, double h_gnc) {
  // Per axis: the phase plane of rcs_phase_plane_sign (core/attitude_control.h). Session 13: its
  // commanded rate used to jump to deadband / k at the deadband's edge, and the coast chattered
  // across the edge, about a pulse a second (the 400 kg of nitrogen gone in 28 of 2000 runs); the
  // flip, without the braking curve, overshot its end by 10 deg and spent 80 kg coming back; and a
  // roll pulse of 0.1 s (8 deg/s^2) crossed the +-0.29 deg/s rate deadband every time.
  const CoastConfig& cc = m.coast;
  Vec3 theta = Vec3::Zero();
  if (!roll_only) {
    const Vec3 d = unit_or(d_B, Vec3::UnitX());
    const Vec3 e = Vec3::UnitX().cross(d);  // (0, -d_z, d_y)
    const double s = e.norm();
    const double angle = std::atan2(s, d.x());
    if (s > 1e-12) theta = e / s * angle;
  }
  const Vec3 cg(dyn->cg_B_m(0)[i], dyn->cg_B_m(1)[i], dyn->cg_B_m(2)[i]);
  const RcsConfig& rc = rcs->config();
  const std::size_t ui = static_cast<std::size_t>(i);
  // Roll alone (most lane-steps: the engines or fins hold pitch and yaw) needs only the roll axis:
  // the pitch and yaw terms of the selection below are then zero (session 18; before, every axis
  // was worked out each time, about 1 % of a campaign's CPU).
  const int n_axes = roll_only ? 1 : 3;
  Vec3 max_axis = Vec3::Constant(1e-9);
  std::vector<Vec3>& moments = rcs_moments_scratch;
  moments.resize(rc.thrusters.size());
  for (std::size_t j = 0; j < rc.thrusters.size(); ++j) {
    moments[j] = (rc.thrusters[j].p_BoThruster_B_m - cg).cross(rc.thrusters[j].direction_B * rc.thrust_n);
    for (int a = 0; a < n_axes; ++a) max_axis[a] = std::max(max_axis[a], std::fabs(moments[j][a]));
  }
  const double inertia[3] = {i_xx[ui], i_yy[ui], i_zz[ui]};
  const RcsPhasePlane pp{cc.deadband_rad, cc.rate_deadband_radps, cc.phase_plane_gain_s, cc.slew_rate_max_radps,
                         cc.braking_fraction};
  // Pulse-width modulated (rcs_phase_plane_pulse): the shortest pulse is the minimum on-time, and a
  // pulse brings the rate error it fires on back inside the rate deadband (3/4 of it left), ending
  // inside the GNC period (Rcs: a command is the fraction of the step a thruster fires).
  // The slew-rate limit applies to the pitch/yaw rate vector, not to each axis
  // (rcs_phase_plane_for_axis): a flip of a booster the ascent left rolled is a turn about a
  // diagonal body axis, which per-axis limits made at sqrt(2) times the slew rate with twice the
  // nitrogen (session 17: dispersed RTLS runs ran out of it).
  Vec3 torque_sign = Vec3::Zero();
  Vec3 on_time_s = Vec3::Zero();
  for (int a = 0; a < n_axes; ++a) {
    // Angular acceleration of a firing on this axis alone (the thrusters selected below).
    double torque = 0.0;
    for (const Vec3& mj : moments) {
      if (mj[a] > 0.5 * max_axis[a]) torque += mj[a];
    }
    const double alpha = inertia[a] > 0.0 ? torque / inertia[a] : 0.0;
    const RcsPhasePlane pa = a == 0 ? pp : rcs_phase_plane_for_axis(pp, theta[a], theta.y(), theta.z());
    const RcsPulse pulse = rcs_phase_plane_pulse(pa, theta[a], w_B[a], alpha, rc.min_on_time_s, h_gnc);
    torque_sign[a] = pulse.sign;
    on_time_s[a] = pulse.on_time_s;
  }
  // Thruster selection: fire j when its moment, normalised per axis by the largest available,
  // points along the wanted torque signs (each fired thruster helps; cross terms cancel in pairs),
  // for the longest on-time of the axes it serves.
  for (std::size_t j = 0; j < rc.thrusters.size(); ++j) {
    double score = 0, on_s = 0;
    for (int a = 0; a < n_axes; ++a) {
      const double share = torque_sign[a] * moments[j][a] / max_axis[a];
      score += share;
      if (share > 0.5) on_s = std::max(on_s, on_time_s[a]);
    }
    rcs->command(static_cast<int>(j))[i] = score > 0.5 ? std::min(1.0, on_s / h_gnc) : 0.0;
  }
}

void MissionBatch::Impl::gnc(double t, double h_gnc) {
  for (int i = 0; i < np; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    dir_x[ui] = 1.0;
    dir_y[ui] = dir_z[ui] = 0.0;
    max_yz[ui] = max_x[ui] = 0.0;
    fin_mx[ui] = fin_my[ui] = fin_mz[ui] = 0.0;
  }
  const CgArrays cg{dyn->cg_B_m(0), dyn->cg_B_m(1), dyn->cg_B_m(2)};
  const std::array<const double*, 3> v_air{dyn->air_velocity_B_mps(0), dyn->air_velocity_B_mps(1),
                                           dyn->air_velocity_B_mps(2)};
  const std::array<const double*, 3> w_B{x.col(kWx), x.col(kWy), x.col(kWz)};
  // Grid-fin authority and allocation cost microseconds per lane: evaluated only while some lane
  // steers with its fins, authority at 5 Hz. A lane's values depend only on its own phase and state
  // (lanes that do not steer with fins get zero), never on whether another lane needed the call.
  bool any_fins = false;
  for (int i = 0; i < np; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    fins_active[ui] = fins && i < n && fins->deployed_fraction()[i] > 0.5 &&
                              (phase[ui] == MissionPhase::aero_descent || phase[ui] == MissionPhase::landing_burn)
                          ? 1
                          : 0;
    any_fins = any_fins || fins_active[ui];
  }
  // On fixed time grids of mission time, so that a lane's refresh times never depend on when another
  // lane started to need the fins. The authority follows the dynamic pressure and Mach number,
  // which change over seconds: refreshed every 0.5 s, and at once for a lane whose fins have just
  // become active (before session 14 such a lane had none until the next refresh). Session 12,
  // 0.2 s instead of 0.1 s: the same landing counts at four seeds, about 3 % less CPU (the
  // authority's 84 table lookups per lane and refresh); session 14, 0.5 s (with the new lanes'
  // immediate refresh): docs/campaign_runner.md. The wind estimate (a first-order filter with
  // wind_estimate_tau_s = 2 s) every 0.4 s since session 22 (0.2 s before): three fin and body
  // load evaluations per lane and update were 3.5 % of the CPU; seven seeds land 13957 of 14000
  // against 13956, RTLS 5986 of 6000 either way, the same miss and touchdown-speed percentiles.
  constexpr double kFinAuthorityPeriod_s = 0.5;
  constexpr double kWindEstimatePeriod_s = 0.4;
  auto on_grid = [&](double period_s) {
    return std::llround(t / h_gnc) % std::max(1L, std::lround(period_s / h_gnc)) == 0;
  };
  if (any_fins && on_grid(kWindEstimatePeriod_s) && m.descent.wind_estimate_tau_s > 0.0) {
    estimate_wind(static_cast<double>(std::max(1L, std::lround(kWindEstimatePeriod_s / h_gnc))) * h_gnc);
  }
  const bool authority_due = on_grid(kFinAuthorityPeriod_s);
  bool any_due = false;
  for (int i = 0; i < np; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (!fins_active[ui]) fin_auth_valid[ui] = 0;
    fin_auth_due[ui] = fins_active[ui] && (authority_due || !fin_auth_valid[ui]) ? 1 : 0;
    any_due = any_due || fin_auth_due[ui];
  }
  if (any_due) {
    fins->control_authority(cg, v_air, dyn->density_kgpm3(), dyn->mach(), fin_auth_new_yz.data(), fin_auth_new_x.data(),
                            w_B, fin_auth_due.data());
    for (int i = 0; i < np; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      if (!fin_auth_due[ui]) continue;
      fin_auth_yz[ui] = fin_auth_new_yz[ui];
      fin_auth_x[ui] = fin_auth_new_x[ui];
      fin_auth_valid[ui] = 1;
    }
  }
  for (int i = 0; i < np; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (!fins_active[ui]) fin_auth_yz[ui] = fin_auth_x[ui] = 0.0;
  }
  geodesy_and_air_lanes();
  ignition_predictions_lanes();
  std::fill(ff_on.begin(), ff_on.end(), 0);
  std::fill(ff_set.begin(), ff_set.end(), 0);
  std::fill(stiff_due.begin(), stiff_due.end(), 0);
  for (int i = 0; i < n; ++i) gnc_lane(i, t, h_gnc);
  flush_predictions(0);
  body_aero_lanes();
  const std::size_t un = static_cast<std::size_t>(n);
  AttitudeControlInputs ain{dir_x.data(), dir_y.data(), dir_z.data(), roll_err.data(), w_x.data(), w_y.data(),
                            w_z.data(), i_xx.data(), i_yy.data(), i_zz.data(), stiffness.data(), max_yz.data(),
                            max_x.data()};
  AttitudeControlState ast{int_y.data(), int_z.data()};
  AttitudeControlOutputs aout{mom_x.data(), mom_y.data(), mom_z.data(), err_angle.data(), wn.data()};
  // Ascent gains for lanes before MECO, the descent floor after: a floor per lane, one call over
  // the lanes (one lane at a time until session 18).
  for (std::size_t k = 0; k < un; ++k)
    wn_floor[k] = phase[k] >= MissionPhase::meco_coast ? m.control.descent_wn_floor_radps : m.control.gains.wn_floor_radps;
  ain.wn_floor_radps = wn_floor.data();
  // Over the padded lanes (their outputs unused), so that every lane takes the loop's vector body
  // and its bits never depend on the batch (the loop vectorises since session 23).
  attitude_control_step(m.control.gains, static_cast<std::size_t>(np), h_gnc, ain, ast, aout);
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    const bool eng = use_engines_for_control[ui] != 0;
    // Feedback moment plus the feedforward that cancels the body's aerodynamic pitch/yaw moment.
    const double mx = mom_x[ui] + ff_x[ui], my = mom_y[ui] + ff_y[ui], mz = mom_z[ui] + ff_z[ui];
    // Powered with the fins out: the engines take the feedback up to their authority, the fins the
    // feedforward and the rest of the feedback.
    const bool split = fins_take_feedforward[ui] != 0;
    const double fb = std::hypot(mom_y[ui], mom_z[ui]);
    const double k_eng = split && fb > eng_auth_yz[ui] ? eng_auth_yz[ui] / fb : 1.0;
    eng_mx[ui] = eng ? (split ? mom_x[ui] : mx) : 0.0;
    eng_my[ui] = eng ? (split ? k_eng * mom_y[ui] : my) : 0.0;
    eng_mz[ui] = eng ? (split ? k_eng * mom_z[ui] : mz) : 0.0;
    if (m.landing_burn.rcs_pitch_yaw_assist && eng && phase[ui] == MissionPhase::landing_burn) {
      const double wanted = std::hypot(my, mz), cap = eng_auth_yz[ui];
      if (wanted > cap && wanted > 0.0) rcs_pitch_yaw_assist(i, my * (1.0 - cap / wanted), mz * (1.0 - cap / wanted));
    }
    if (fins && phase[ui] != MissionPhase::finished) {
      fin_mx[ui] = !eng ? mx : 0.0;
      fin_my[ui] = !eng ? my : (split ? ff_y[ui] + (1.0 - k_eng) * mom_y[ui] : 0.0);
      fin_mz[ui] = !eng ? mz : (split ? ff_z[ui] + (1.0 - k_eng) * mom_z[ui] : 0.0);
    }
  }
  engines->allocate_gimbals(cg, {eng_mx.data(), eng_my.data(), eng_mz.data()}, p_amb.data(),
                            {nullptr, nullptr, nullptr});
  if (fins && any_fins)
    fins->allocate(cg, {fin_mx.data(), fin_my.data(), fin_mz.data()}, v_air, dyn->density_kgpm3(), dyn->mach(),
                   {nullptr, nullptr, nullptr}, w_B, fins_active.data());
  if (fins) {
    for (int i = 0; i < np; ++i)
      if (!fins_active[static_cast<std::size_t>(i)])
        for (int f = 0; f < n_fins; ++f) fins->deflection_command_rad(f)[i] = 0.0;
  }
}

void MissionBatch::Impl::body_aero_lanes() {
  // The body's aerodynamic moment at the airflow each lane's GNC believes (body_aero_moment_B_nm,
  // the same bits, with the table lookups of all lanes in one batch: session 18; one at a time in
  // gnc_lane they were about 1.5 % of a campaign's CPU). The feedforward cancels its pitch/yaw part.
  body_aero_moments_B_nm(*m.vehicle().aero_table, body_ix, n, ff_on.data(), ff_mach.data(),
                         {ff_vb_x.data(), ff_vb_y.data(), ff_vb_z.data()}, ff_qbar.data(),
                         {dyn->cg_B_m(0), dyn->cg_B_m(1), dyn->cg_B_m(2)},
                         {ff_mom_x.data(), ff_mom_y.data(), ff_mom_z.data()}, ff_scratch);
  // The stiffness schedule of the lanes due (aero_stiffness_nmprad per pascal, the same bits).
  aero_stiffnesses_nmprad(*m.vehicle().aero_table, body_ix, n, stiff_due.data(), stiff_mach.data(), stiff_alpha.data(),
                          stiff_one.data(), stiff_cg_x.data(), stiffness_per_pa.data(), ff_scratch);
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (!stiff_due[ui]) continue;
    stiffness_per_pa[ui] = std::max(0.0, stiffness_per_pa[ui]);
    stiffness[ui] = stiff_qbar[ui] * stiffness_per_pa[ui];
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (!ff_set[ui]) continue;  // a finished lane keeps its last values
    ff_x[ui] = 0.0;
    ff_y[ui] = -ff_mom_y[ui];
    ff_z[ui] = -ff_mom_z[ui];
  }
}

void MissionBatch::Impl::geodesy_and_air_lanes() {
  double* __restrict px = est_temp_k.data();  // positions gathered into the outputs' arrays first
  double* __restrict py = est_pres_pa.data();
  double* __restrict pz = est_rho.data();
  for (int i = 0; i < n; ++i) {
    const Vec3& p = nav->estimate(i).p_EBcm_E_m;
    px[i] = p.x();
    py[i] = p.y();
    pz[i] = p.z();
  }
  const FastEllipsoid el = ellipsoid;
  const Us76TableView atm = us76_table().view();
  double* __restrict sl = est_sl.data();
  double* __restrict cl = est_cl.data();
  double* __restrict so = est_so.data();
  double* __restrict co = est_co.data();
  double* __restrict alt = est_alt.data();
  double* __restrict a_sound = est_a_sound.data();
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    fast_geodetic(el, px[i], py[i], pz[i], sl[i], cl[i], so[i], co[i], alt[i]);
    const double h = alt[i] < kUs76MinAltitude_m ? kUs76MinAltitude_m : (kUs76MaxAltitude_m < alt[i] ? kUs76MaxAltitude_m : alt[i]);
    double temp_k, pres_pa, rho, a;
    atm.eval(h, temp_k, pres_pa, rho, a);
    px[i] = temp_k;
    py[i] = pres_pa;
    pz[i] = rho;
    a_sound[i] = a;
  }
}

void MissionBatch::Impl::truth_altitude_lanes() {
  const FastEllipsoid el = ellipsoid;
  const double* __restrict px = x.col(kPx);
  const double* __restrict py = x.col(kPy);
  const double* __restrict pz = x.col(kPz);
  double* __restrict alt = truth_alt_m.data();
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    double sl, cl, so, co;
    fast_geodetic(el, px[i], py[i], pz[i], sl, cl, so, co, alt[i]);
  }
}

void MissionBatch::Impl::estimate_wind(double h_est) {
  // Per lane in the aerodynamic descent (engines off, fins out): the lateral specific force the
  // filter measures against the modelled body and fin forces at the forecast-relative airflow, and
  // at that airflow with the wind 1 m/s stronger toward north and toward east (finite
  // differences); the fins' model is GridFins::add_loads at their present deflections. The 2x2
  // solve gives the horizontal wind change that explains the difference; the forecast moves by
  // h_est / tau of it (at most 2 m/s per update), at every altitude (the campaign's forecast error
  // is the same at every altitude), and the aim upwind follows.
  const VehicleConfig& veh = m.vehicle();
  const double tau = m.descent.wind_estimate_tau_s;
  for (int k = 0; k < 3; ++k) {
    for (int a = 0; a < 3; ++a) std::fill(west_vair[k][a].begin(), west_vair[k][a].end(), 0.0);
  }
  std::vector<std::uint8_t>& use = west_use;
  std::fill(use.begin(), use.end(), 0);
  bool any = false;
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (phase[ui] != MissionPhase::aero_descent || !forecast_wind[ui] || !fins || fins_active[ui] == 0) continue;
    const NavEstimate& est = nav->estimate(i);
    const Vec3 p = est.p_EBcm_E_m, v = est.v_EBcm_E_mps;
    const Mat3 R_BE = est.q_EB.normalized().toRotationMatrix().transpose();
    double sl, cl, so, co, alt;
    fast_geodetic(ellipsoid, p.x(), p.y(), p.z(), sl, cl, so, co, alt);
    double temp_k, pres_pa, rho, a_sound;
    us76_table().view().eval(std::clamp(alt, kUs76MinAltitude_m, kUs76MaxAltitude_m), temp_k, pres_pa, rho, a_sound);
    const Vec3 v_air = v - ned_to_E(sl, cl, so, co, forecast_wind[ui]->at(alt));
    if (0.5 * rho * v_air.squaredNorm() < m.descent.wind_estimate_qbar_min_pa) continue;
    const Vec3 dirs[3] = {Vec3::Zero(), ned_to_E(sl, cl, so, co, Vec3::UnitX()), ned_to_E(sl, cl, so, co, Vec3::UnitY())};
    for (int k = 0; k < 3; ++k) {
      const Vec3 v_air_B = R_BE * (v_air - dirs[k]);
      for (int a = 0; a < 3; ++a) west_vair[k][a][ui] = v_air_B[a];
    }
    west_rho[ui] = rho;
    west_mach[ui] = v_air.norm() / a_sound;
    use[ui] = 1;
    any = true;
  }
  if (!any) return;
  const CgArrays cg{dyn->cg_B_m(0), dyn->cg_B_m(1), dyn->cg_B_m(2)};
  for (int k = 0; k < 3; ++k) {
    west_loads[k].zero();
    fins->add_loads({west_vair[k][0].data(), west_vair[k][1].data(), west_vair[k][2].data()}, west_rho.data(),
                    west_mach.data(), cg, west_loads[k].view());
  }
  // The body's force for each hypothesis, all lanes at once (body_aero_force_B_n's bits).
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < n; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      west_qbar[ui] = use[ui] ? 0.5 * west_rho[ui] *
                                    Vec3(west_vair[k][0][ui], west_vair[k][1][ui], west_vair[k][2][ui]).squaredNorm()
                              : 0.0;
    }
    body_aero_forces_B_n(*veh.aero_table, body_ix, n, use.data(), west_mach.data(),
                         {west_vair[k][0].data(), west_vair[k][1].data(), west_vair[k][2].data()}, west_qbar.data(),
                         {west_body[k][0].data(), west_body[k][1].data(), west_body[k][2].data()}, ff_scratch);
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    if (!use[ui]) continue;
    const NavEstimate& est = nav->estimate(i);
    const double mass_kg = x.at(kMass, i);
    Eigen::Vector2d f[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3 body(west_body[k][0][ui], west_body[k][1][ui], west_body[k][2][ui]);
      const BodyLoadsView lv = west_loads[k].view();
      f[k] = Eigen::Vector2d(body.y() + lv.force_B_n[1][ui], body.z() + lv.force_B_n[2][ui]) / mass_kg;
    }
    Eigen::Matrix2d J;
    J.col(0) = f[1] - f[0];
    J.col(1) = f[2] - f[0];
    if (!(std::fabs(J.determinant()) > 1e-6)) continue;
    const Eigen::Vector2d residual(est.f_B_mps2.y() - f[0].x(), est.f_B_mps2.z() - f[0].y());
    Eigen::Vector2d dw = J.inverse() * residual;  // [m/s] north, east
    if (!dw.allFinite()) continue;
    dw *= std::min(h_est / tau, 1.0);
    const double step = dw.norm();
    if (step > 2.0) dw *= 2.0 / step;
    for (Vec3& w : forecast_profiles[ui].v_wind_N_mps) w += Vec3(dw.x(), dw.y(), 0.0);
    rec[ui].wind_forecast_correction_N_mps += Vec3(dw.x(), dw.y(), 0.0);
    p_descent_aim_E[ui] -= m.descent.upwind_aim_s * (R_EG * Vec3(dw.x(), dw.y(), 0.0));
  }
}

void MissionBatch::Impl::pad_state_G(int i, Vec3& p_PBcm_G_m, Vec3& v_EBcm_G_mps) const {
  const std::size_t ui = static_cast<std::size_t>(i);
  const NavEstimate& est = nav->estimate(i);
  const double h_td = aim_height_m(i);
  // Horizontal position in the flat pad frame G; height above the deck from the ellipsoid (the
  // tangent plane leaves the sea surface by d^2 / 2R: 150 m at 44 km).
  p_PBcm_G_m = R_EG.transpose() * (est.p_EBcm_E_m - p_target_E);
  p_PBcm_G_m.z() = -(est_alt[ui] - m.target.alt_m) + h_td;
  v_EBcm_G_mps = R_EG.transpose() * est.v_EBcm_E_mps;
}

void MissionBatch::Impl::ignition_predictions_lanes() {
  // The lanes whose GNC will ask (aerodynamic descent below the handover height), with the inputs
  // gnc_lane will pass; a lane whose inputs differ by then (an engine failing at this step) flies
  // its own (ignition_prediction).
  for (auto& a : ign_in) a.clear();
  const LandingBurnConfig& lb = m.landing_burn;
  for (int i = 0; i < n; ++i) {
    const std::size_t ui = static_cast<std::size_t>(i);
    ign_slot[ui] = -1;
    if (phase[ui] != MissionPhase::aero_descent) continue;
    Vec3 p_G, v_G;
    pad_state_G(i, p_G, v_G);
    if (!(-p_G.z() < kIgnitionHandover_m)) continue;
    ign_slot[ui] = static_cast<int>(ign_in[0].size());
    for (int k = 0; k < 3; ++k) {
      ign_in[static_cast<std::size_t>(k)].push_back(p_G[k]);
      ign_in[static_cast<std::size_t>(3 + k)].push_back(v_G[k]);
    }
    ign_in[6].push_back(x.at(kMass, i));
    ign_in[7].push_back(engines->full_thrust_n(lb.engine, i, 101325.0));
    ign_in[8].push_back(m.vehicle().engines.engine.mass_flow_max_kgps);
  }
  const std::size_t nq = ign_in[0].size();
  if (nq == 0) return;
  for (auto* a : {&ign_throttle, &ign_time, &ign_height, &ign_speed, &ign_burn, &ign_divert}) a->resize(nq);
  ign_flags.resize(nq);
  gnc::IgnitionPredictorInput pin;
  for (int k = 0; k < 3; ++k) {
    pin.p_PBcm_G_m[static_cast<std::size_t>(k)] = ign_in[static_cast<std::size_t>(k)].data();
    pin.v_EBcm_G_mps[static_cast<std::size_t>(k)] = ign_in[static_cast<std::size_t>(3 + k)].data();
  }
  pin.mass_kg = ign_in[6].data();
  pin.thrust_max_n = ign_in[7].data();
  pin.mass_flow_max_kgps = ign_in[8].data();
  pin.n = static_cast<int>(nq);
  const gnc::IgnitionPredictorOutput pout{ign_throttle.data(), ign_time.data(),   ign_height.data(), ign_speed.data(),
                                          ign_burn.data(),     ign_divert.data(), ign_flags.data()};
  gnc::predict_ignition(ignition_trigger, pin, pout);
}

gnc::IgnitionPrediction MissionBatch::Impl::ignition_prediction(int i, const Vec3& p_PBcm_G_m, const Vec3& v_EBcm_G_mps,
                                                                double mass_kg, double thrust_max_n,
                                                                double mass_flow_max_kgps) const {
  const int slot = ign_slot[static_cast<std::size_t>(i)];
  if (slot >= 0) {
    const std::size_t q = static_cast<std::size_t>(slot);
    const double given[9] = {p_PBcm_G_m.x(), p_PBcm_G_m.y(), p_PBcm_G_m.z(), v_EBcm_G_mps.x(), v_EBcm_G_mps.y(),
                             v_EBcm_G_mps.z(), mass_kg, thrust_max_n, mass_flow_max_kgps};
    bool same = true;
    for (std::size_t k = 0; k < 9; ++k) same = same && ign_in[k][q] == given[k];
    if (same)
      return {ign_throttle[q], ign_time[q], ign_height[q], ign_speed[q], ign_burn[q], ign_divert[q], ign_flags[q]};
  }
  return gnc::predict_ignition_one(ignition_trigger, p_PBcm_G_m, v_EBcm_G_mps, mass_kg, thrust_max_n, mass_flow_max_kgps);
}

void MissionBatch::Impl::gnc_lane(int i, double t, double h_gnc) {
  const std::size_t ui = static_cast<std::size_t>(i);
  MissionPhase& ph = phase[ui];
  if (ph == MissionPhase::finished) return;
  const VehicleConfig& veh = m.vehicle();
  const NavEstimate& est = nav->estimate(i);
  const Vec3 p = est.p_EBcm_E_m, v = est.v_EBcm_E_mps;
  const Mat3 R_EB = est.q_EB.normalized().toRotationMatrix();
  const Mat3 R_BE = R_EB.transpose();
  const Vec3 w_B = est.w_IB_B_radps;
  // Geodesy and US76 at p: computed for all lanes at once by gnc() (geodesy_and_air_lanes).
  const double sl = est_sl[ui], cl = est_cl[ui], so = est_so[ui], co = est_co[ui], alt = est_alt[ui];
  const Vec3 up_E(cl * co, cl * so, sl);
  const Vec3 north_E(-sl * co, -sl * so, cl);
  const Vec3 east_E(-so, co, 0.0);
  double pres_pa = est_pres_pa[ui], rho = est_rho[ui];
  const double a_sound = est_a_sound[ui];
  if (m.environment.atmosphere == AtmosphereChoice::vacuum) rho = pres_pa = 0.0;
  const double speed = v.norm();
  const double qbar = 0.5 * rho * speed * speed;
  const double mach = speed / a_sound;
  const Vec3 v_hat = unit_or(v, up_E);
  // Velocity relative to the air the GNC believes: Earth-relative less the wind forecast after MECO
  // (descent.wind_forecast), Earth-relative without one. The body's aerodynamic force and moment
  // depend on its angle to this airflow.
  Vec3 v_air = v;
  if (forecast_wind[ui] && ph >= MissionPhase::meco_coast) {
    v_air -= ned_to_E(sl, cl, so, co, forecast_wind[ui]->at(alt));
  }
  const double airspeed = v_air.norm();
  const Vec3 air_hat = unit_or(v_air, v_hat);
  const double qbar_air = 0.5 * rho * airspeed * airspeed;
  const double mach_air = airspeed / a_sound;
  const double mass_kg = x.at(kMass, i);
  const Vec3 cg(dyn->cg_B_m(0)[i], dyn->cg_B_m(1)[i], dyn->cg_B_m(2)[i]);
  p_amb[ui] = pres_pa;
  w_x[ui] = w_B.x();
  w_y[ui] = w_B.y();
  w_z[ui] = w_B.z();
  i_xx[ui] = dyn->inertia_ref_kgm2(kIxx)[i];
  i_yy[ui] = dyn->inertia_ref_kgm2(kIyy)[i];
  i_zz[ui] = dyn->inertia_ref_kgm2(kIzz)[i];
  roll_err[ui] = 0.0;
  const double propellant_kg = mass->lox_kg()[i] + mass->rp1_kg()[i];
  // Drag estimation, engines off and descending with at least 0.05 m/s^2 of modelled drag (from
  // about 70 km: a navigation-grade accelerometer's bias is ~2.5e-4 m/s^2): first-order filter (2 s)
  // of the measured drag over the modelled drag acceleration. Held through the burns. The measured
  // drag is the specific force's component against the (forecast-relative) airflow, not its
  // magnitude: the RCS and the lift of the booster as it turns to the entry attitude add a lateral
  // 0.1-0.2 m/s^2 at 65-60 km, where the drag is 0.2-0.3 m/s^2, and with the magnitude the scale
  // rose by 20 % in the last seconds before the entry burn, which then aimed 600 m long (seed 101,
  // run 180, session 7: the aerodynamic descent took back half and the booster came down 170 m off).
  if ((ph == MissionPhase::coast || ph == MissionPhase::aero_descent) && v.dot(up_E) < 0 && t - t_phase[ui] > 2.0) {
    const double a_model = 0.5 * rho * drag_area_m2(mach_air) * airspeed * airspeed / mass_kg;
    if (a_model > 0.05) {
      const double a_drag = -(R_EB * est.f_B_mps2).dot(air_hat);
      const double ratio = clamp(a_drag / a_model, 0.5, 2.0);
      drag_scale[ui] += std::min(h_gnc / 2.0, 1.0) * (ratio - drag_scale[ui]);
    }
  }
  const double h_td = aim_height_m(i);
  Vec3 p_PBcm_G, v_G;
  pad_state_G(i, p_PBcm_G, v_G);
  const double height_m = -p_PBcm_G.z();

  // Scheduled engine failures.
  while (next_failure[ui] < failures[ui].size() && failures[ui][next_failure[ui]].t_s <= t) {
    const int e = failures[ui][next_failure[ui]].engine;
    engines->set_failed(i, e, true);
    const std::vector<int> before = entry_engines[ui];
    entry_engines[ui] = entry_engines_after_failures(i);
    std::string note = "engine " + std::to_string(e + 1);
    if (entry_engines[ui] != before) {
      note += "; entry burn on engines";
      for (int k : entry_engines[ui]) note += " " + std::to_string(k + 1);
    }
    event(i, MissionEvent::engine_failure, t, note);
    ++next_failure[ui];
  }
  if (mass->depleted()[i] > 0.5 && !out_of_propellant[ui]) {
    out_of_propellant[ui] = 1;
    rec[ui].event_notes.push_back("t = " + std::to_string(t) + " s: propellant depleted");
  }

  auto set_engines = [&](const std::vector<int>& on, double throttle) {
    for (int e = 0; e < n_engines; ++e) {
      const bool lit = std::find(on.begin(), on.end(), e) != on.end() && !out_of_propellant[ui];
      engines->ignition_command(e)[i] = lit ? 1.0 : 0.0;
      engines->throttle_command(e)[i] = throttle;
      engines->ignition_switch_after_s(e)[i] = 0.0;
    }
  };
  // Cuts the lit engines at mission time t_cut inside the coming GNC period (EngineCluster::
  // ignition_switch_after_s): a burn that ends on a planned time or on a predicted crossing does not wait
  // for the next step, which at 0.1 s steps and 4 g is up to 4 m/s of velocity.
  auto cut_engines_at = [&](double t_cut) {
    for (int e = 0; e < n_engines; ++e) {
      if (engines->ignition_command(e)[i] < 0.5) continue;
      if (t_cut > t) engines->ignition_switch_after_s(e)[i] = t_cut - t;
      else engines->ignition_command(e)[i] = 0.0;
    }
  };
  static const std::vector<int> kNone;
  const std::vector<int>& all = all_engines;

  Vec3 d_E = R_EB.col(0);  // default: hold the present thrust-axis direction
  bool rcs_hold = false;   // RCS phase-plane on all axes (no engine/fin control)
  bool rcs_roll = false;   // RCS on roll only
  use_engines_for_control[ui] = 1;
  const double t_in_phase = t - t_phase[ui];
  auto enter = [&](MissionPhase next) {
    ph = next;
    t_phase[ui] = t;
  };
  auto horizontal = [&](const Vec3& a) { return Vec3(a - a.dot(up_E) * up_E); };
  // A prediction request from the present state (see PredictRequest): `now` flies it at once.
  auto request = [&](PredictUse use, bool with_entry, bool with_landing, double stop_alt, double lit_throttle) {
    PredictRequest r;
    r.lane = i;
    r.use = use;
    r.phase = ph;
    r.s0 = PointState{p, v, mass_kg};
    r.with_entry_burn = with_entry;
    r.with_landing_burn = with_landing;
    r.stop_alt_m = stop_alt;
    r.lit_throttle = lit_throttle;
    r.t_s = t;
    return r;
  };
  // The landing point (and time of flight) every period_s: the phase's first at once, the later ones
  // at the end of this GNC pass, used from the next step (PredictRequest).
  auto update_prediction = [&](bool with_entry, double period_s) {
    if (t - last_predict_t[ui] < period_s) return;
    const bool first = last_predict_t[ui] < -1e8;  // reset to -1e9 on entering a phase
    last_predict_t[ui] = t;
    const std::size_t k = predictions.size();
    predictions.push_back(request(PredictUse::store, with_entry, true, m.target.alt_m + h_td, -1.0));
    if (first) flush_predictions(k);
  };

  const AscentConfig& asc = m.ascent;
  switch (ph) {
    case MissionPhase::prelaunch:
    case MissionPhase::vertical_rise:
    case MissionPhase::pitch_kick:
    case MissionPhase::gravity_turn: {
      if (ph == MissionPhase::prelaunch) {
        d_E = up_E;
        double thrust = 0;
        for (int e = 0; e < n_engines; ++e) thrust += engines->thrust_n(e, i, pres_pa);
        if (thrust > mass_kg * kG0) {
          active[ui] = 1;
          t_liftoff[ui] = t;
          std::ostringstream s;
          s << "thrust " << thrust / 1e3 << " kN > weight " << mass_kg * kG0 / 1e3 << " kN";
          event(i, MissionEvent::liftoff, t, s.str());
          enter(MissionPhase::vertical_rise);
        }
      } else if (ph == MissionPhase::vertical_rise) {
        d_E = up_E;
        if (t - t_liftoff[ui] >= asc.vertical_rise_s) enter(MissionPhase::pitch_kick);
      } else if (ph == MissionPhase::pitch_kick) {
        const double k = asc.pitch_kick_rad * std::min(1.0, t_in_phase / asc.pitch_kick_ramp_s);
        // The kick leans toward the ascent plane's direction here (not the local azimuth: the plane
        // is what the cross-track loop holds).
        const Vec3 az_E = unit_or(n_ascent_E.cross(up_E), east_E);
        d_E = up_E * std::cos(k) + az_E * std::sin(k);
        const double gamma = std::acos(clamp(v_hat.dot(up_E), -1.0, 1.0));
        if ((t_in_phase >= asc.pitch_kick_ramp_s && gamma >= asc.pitch_kick_rad) || t_in_phase >= asc.pitch_kick_max_s) {
          rec[ui].event_notes.push_back("t = " + std::to_string(t) + " s: gravity turn (velocity " +
                                        std::to_string(gamma * kRadToDeg) + " deg from vertical)");
          enter(MissionPhase::gravity_turn);
        }
      } else {
        d_E = v_hat;
        const std::vector<double>& ha = asc.gamma_ref_altitude_m;
        if (!ha.empty()) {
          // Flight-path-angle hold: turn the axis off the velocity in the vertical plane.
          const std::size_t k = static_cast<std::size_t>(
              std::clamp<std::ptrdiff_t>(std::upper_bound(ha.begin(), ha.end(), alt) - ha.begin() - 1, 0,
                                         static_cast<std::ptrdiff_t>(ha.size()) - 2));
          const double f = clamp((alt - ha[k]) / (ha[k + 1] - ha[k]), 0.0, 1.0);
          const double gamma_ref = asc.gamma_ref_rad[k] + f * (asc.gamma_ref_rad[k + 1] - asc.gamma_ref_rad[k]);
          const double gamma = std::asin(clamp(v_hat.dot(up_E), -1.0, 1.0));
          double aoa_max = asc.gamma_max_aoa_rad;
          if (asc.gamma_qalpha_max_parad > 0.0)
            aoa_max = std::max(aoa_max, std::min(asc.gamma_qalpha_max_parad / std::max(qbar, 1.0), asc.gamma_max_aoa_low_q_rad));
          const double delta = clamp(asc.gamma_gain * (gamma_ref - gamma), -aoa_max, aoa_max);
          const Vec3 h_dir = unit_or(horizontal(v_hat), east_E);
          d_E = (h_dir * std::cos(gamma + delta) + up_E * std::sin(gamma + delta)).normalized();
        }
      }
      // Cross-track loop: tilt the thrust axis out of its pitch plane so that the velocity turns into
      // the ascent plane. Without it the gravity turn keeps whatever heading the lateral velocity
      // has when the kick ends (a few dm/s of it are ~1 deg of heading at 4 deg from the vertical:
      // tens of km across the track at the drone ship). Second order in the cross-track distance
      // y: y'' = a_T tilt = -(y' + y / tau_p) / tau_v, critically damped for tau_p = 4 tau_v.
      if (asc.cross_track_tau_s > 0 && ph != MissionPhase::prelaunch) {
        double full_now = 0;
        for (int e = 0; e < n_engines; ++e)
          if (engines->failed(e)[i] < 0.5) full_now += engines->full_thrust_n(e, i, pres_pa);
        const double a_thrust = std::max(full_now / mass_kg, 1.0);
        const double y_m = p.dot(n_ascent_E);
        const double ydot_mps = v.dot(n_ascent_E);
        const double tilt = clamp(-(ydot_mps + y_m / asc.cross_track_position_tau_s) / (asc.cross_track_tau_s * a_thrust),
                                  -asc.cross_track_max_rad, asc.cross_track_max_rad);
        const Vec3 n_perp = unit_or(n_ascent_E - n_ascent_E.dot(d_E) * d_E, n_ascent_E);
        d_E = (d_E + n_perp * std::tan(tilt)).normalized();
      }
      // Throttle: dynamic-pressure bucket (gravity turn only) and thrust-acceleration limit.
      double full = 0;
      for (int e = 0; e < n_engines; ++e)
        if (engines->failed(e)[i] < 0.5) full += engines->full_thrust_n(e, i, pres_pa);
      double thr = 1.0;
      if (ph == MissionPhase::gravity_turn || ph == MissionPhase::pitch_kick) {
        const double q0 = asc.bucket_start_fraction * asc.qbar_limit_pa;
        const double f = clamp((qbar - q0) / (asc.qbar_limit_pa - q0), 0.0, 1.0);
        thr = 1.0 - (1.0 - asc.bucket_throttle_min) * f;
      }
      if (full > 0) thr = std::min(thr, asc.axial_accel_limit_mps2 * mass_kg / full);
      thr = clamp(thr, veh.engines.engine.throttle_min, 1.0);
      if (ph != MissionPhase::prelaunch) {
        if (!throttled_down[ui] && thr < 0.995) {
          throttled_down[ui] = 1;
          std::ostringstream s;
          s << "qbar " << qbar << " Pa";
          event(i, MissionEvent::throttle_down, t, s.str());
        } else if (throttled_down[ui] == 1 && thr >= 0.995) {
          throttled_down[ui] = 2;
          event(i, MissionEvent::throttle_up, t);
        }
      }
      set_engines(all, thr);
      // Range cutoff: predict where the booster alone would come down (coast, planned entry burn,
      // drag); MECO at the interpolated time its along-track distance past the target crosses zero.
      // Each prediction flies the whole return (about 50 us), so they are spaced by 0.4 of the
      // time to the extrapolated crossing, between 0.5 s (the last 1.25 s) and 6 s: the crossing
      // is always re-predicted well before it is reached, and the last interpolation spans 0.5 s
      // as with a fixed 0.5 s period, with about 9 predictions per ascent instead of 35 (a quarter
      // of it and at most 4 s until session 18: 12 predictions, a third of the predictor's work).
      bool range_cutoff = false;
      if (asc.meco_on_predicted_impact && ph == MissionPhase::gravity_turn && t >= asc.meco_predict_start_s) {
        if (t >= meco_planned_t[ui]) range_cutoff = true;
        if (meco_cut_now[ui]) range_cutoff = true;  // the last prediction came down past the target
        if (!range_cutoff && t >= meco_next_predict_t[ui] - 1e-9) {
          // Flown at the end of this GNC pass; apply_prediction plans the cutoff and the next one.
          PredictRequest r = request(PredictUse::range_cutoff, true, false, m.target.alt_m, -1.0);
          r.s0.mass_kg = mass_kg - (upper_attached[ui] ? m.upper_stage.mass_kg : 0.0);  // the booster alone
          const Vec3 up_T = R_EG.col(2) * -1.0;
          r.a = unit_or((p_target_E - p_launch_E) - (p_target_E - p_launch_E).dot(up_T) * up_T, east_E);
          predictions.push_back(r);
          meco_next_predict_t[ui] = std::numeric_limits<double>::infinity();  // set when applied
        }
      }
      // The planned cut-off time falls inside the coming GNC period: the engines are cut there.
      const bool range_cutoff_in_period = !range_cutoff && asc.meco_on_predicted_impact &&
                                          ph == MissionPhase::gravity_turn && std::isfinite(meco_planned_t[ui]) &&
                                          meco_planned_t[ui] < t + h_gnc - 1e-9;
      const bool other_cutoff = propellant_kg <= asc.meco_propellant_kg || t >= asc.meco_time_max_s || out_of_propellant[ui];
      if (ph != MissionPhase::prelaunch && (range_cutoff || range_cutoff_in_period || other_cutoff)) {
        const double t_cut = range_cutoff_in_period && !other_cutoff ? meco_planned_t[ui] : t;
        if (range_cutoff || range_cutoff_in_period)
          rec[ui].event_notes.push_back("t = " + std::to_string(t_cut) + " s: range cutoff (predicted impact at the target)");
        last_predict_t[ui] = -1e9;
        if (t_cut > t) cut_engines_at(t_cut);
        else set_engines(kNone, veh.engines.engine.throttle_min);
        std::ostringstream s;
        s << "propellant " << propellant_kg << " kg, speed " << speed << " m/s, altitude " << alt << " m";
        event(i, MissionEvent::meco, t_cut, s.str());
        enter(MissionPhase::meco_coast);
        t_phase[ui] = t_cut;
      }
      break;
    }
    case MissionPhase::meco_coast: {
      set_engines(kNone, veh.engines.engine.throttle_min);
      rcs_hold = true;
      if (upper_attached[ui] && t_in_phase >= m.upper_stage.separation_delay_s) {
        upper_attached[ui] = 0;
        event(i, MissionEvent::stage_separation, t);
      }
      const double t_sep = rec[ui].event_t_s[static_cast<std::size_t>(MissionEvent::stage_separation)];
      if (!upper_attached[ui] && (std::isnan(t_sep) || t - t_sep >= m.coast.flip_delay_s)) {
        event(i, MissionEvent::flip_start, t);
        enter(MissionPhase::flip);
      }
      break;
    }
    case MissionPhase::flip:
    case MissionPhase::coast: {
      set_engines(kNone, veh.engines.engine.throttle_min);
      rcs_hold = true;
      const bool to_boostback = ph == MissionPhase::flip && m.boostback.enabled;
      if (to_boostback) {
        update_prediction(true, 2.0);
        const Vec3 miss = horizontal(p_target_E - predicted_impact_E[ui]);
        d_E = unit_or(miss, unit_or(horizontal(-v), R_EB.col(0)));
      } else {
        d_E = -v_hat;
      }
      const Vec3 x_B = R_EB.col(0);
      // The pointing error ends the flip (only the flip: it was an acos per lane and step of the coast).
      const double err = ph == MissionPhase::flip ? std::acos(clamp(x_B.dot(d_E), -1.0, 1.0)) : 0.0;
      if (ph == MissionPhase::flip && err < m.coast.flip_done_error_rad && w_B.norm() < m.coast.flip_done_rate_radps) {
        std::ostringstream s;
        s << "pointing error " << err * kRadToDeg << " deg";
        event(i, MissionEvent::flip_end, t, s.str());
        if (fins) {
          fins->deploy_command()[i] = 1.0;
          event(i, MissionEvent::grid_fin_deploy, t);
        }
        if (m.boostback.enabled) {
          event(i, MissionEvent::boostback_start, t);
          last_predict_t[ui] = -1e9;
          boostback_cut_t[ui] = std::numeric_limits<double>::infinity();
          enter(MissionPhase::boostback);
        } else {
          enter(MissionPhase::coast);
        }
      }
      if (ph == MissionPhase::coast) {
        const bool descending = v.dot(up_E) < 0;
        if (descending && alt < m.entry_burn.start_altitude_m) {
          if (m.entry_burn.enabled) {
            event(i, MissionEvent::entry_burn_start, t, "altitude " + std::to_string(alt) + " m");
            last_predict_t[ui] = -1e9;
            enter(MissionPhase::entry_burn);
          } else {
            enter(MissionPhase::aero_descent);
          }
        }
      }
      break;
    }
    case MissionPhase::boostback: {
      set_engines(m.boostback.engines, m.boostback.throttle);
      // Every second: the predicted landing point (coast, entry burn, descent, landing burn), its
      // sensitivity to a horizontal velocity change (two more predictions, +1 m/s east and north:
      // the map is far from isotropic, the along-track range moves ~10x more per m/s than the
      // cross-track), the velocity change that puts it on the target (J^-1 miss) and the cutoff
      // time that change needs at the present thrust acceleration. Between solves the thrust holds
      // that direction and the engines cut at the planned time (a second of this burn moves the
      // landing point by kilometres).
      // (The first solve of the burn at once, the later ones at the end of the GNC pass: PredictRequest.)
      if (t - last_predict_t[ui] >= 1.0 - 1e-9) {
        const bool first = last_predict_t[ui] < -1e8;
        last_predict_t[ui] = t;
        PredictRequest r = request(PredictUse::boostback, true, true, m.target.alt_m + h_td, -1.0);
        r.a = unit_or(horizontal(east_E), east_E);
        r.b = unit_or(horizontal(north_E), north_E);
        r.c = up_E;
        double thrust = 0;
        for (int e : m.boostback.engines) thrust += engines->full_thrust_n(e, i, pres_pa) * m.boostback.throttle;
        r.x = std::max(thrust / mass_kg, 1.0);
        const std::size_t k = predictions.size();
        predictions.push_back(r);  // nominal, then +1 m/s east and north
        r.s0.v_E_mps = v + r.a;
        predictions.push_back(r);
        r.s0.v_E_mps = v + r.b;
        predictions.push_back(r);
        if (first) flush_predictions(k);
      }
      const Vec3 miss = horizontal(p_target_E - predicted_impact_E[ui]);
      const double miss_m = miss.norm();
      d_E = unit_or(boostback_dir_E[ui], unit_or(miss, R_EB.col(0)));
      // The engines' tail-off (run level decaying with the shutdown time constant tau) still gives
      // thrust x tau of impulse after the cut, and the cut lands on the GNC grid (half a period late
      // on average): cut that much before the planned time.
      const double cut_lead_s = veh.engines.engine.shutdown_time_constant_s + 0.5 * h_gnc;
      if (miss_m < m.boostback.cutoff_miss_m || t + cut_lead_s >= boostback_cut_t[ui] ||
          t_in_phase > m.boostback.max_duration_s) {
        set_engines(kNone, veh.engines.engine.throttle_min);
        std::ostringstream note;
        note << "predicted miss " << miss_m << " m at the last solve, " << std::max(boostback_cut_t[ui] - last_predict_t[ui], 0.0)
             << " s before this cutoff";
        event(i, MissionEvent::boostback_end, t, note.str());
        last_predict_t[ui] = -1e9;
        enter(MissionPhase::coast);
      }
      break;
    }
    case MissionPhase::entry_burn: {
      set_engines(entry_engines[ui], m.entry_burn.throttle);
      // End speed reached after the tail-off: the run level decays with the shutdown time constant
      // tau, so the burn goes on giving (thrust/mass) x tau of velocity change after the cut (12 m/s
      // for three engines: at this speed ~150 m at the ground that the descent's fins cannot take
      // back). The cut is placed inside the coming GNC period where the speed, falling at its
      // present rate (the sensed specific force and gravity along the velocity), reaches the end
      // speed plus that tail-off; cut on the GNC grid it came half a period late on average
      // (3 m/s at 0.08 s steps).
      double entry_accel = 0, entry_flow_kgps = 0;
      for (int e : entry_engines[ui]) {
        entry_accel += engines->thrust_n(e, i, pres_pa) / mass_kg;
        entry_flow_kgps += engines->mass_flow_kgps(e)[i];
      }
      const double tau_off_s = veh.engines.engine.shutdown_time_constant_s;
      const double excess_mps = speed - entry_accel * tau_off_s - m.entry_burn.end_speed_mps;
      const double speed_rate = v_hat.dot(R_EB * est.f_B_mps2 + gravitation_E(dyn->model().gravity, p));
      // The landing point is re-predicted every second over the burn's last kEntryLatePredict_s (at
      // the present deceleration), every entry_burn.early_predict_period_s before: the steering's
      // early corrections are re-made anyway, its last ones are not (session 18: the drone ship at
      // 2 s early; 2 s throughout lost 10 landings in 6000 in session 16, every second throughout
      // was 45 predictions per run, half the predictor's work).
      constexpr double kEntryLatePredict_s = 15.0;
      const double t_left_s = speed_rate < 0.0 ? excess_mps / -speed_rate : std::numeric_limits<double>::infinity();
      update_prediction(true, t_left_s > kEntryLatePredict_s ? m.entry_burn.early_predict_period_s : 1.0);
      const Vec3 miss = horizontal(p_target_E - predicted_impact_E[ui]);
      const double range = std::max(horizontal(predicted_impact_E[ui] - p).norm(), 5000.0);
      Vec3 steer = m.entry_burn.steer_gain * miss / range;
      const double smax = std::tan(m.entry_burn.steer_max_rad);
      if (steer.norm() > smax) steer *= smax / steer.norm();
      // Thrust opposite to the velocity, tilted so that the burn moves the impact point toward the target.
      d_E = unit_or(-v_hat + steer, -v_hat);
      const bool speed_cut_in_period = excess_mps >= 0.0 && speed_rate < 0.0 && excess_mps < -speed_rate * h_gnc;
      // The propellant reserve is met the same way: the cut comes the tail-off's propellant (flow x
      // tau) early, so that the burn with its tail-off ends at the reserve, where the impact
      // predictor ends it, and inside the period where the propellant, falling at the present flow,
      // reaches that. Cut at the reserve, the tail-off's 12 m/s more braking put the engine-out
      // runs' landing points 600-800 m short (seed 101, runs 211 and 1583, session 7).
      const double reserve_excess_kg = propellant_kg - entry_flow_kgps * tau_off_s - m.entry_burn.min_propellant_kg;
      const bool reserve_cut_in_period =
          reserve_excess_kg >= 0.0 && entry_flow_kgps > 0.0 && reserve_excess_kg < entry_flow_kgps * h_gnc;
      const bool other_end = excess_mps < 0.0 || t_in_phase > m.entry_burn.max_duration_s || reserve_excess_kg < 0.0;
      if (other_end || speed_cut_in_period || reserve_cut_in_period) {
        double t_cut = t + h_gnc;
        if (speed_cut_in_period) t_cut = std::min(t_cut, t + excess_mps / -speed_rate);
        if (reserve_cut_in_period) t_cut = std::min(t_cut, t + reserve_excess_kg / entry_flow_kgps);
        if (other_end) t_cut = t;
        if (t_cut > t) cut_engines_at(t_cut);
        else set_engines(kNone, veh.engines.engine.throttle_min);
        std::ostringstream s;
        s << "speed " << speed << " m/s, propellant " << propellant_kg << " kg, predicted miss " << miss.norm() << " m";
        event(i, MissionEvent::entry_burn_end, t_cut, s.str());
        last_predict_t[ui] = -1e9;
        enter(MissionPhase::aero_descent);
        t_phase[ui] = t_cut;
      }
      break;
    }
    case MissionPhase::aero_descent: {
      set_engines(kNone, veh.engines.engine.throttle_min);
      use_engines_for_control[ui] = 0;
      rcs_roll = true;
      // Lateral acceleration wanted: above the troposphere from the impact predictor, below from the
      // grid-fin descent guidance (ZEM/ZEV to the landing-burn ignition point).
      Vec3 a_cmd_E = Vec3::Zero();
      const LandingBurnConfig& lb = m.landing_burn;
      const double thrust_max = engines->full_thrust_n(lb.engine, i, 101325.0);
      const double flow_max = veh.engines.engine.mass_flow_max_kgps;
      // Steer the predicted landing point (rotating Earth, drag of body and fins with the estimated
      // drag scale and the wind forecast, no lateral force, the landing burn as a gravity turn)
      // onto the target: ZEM-only guidance a = N ZEM / t_go^2 (N = 3 is the optimal constant gain
      // for a zero terminal miss with free terminal velocity; Zarchan, Tactical and Strategic
      // Missile Guidance, 6th ed., ch. 8), re-predicted every descent.predict_period_s. The terminal
      // horizontal velocity is left free: the gravity-turn burn nulls it with the vertical.
      update_prediction(false, m.descent.predict_period_s - 1e-9);
      if (!std::isnan(predicted_tof_s[ui])) {
        const double t_go = std::max(predicted_tof_s[ui] - (t - prediction_t[ui]), m.descent.min_tgo_s);
        const Vec3 zem = horizontal(p_descent_aim_E[ui] - predicted_impact_E[ui]);
        a_cmd_E = m.descent.zem_gain * zem / (t_go * t_go);
      }
      if (height_m < kIgnitionHandover_m) {
        // Landing-burn ignition.
        const gnc::IgnitionPrediction ig = ignition_prediction(i, p_PBcm_G, v_G, mass_kg, thrust_max, flow_max);
        // The engine lights ignition_lead_s before the predicted point: now, or at that instant
        // inside the coming GNC period (EngineCluster::ignition_switch_after_s). Until session 16
        // it lit at the GNC step after the one that found the point within the lead, which made the
        // lead 1.5 steps shorter on average than the setting (0.06 s at 0.04 s steps, 0.15 s at
        // 0.1 s).
        const bool ignite = (ig.flags & gnc::ignition_flag::kIgniteNow) != 0 ||
                            (std::isfinite(ig.time_to_ignition_s) && ig.time_to_ignition_s <= lb.ignition_lead_s);
        const bool ignite_in_period = !ignite && std::isfinite(ig.time_to_ignition_s) &&
                                      ig.time_to_ignition_s - lb.ignition_lead_s < h_gnc - 1e-9;
        if ((ignite || ignite_in_period) && (ig.flags & gnc::ignition_flag::kNotDescending) == 0) {
          const double t_ign = ignite ? t : t + (ig.time_to_ignition_s - lb.ignition_lead_s);
          const EngineConfig& ec = veh.engines.engine;
          const double throttle =
              std::isfinite(ig.throttle_now) ? std::clamp(ig.throttle_now, ec.throttle_min, ec.throttle_max) : 1.0;
          set_engines(kNone, throttle);
          if (!out_of_propellant[ui]) {
            if (t_ign > t) engines->ignition_switch_after_s(lb.engine)[i] = t_ign - t;
            else engines->ignition_command(lb.engine)[i] = 1.0;
          }
          std::ostringstream s;
          s << "height " << height_m << " m, speed " << speed << " m/s, throttle if lit now " << ig.throttle_now;
          event(i, MissionEvent::landing_burn_start, t_ign, s.str());
          enter(MissionPhase::landing_burn);
          t_phase[ui] = t_ign;
        }
      }
      // Tilt to the airflow that gives the wanted lateral force, engine end leaning toward it.
      double tilt = 0;
      Vec3 lean = Vec3::Zero();
      const double a_mag = a_cmd_E.norm();
      lateral_cmd[ui] = a_mag;
      if (qbar > m.descent.qbar_min_pa && a_mag > 1e-6) {
        // Invert the lateral-force curve on its first branch: up to the angle d1 where the force
        // peaks before changing sign (~4 deg for the default vehicle), the force points to the side
        // the nose leans to (lift_area < 0: the tilted axial force outweighs the normal force and
        // the fins' trim force). Beyond the sign change a larger force exists on the engine-lean
        // side, but reaching it means swinging through the dead zone, and in flight the sign change
        // lies at 9-11 deg, about where the fins stop holding the tilt (mission_phases.md); the
        // small branch keeps the command continuous. The wanted force saturates at the peak. The
        // tilt is to the airflow the GNC believes (forecast-relative): a tilt to the Earth-relative
        // velocity is, in a 40 m/s jet at 450 m/s, 5 deg to the air, a lateral force nobody asked for.
        const double need_m2 = a_mag * mass_kg / std::max(qbar_air, 1.0);
        const bool fins_out_now = fins_active[ui] != 0;
        const int d_max = std::min(kLiftTiltDeg, static_cast<int>(m.descent.tilt_max_rad * kRadToDeg));
        const double deg = gnc::tilt_on_rising_branch_deg(
            [&](int d) { return -lift_area_m2(mach_air, d, cg.x(), fins_out_now); }, d_max, need_m2);
        tilt = deg * std::numbers::pi / 180.0;
        lean = -a_cmd_E / a_mag;  // engine end away from the wanted force: nose toward it
      }
      const Vec3 lean_h = unit_or(horizontal(lean) - horizontal(lean).dot(air_hat) * air_hat, Vec3::Zero());
      d_E = -unit_or(air_hat * std::cos(tilt) + lean_h * std::sin(tilt), air_hat);
      break;
    }
    case MissionPhase::landing_burn: {
      const LandingBurnConfig& lb = m.landing_burn;
      const double thrust_max = engines->full_thrust_n(lb.engine, i, pres_pa);
      // Aerodynamic acceleration for the law's plan: sensed, as the navigation's specific force minus
      // the thrust acceleration of the engines' model at their gimbal angles, filtered with 0.5 s
      // (a disturbance estimate: it carries the cross-wind force on the 41 m body, which the drag
      // model along the Earth-relative velocity does not); the drag model until the first sample.
      Vec3 a_ext_G = -0.5 * rho * m.descent.ballistic_drag_area_m2 * speed / mass_kg * v_G;
      if (m.landing_burn.sensed_disturbance) {
        Vec3 thrust_B = Vec3::Zero();
        for (int e = 0; e < n_engines; ++e) {
          const double te = engines->thrust_n(e, i, pres_pa);
          if (te <= 0.0) continue;
          const double th = engines->gimbal_pitch_rad(e)[i], ps = engines->gimbal_yaw_rad(e)[i];
          thrust_B += te * Vec3(std::cos(th) * std::cos(ps), -std::cos(th) * std::sin(ps), std::sin(th));
        }
        // The sensed force includes the body's and fins' lateral force at the present tilt to the
        // airflow, which the tilt re-solve below adds for the tilt it picks: take the modelled one
        // out, else it is counted twice (at 10-30 kPa the law then asks for more tilt, which makes
        // more opposing force, and saturates; the disturbance left is the crossflow the forecast
        // misses and the model's errors). The tilt is to the air-relative velocity the GNC believes
        // (Earth-relative less the wind forecast): near the ground it differs from the tilt to the
        // Earth-relative velocity by tens of degrees in a surface wind. Default campaign, 300 runs:
        // 118 -> 133 landed, half the tip-overs.
        Vec3 lift_E = Vec3::Zero();
        if (airspeed > 1.0) {
          const Vec3 flow = v_air / airspeed;
          const Vec3 engine_end = -R_EB.col(0);
          const Vec3 lean_dir = engine_end - engine_end.dot(flow) * flow;
          const double lean = lean_dir.norm();
          const double deg = std::atan2(lean, engine_end.dot(flow)) * kRadToDeg;
          if (lean > 1e-9 && deg < kLiftTiltDeg) {  // beyond the table's 30 deg: not modelled
            const int d0 = static_cast<int>(deg);
            const double f = deg - d0;
            const bool fins_out_now = fins_active[ui] != 0;
            const double area = (1.0 - f) * lift_area_m2(mach_air, d0, cg.x(), fins_out_now) +
                                f * lift_area_m2(mach_air, d0 + 1, cg.x(), fins_out_now);
            lift_E = qbar_air * area * lean_dir / lean;
          }
        }
        const Vec3 sensed_G = R_EG.transpose() * (R_EB * (est.f_B_mps2 - thrust_B / mass_kg) - lift_E / mass_kg);
        Vec3& filt = a_ext_sensed_G[ui];
        if (!filt.allFinite()) filt = a_ext_G;
        filt += std::min(h_gnc / 0.5, 1.0) * (sensed_G - filt);
        if (t_in_phase > 2.0) a_ext_G = filt;  // after the engine's start-up transient
      }
      // The throttle acts through a lag and a rate limit: plan from where the vehicle will be when
      // the command has taken effect (position advanced by the lag at the present velocity).
      const double lead_s = veh.engines.engine.throttle_time_constant_s + 0.5 * h_gnc;
      Vec3 p_plan_G = p_PBcm_G + lead_s * v_G, v_plan_G = v_G;
      if (lb.steer_percussion_point) {
        // Steer the gimbal's centre of percussion, d = I / (m L) ahead of the centre of mass on
        // the thrust axis (horizontal components; the vertical plan stays on the centre of mass):
        // a lateral loop on the centre of mass fights a right-half-plane zero at sqrt(T L / I),
        // 1.4 rad/s here. Default campaign, 300 runs: 177 -> 221 landed (seed 7: 162 -> 213).
        const double arm = cg.x() - veh.engines.p_BoGimbal_B_m[static_cast<std::size_t>(lb.engine)].x();
        const double d = gnc::percussion_distance_m(i_yy[ui], mass_kg, arm);
        const Vec3 x_E = R_EB.col(0);
        Vec3 dp_G = R_EG.transpose() * (d * x_E);
        Vec3 dv_G = R_EG.transpose() * (d * (R_EB * w_B).cross(x_E));
        dp_G.z() = 0.0;
        dv_G.z() = 0.0;
        p_plan_G += dp_G;
        v_plan_G += dv_G;
      }
      const gnc::LandingCommand cmd = gnc::landing_guidance_one(lb.guidance, p_plan_G, v_plan_G, a_ext_G, mass_kg, thrust_max);
      set_engines({lb.engine}, std::isfinite(cmd.throttle) ? cmd.throttle : 1.0);
      // Upper part of the burn (above gravity_turn_height_m): thrust against the velocity, tilted
      // to move the predicted stop point (the predictor flying this burn at the present throttle)
      // onto the target; the vertical plan keeps the throttle. The gravity turn nulls the
      // horizontal velocity with the vertical, as the descent's aim assumed, instead of asking the
      // ZEM/ZEV law for a divert at 30 kPa that the attitude loop cannot hold.
      const bool gravity_turn =
          lb.gravity_turn_height_m > 0.0 && height_m > lb.gravity_turn_height_m && std::isfinite(cmd.throttle) && speed > 1.0;
      if (gravity_turn) {
        if (t - last_predict_t[ui] >= 0.5 - 1e-9) {
          last_predict_t[ui] = t;
          predictions.push_back(request(PredictUse::store_point, false, true, m.target.alt_m + h_td, cmd.throttle));
        }
        const Vec3 miss = horizontal(p_target_E - predicted_impact_E[ui]);
        const double range = std::max(horizontal(predicted_impact_E[ui] - p).norm(), 200.0);
        Vec3 steer = lb.gravity_turn_steer_gain * miss / range;
        const double smax = std::tan(lb.gravity_turn_steer_max_rad);
        if (steer.norm() > smax) steer *= smax / steer.norm();
        d_E = unit_or(-v_hat + steer, -v_hat);
      }
      // The booster cannot hover: if it has stopped and climbs just above the deck, the engine is cut
      // and it drops (a hard landing is the honest outcome; burning on would run the tanks dry).
      const double climb = v_G.dot(Vec3(0, 0, -1));
      if (climb > 0.3 && height_m < 30.0) {
        set_engines(kNone, veh.engines.engine.throttle_min);
        if (std::isnan(rec[ui].event_t_s[static_cast<std::size_t>(MissionEvent::engine_cutoff)]))
          event(i, MissionEvent::engine_cutoff, t, "climbing " + std::to_string(climb) + " m/s above the deck");
      }
      if (cmd.u_thrust_G.allFinite() && !gravity_turn) d_E = R_EG * cmd.u_thrust_G;
      // The law plans with thrust alone; flying engine first, tilting the body to the airflow adds
      // the body's and grid fins' lateral force, which opposes the thrust's lateral component beyond
      // a few degrees (lift_area_m2) and outweighs it at the dynamic pressure of ignition. Re-solve
      // the tilt from the retrograde direction so that thrust plus aerodynamic force give the law's
      // force perpendicular to the velocity: F(th) = T sin th - qbar lift_area(th), on its rising
      // branch from 0 (the largest F there if the law asks for more).
      if (cmd.u_thrust_G.allFinite() && qbar > 100.0 && speed > 1.0) {
        const Vec3 retro = -v_hat;
        const double thrust_n = thrust_max * (std::isfinite(cmd.throttle) ? cmd.throttle : 1.0);
        const Vec3 f_perp = thrust_n * (d_E - d_E.dot(retro) * retro);
        const double need_n = f_perp.norm();
        if (need_n > 1e-3 * thrust_n) {
          const bool fins_out_now = fins_active[ui] != 0;
          const double deg = gnc::tilt_on_rising_branch_deg(
              [&](int d) {
                return thrust_n * std::sin(d * std::numbers::pi / 180.0) - qbar * lift_area_m2(mach, d, cg.x(), fins_out_now);
              },
              kLiftTiltDeg, need_n);
          const double th = deg * std::numbers::pi / 180.0;
          d_E = retro * std::cos(th) + (f_perp / need_n) * std::sin(th);
        }
      }
      rcs_roll = true;
      if (height_m < lb.legs_deploy_altitude_m &&
          std::isnan(rec[ui].event_t_s[static_cast<std::size_t>(MissionEvent::legs_deploy)]))
        event(i, MissionEvent::legs_deploy, t);
      break;
    }
    case MissionPhase::finished:
    case MissionPhase::kCount:
      break;
  }

  // Control authority: engines (gimbal) when they steer, grid fins when deployed.
  const double sin_max = gimbal_sin_max;
  double eng_yz = 0, eng_x = 0;
  for (int e = 0; e < n_engines; ++e) {
    if (engines->ignition_command(e)[i] < 0.5 || engines->failed(e)[i] > 0.5) continue;
    const double te = engines->thrust_n(e, i, pres_pa);
    const Vec3& g = veh.engines.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    eng_yz += std::max(te, 0.0) * sin_max * std::fabs(g.x() - cg.x());
    eng_x += std::max(te, 0.0) * sin_max * engine_roll_arm_m[static_cast<std::size_t>(e)];
  }
  const bool fins_out = fins_active[ui] != 0;
  const double fin_yz = fins_out ? fin_auth_yz[ui] : 0.0, fin_x = fins_out ? fin_auth_x[ui] : 0.0;
  double auth_yz = use_engines_for_control[ui] ? eng_yz + fin_yz : fin_yz;
  double auth_x = use_engines_for_control[ui] ? eng_x + fin_x : fin_x;
  eng_auth_yz[ui] = eng_yz;
  fins_take_feedforward[ui] = use_engines_for_control[ui] && fins_out ? 1 : 0;

  // Engine first in the air, the body's static stability resists any angle to the airflow: keep the
  // commanded thrust axis inside the cone around the (forecast-relative) airflow whose aerodynamic
  // moment the effectors can hold (70 % of their authority), so that the attitude loop can follow it.
  const bool cone_on = (ph == MissionPhase::aero_descent || ph == MissionPhase::landing_burn) && qbar > 500.0;
  if (!cone_on) cone_prev_deg[ui] = -1;
  if (cone_on) {
    const Vec3 retro = -air_hat;
    const double budget = 0.7 * (fin_yz + (use_engines_for_control[ui] ? eng_yz : 0.0));
    // Largest whole degree in [0, 30] whose moment fits the budget, by bisection (the moment grows
    // with the angle over this range).
    // The body's moment at 180 deg - deg total angle of attack, the crossflow along +z_B
    // (body_aero_moment_B_nm's model, from the cone table: session 18; a table lookup per step of
    // the bisection was about 1.5 % of a campaign's CPU). The body's moment only: the grid fins'
    // own restoring moment at an angle to the flow (as large as the body's at 15 deg and 10 kPa)
    // is left out on purpose. With it the cone at 600-900 m is 9-10 deg instead of 20-22 and the
    // gimbal no longer saturates there, but the runs that saturated still touch down hard, faster
    // (less divert), and no other run changes (mission_phases.md, session 5).
    const ConeMach cone_at = cone_mach_at(mach_air);
    auto fits = [&](int deg) { return cone_moment_nm(cone_at, deg, qbar_air, cg) <= budget; };
    // Warm start from the lane's previous step (the cone moves by a degree or so per step): one or
    // two evaluations narrow the bracket, two instead of five in the common case. Where the moment
    // grows with the angle this is the degree a bisection over [0, 31] finds; where it does not,
    // both find a crossing.
    int lo = 0, hi = 31;  // fits(lo) is taken as true, fits(hi) as false
    const int prev = cone_prev_deg[ui];
    if (prev >= 1 && prev <= 30) {
      if (fits(prev)) {
        lo = prev;
        if (prev == 30 || !fits(prev + 1)) hi = prev + 1;
        else lo = prev + 1;
      } else {
        hi = prev;
      }
    }
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      (fits(mid) ? lo : hi) = mid;
    }
    cone_prev_deg[ui] = lo;
    const double allowed = lo * std::numbers::pi / 180.0;
    cone_rad[ui] = allowed;
    // Outside the cone: the angle to the retrograde direction exceeds `allowed`, compared as its
    // cosine (the cosines of the whole degrees are a table; an acos per lane and step before).
    const double cos_allowed = cone_cos[static_cast<std::size_t>(lo)];
    if (clamp(d_E.normalized().dot(retro), -1.0, 1.0) < cos_allowed) {
      const Vec3 side = unit_or(d_E - d_E.dot(retro) * retro, Vec3::Zero());
      d_E = retro * cos_allowed + side * std::sin(allowed);
    }
  }
  const Vec3 d_B = R_BE * d_E;
  dir_x[ui] = d_B.x();
  dir_y[ui] = d_B.y();
  dir_z[ui] = d_B.z();
  max_yz[ui] = rcs_hold ? 0.0 : auth_yz;
  max_x[ui] = rcs_hold ? 0.0 : auth_x;
  // Aerodynamic feedforward and stiffness on the air-relative velocity the GNC believes: Earth-
  // relative, or relative to the wind forecast after MECO (descent.wind_forecast). The forecast
  // matters most in the last seconds: at 20 m/s of descent an 8 m/s surface wind is a 20 deg
  // crossflow on the 41 m body.
  {
    // (The moment itself for all lanes at once after the lanes' GNC: body_aero_lanes().)
    const Vec3 v_air_B = R_BE * v_air;
    ff_on[ui] = rcs_hold ? 0 : 1;
    ff_set[ui] = 1;
    ff_vb_x[ui] = v_air_B.x();
    ff_vb_y[ui] = v_air_B.y();
    ff_vb_z[ui] = v_air_B.z();
    ff_mach[ui] = mach_air;
    ff_qbar[ui] = qbar_air;
    // The stiffness per pascal (the table's moment slope at the Mach number, total angle of attack
    // and CG) is a gain schedule: refreshed on a 0.2 s grid of mission time (and at once when a
    // lane's airflow becomes strong enough to have one), held in between, scaled by the present
    // dynamic pressure every step. Its two table lookups per lane and step were about 2 % of a
    // campaign's CPU (session 14).
    constexpr double kStiffnessPeriod_s = 0.2;
    if (qbar_air > 100.0) {
      const bool due = std::llround(t / h_gnc) % std::max(1L, std::lround(kStiffnessPeriod_s / h_gnc)) == 0;
      if (due || !std::isfinite(stiffness_per_pa[ui])) {
        // Refreshed for all lanes due at once after the lanes' GNC (body_aero_lanes()).
        stiff_due[ui] = 1;
        stiff_alpha[ui] = std::acos(clamp((R_BE * unit_or(v_air, v_hat)).x(), -1.0, 1.0));
        stiff_mach[ui] = mach_air;
        stiff_cg_x[ui] = cg.x();
        stiff_qbar[ui] = qbar_air;
      } else {
        stiffness[ui] = qbar_air * stiffness_per_pa[ui];
      }
    } else {
      stiffness_per_pa[ui] = kNaN;
      stiffness[ui] = 0.0;
    }
  }
  if (rcs_hold) {
    rcs_phase_plane(i, d_B, false, w_B, h_gnc);
  } else if (rcs_roll || auth_x <= 0.0) {
    rcs_phase_plane(i, d_B, true, w_B, h_gnc);
  } else {
    for (int j = 0; j < rcs->n_thrusters(); ++j) rcs->command(j)[i] = 0.0;
  }
}

void MissionBatch::Impl::record_row(int i, double t) {
  TrajectoryRecorder* out = traj[static_cast<std::size_t>(i)].get();
  if (!out) return;
  const std::size_t ui = static_cast<std::size_t>(i);
  const Vec3 p_E(x.at(kPx, i), x.at(kPy, i), x.at(kPz, i));
  const Vec3 v_E(x.at(kVx, i), x.at(kVy, i), x.at(kVz, i));
  const Quat q_EB = normalized_positive(Quat(x.at(kQw, i), x.at(kQx, i), x.at(kQy, i), x.at(kQz, i)));
  const Geodetic g = geodetic_from_ecef(earth, p_E);
  const Mat3 R_EN_ = R_EN(earth, g.lat_rad, g.lon_rad);
  const Vec3 v_N = R_EN_.transpose() * v_E;
  const Mat3 R_EB = dcm_from_quat(q_EB);
  const EulerAngles e = euler_from_R_NB(R_EN_.transpose() * R_EB);
  const Vec3 v_air_B(dyn->air_velocity_B_mps(0)[i], dyn->air_velocity_B_mps(1)[i], dyn->air_velocity_B_mps(2)[i]);
  const double airspeed = v_air_B.norm();
  const double alpha = std::atan2(v_air_B.z(), v_air_B.x());
  const double beta = airspeed > 0 ? std::asin(clamp(v_air_B.y() / airspeed, -1.0, 1.0)) : 0.0;
  std::vector<double> row;
  row.reserve(out->columns().size());
  const double pamb = dyn->pressure_pa()[i];
  double thrust = 0;
  for (int k = 0; k < n_engines; ++k) thrust += std::max(0.0, engines->thrust_n(k, i, pamb));
  row.insert(row.end(), {t, g.lat_rad * kRadToDeg, g.lon_rad * kRadToDeg, g.alt_m, v_N.x(), v_N.y(), v_N.z(),
                         e.yaw_rad * kRadToDeg, e.pitch_rad * kRadToDeg, e.roll_rad * kRadToDeg, x.at(kWx, i),
                         x.at(kWy, i), x.at(kWz, i), x.at(kMass, i), dyn->mach()[i], dyn->qbar_pa()[i], p_E.x(),
                         p_E.y(), p_E.z(), v_E.x(), v_E.y(), v_E.z(), q_EB.w(), q_EB.x(), q_EB.y(), q_EB.z(),
                         alpha * kRadToDeg, beta * kRadToDeg, airspeed, static_cast<double>(phase[ui]),
                         mass->lox_kg()[i] + mass->rp1_kg()[i], mass->lox_kg()[i], mass->rp1_kg()[i],
                         rcs->propellant_kg()[i], thrust, dyn->specific_force_B_mps2(0)[i] / kG0});
  for (int k = 0; k < n_engines; ++k)
    row.push_back(engines->throttle(k)[i] * engines->run_level(k)[i] * (1.0 - engines->failed(k)[i]));
  for (int k = 0; k < n_engines; ++k) row.push_back(engines->gimbal_pitch_rad(k)[i] * kRadToDeg);
  for (int k = 0; k < n_engines; ++k) row.push_back(engines->gimbal_yaw_rad(k)[i] * kRadToDeg);
  for (int f = 0; f < n_fins; ++f) row.push_back(fins->deflection_rad(f)[i] * kRadToDeg);
  double firing = 0;
  for (int j = 0; j < rcs->n_thrusters(); ++j) firing += rcs->firing(j)[i] > 0 ? 1.0 : 0.0;
  row.push_back(firing);
  row.push_back(err_angle[ui] * kRadToDeg);
  row.push_back(std::hypot(mom_y[ui], mom_z[ui]) / 1e3);
  row.push_back(max_yz[ui] / 1e3);
  row.push_back(cone_rad[ui] * kRadToDeg);
  row.push_back(lateral_cmd[ui]);
  const Vec3 p_G = R_EG.transpose() * (p_E - p_deck_E[ui]);
  row.insert(row.end(), {p_G.x(), p_G.y(), -p_G.z()});
  const NavEstimate& est = nav->estimate(i);
  row.push_back((est.p_EBcm_E_m - p_E).norm());
  row.push_back((est.v_EBcm_E_mps - v_E).norm());
  row.push_back(attitude_error_E_rad(q_EB, est.q_EB).norm() * kRadToDeg);
  out->append(row);
}

// -------------------------------------------------------------------------------------------------
// Public interface
// -------------------------------------------------------------------------------------------------

MissionBatch::MissionBatch(const MissionConfig& mission, std::vector<LaneInputs> lanes, MissionOptions options)
    : impl_(std::make_unique<Impl>(mission, std::move(lanes), std::move(options))) {}

MissionBatch::~MissionBatch() = default;

int MissionBatch::n_lanes() const { return impl_->n; }
const MissionRecord& MissionBatch::record(int lane) const { return impl_->rec.at(static_cast<std::size_t>(lane)); }
const TrajectoryRecorder* MissionBatch::trajectory(int lane) const {
  return impl_->traj.at(static_cast<std::size_t>(lane)).get();
}
long MissionBatch::derivative_evaluations() const { return impl_->evaluations; }
std::uint64_t MissionBatch::gnss_fixes_processed(int lane) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < impl_->n, lane, impl_->n);
  if (impl_->m.navigation.mode == NavMode::perfect) return 0;
  return impl_->nav->updates_applied(lane) + impl_->nav->updates_rejected(lane);
}
double MissionBatch::cone_moment_nm(int deg, double mach, double qbar_pa, const Vec3& cg_B_m) const {
  TOUCHDOWN_CHECK(deg >= 0 && deg <= Impl::kLiftTiltDeg, deg);
  return impl_->cone_moment_nm(impl_->cone_mach_at(mach), deg, qbar_pa, cg_B_m);
}

bool MissionBatch::predict_landing_point(int lane, const Vec3& p_E_m, const Vec3& v_E_mps, double mass_kg,
                                         double stop_alt_m, Vec3& point_E_m, double& tof_s,
                                         bool with_entry_burn) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < impl_->n, lane, impl_->n);
  return impl_->predict_impact(lane, PointState{p_E_m, v_E_mps, mass_kg}, with_entry_burn, point_E_m, tof_s,
                               stop_alt_m, true);
}

std::vector<MissionBatch::LandingPointResult> MissionBatch::predict_landing_points(
    const std::vector<LandingPointQuery>& queries) const {
  std::vector<Impl::PredictRequest> req(queries.size());
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const LandingPointQuery& q = queries[k];
    TOUCHDOWN_CHECK(q.lane >= 0 && q.lane < impl_->n, q.lane, impl_->n);
    req[k].lane = q.lane;
    req[k].s0 = PointState{q.p_E_m, q.v_E_mps, q.mass_kg};
    req[k].with_entry_burn = q.with_entry_burn;
    req[k].with_landing_burn = true;
    req[k].stop_alt_m = q.stop_alt_m;
  }
  impl_->predict_impacts(req.data(), req.size());
  std::vector<LandingPointResult> out(queries.size());
  for (std::size_t k = 0; k < req.size(); ++k) {
    out[k].ok = req[k].ok;
    if (req[k].ok) {
      out[k].point_E_m = req[k].impact_E;
      out[k].tof_s = req[k].tof_s;
    }
  }
  return out;
}

void MissionBatch::run() {
  Impl& s = *impl_;
  const double h = s.m.run.step_s;
  const long gnc_every = std::max(1L, std::lround(1.0 / (s.m.control.gnc_rate_hz * h)));
  const double out_rate = s.options.output_rate_hz > 0 ? s.options.output_rate_hz : s.m.run.output_rate_hz;
  const long out_every = std::max(1L, std::lround(1.0 / (out_rate * h)));
  const long max_steps = static_cast<long>(std::ceil(s.m.limits.max_time_s / h)) + 1;
  // Step windows (MissionRunConfig): steps of `coarse` fine steps between a window's first and last
  // fine step, begun on its coarse grid; the same for every run.
  struct FineWindow {
    long from, until, coarse;
  };
  std::vector<FineWindow> windows;
  for (const StepWindow& w : s.m.run.step_windows) {
    const long coarse = std::max(1L, std::lround(w.step_s / h));
    if (coarse > 1)
      windows.push_back({static_cast<long>(std::ceil(w.from_s / h - 1e-9)), static_cast<long>(std::floor(w.until_s / h + 1e-9)), coarse});
  }
  std::size_t next_window = 0;
  // The derivative, accumulating the step's mean specific force for the IMU (stage weights 1, 2, 2,
  // 1 over 6; `stage` is reset before each step).
  int stage = 0;
  auto f = [&](double t, const StateView& xs, const StateView& dxs) {
    s.dyn->derivative(t, xs, dxs);
    static constexpr double kWeight[4] = {1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0};
    const double wgt = kWeight[stage & 3];
    const bool first = (stage & 3) == 0;
    ++stage;
    for (int a = 0; a < 3; ++a) {
      double* __restrict acc = s.imu_f_B_mps2.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(s.np);
      const double* __restrict fa = s.dyn->specific_force_B_mps2(a);
      if (first) {
#pragma omp simd
        for (int i = 0; i < s.n; ++i) acc[i] = wgt * fa[i];
      } else {
#pragma omp simd
        for (int i = 0; i < s.n; ++i) acc[i] += wgt * fa[i];
      }
    }
  };
  // First evaluation: air data for the first loads and sensor sample.
  {
    BatchState dx(s.np, kNumRigidStates);
    s.dyn->derivative(0.0, s.x.view(), dx.view());
  }
  long k = 0;  // fine steps done
  while (k < max_steps) {
    while (next_window < windows.size() && k >= windows[next_window].until) ++next_window;
    long r = 1;
    if (next_window < windows.size()) {
      const FineWindow& w = windows[next_window];
      if (k >= w.from && k % w.coarse == 0 && k + w.coarse <= w.until) r = w.coarse;
    }
    const double t = static_cast<double>(k) * h;
    const double hk = static_cast<double>(r) * h;
    // GNC and rows on the fine grid; a coarse step lands on it (a window's step is a multiple or a
    // divisor of the GNC period: validated), and the GNC period is then the longer of the two.
    if (k % gnc_every == 0) s.gnc(t, static_cast<double>(std::max(gnc_every, r)) * h);
    if (k % out_every == 0)
      for (int i = 0; i < s.n; ++i)
        if (s.phase[static_cast<std::size_t>(i)] != MissionPhase::finished) s.record_row(i, t);
    bool any = false;
    for (int i = 0; i < s.n; ++i) any = any || s.phase[static_cast<std::size_t>(i)] != MissionPhase::finished;
    if (!any) break;
    s.set_mass_properties();
    s.compute_loads(hk);
    stage = 0;
    s.rk4->step(f, t, hk, s.x.view(), s.active.data());
    s.evaluations += 4;
    s.mass->consume(s.engines->total_mass_flow_kgps(), hk);
    s.engines->advance(hk);
    if (s.fins) s.fins->advance(hk);
    k += r;
    const double t_next = static_cast<double>(k) * h;
    // A lane whose state is no longer finite stops here, before sensors and guidance see it.
    for (int i = 0; i < s.n; ++i) {
      const std::size_t ui = static_cast<std::size_t>(i);
      if (s.phase[ui] == MissionPhase::finished) continue;
      bool finite = true;
      for (int c = 0; c < kNumRigidStates; ++c) finite = finite && std::isfinite(s.x.at(c, i));
      if (!finite) s.finish(i, t_next, Outcome::numerical_failure, "the rigid-body state became non-finite");
    }
    s.sense_and_navigate(t_next, hk, static_cast<int>(r));
    {
      StateView xv = s.x.view();
      xv.n = s.n;
      lowest_tip_heights(*s.m.vehicle().landing_legs, s.m.deck, PadFrame{s.p_target_E, s.R_EG.transpose()}, xv,
                         CgArrays{s.dyn->cg_B_m(0), s.dyn->cg_B_m(1), s.dyn->cg_B_m(2)}, s.lowest_tip_m.data(), s.n);
    }
    s.truth_altitude_lanes();
    for (int i = 0; i < s.n; ++i) {
      const bool was_running = s.phase[static_cast<std::size_t>(i)] != MissionPhase::finished;
      s.check_end(i, t_next);
      if (was_running && s.phase[static_cast<std::size_t>(i)] == MissionPhase::finished) s.record_row(i, t_next);
    }
  }
  for (int i = 0; i < s.n; ++i)
    if (s.phase[static_cast<std::size_t>(i)] != MissionPhase::finished)
      s.finish(i, s.m.limits.max_time_s, Outcome::timeout, "no touchdown within the mission time limit");
}

}  // namespace touchdown::core
