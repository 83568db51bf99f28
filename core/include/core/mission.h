#pragma once
/// The lock-step mission engine: flies a batch of boosters ("lanes") from liftoff to touchdown, all
/// lanes stepped together in structure-of-arrays form (docs/design/lockstep_engine.md). One code
/// path serves `touchdown fly` (a batch of one lane, padded), the campaign runner (chunks of
/// hundreds of lanes) and `touchdown replay` (one run re-flown from its recorded inputs).
///
/// Per step of h = run.step_s, for all lanes: mass properties -> effector loads (engines, RCS, grid
/// fins) -> RK4 step of the 6-DOF rigid body -> propellant consumption and actuator dynamics ->
/// sensors and navigation -> (at the GNC rate) phase machine, guidance, control and allocation ->
/// events, contact at the leg tips and outcome checks. Finished lanes are masked (their state
/// stops changing); a lane whose state goes non-finite stops as a numerical failure without
/// disturbing the others. A lane's result depends only on its LaneInputs and the mission, never on
/// the other lanes or the batch size (every lane runs the same instructions; no cross-lane sums).
///
/// Phases and their triggers are documented in docs/gnc/mission_phases.md.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/gnss_model.h"
#include "core/grid_fins.h"
#include "core/landing_legs.h"
#include "core/imu_model.h"
#include "core/mission_config.h"
#include "core/outcome.h"
#include "core/trajectory_output.h"
#include "core/wind.h"

namespace touchdown::core {

/// Flight phase of a lane (logged as an integer column "phase"; names via to_string).
enum class MissionPhase : int {
  prelaunch = 0,   ///< engines starting, held down until thrust exceeds weight
  vertical_rise,
  pitch_kick,
  gravity_turn,
  meco_coast,      ///< engines off, waiting for stage separation
  flip,            ///< RCS slew to the burn attitude
  boostback,
  coast,           ///< RCS attitude hold (engine first) until the entry burn
  entry_burn,
  aero_descent,    ///< grid fins steer toward the target
  landing_burn,
  finished,        ///< touchdown or another end; the lane is masked
  kCount
};
const char* to_string(MissionPhase phase);

/// Mission events (each happens at most once per lane; times NaN when it did not happen).
enum class MissionEvent : int {
  liftoff = 0, throttle_down, throttle_up, meco, stage_separation, flip_start, flip_end, boostback_start,
  boostback_end, grid_fin_deploy, entry_burn_start, entry_burn_end, landing_burn_start, legs_deploy,
  touchdown, engine_cutoff, engine_failure, kCount
};
inline constexpr int kNumMissionEvents = static_cast<int>(MissionEvent::kCount);
const char* to_string(MissionEvent event);

/// What may differ between the runs of a campaign (dispersions). Default-constructed = nominal.
/// Every field is a pure input: a run is reproduced exactly from (mission, LaneInputs).
struct LaneInputs {
  std::uint64_t run_index = 0;  ///< key of the run's sensor noise streams
  static constexpr int kMaxEngines = 9;
  std::array<double, kMaxEngines> engine_flow_scale{1, 1, 1, 1, 1, 1, 1, 1, 1};      ///< thrust/flow scale per engine
  std::array<double, kMaxEngines> engine_isp_scale{1, 1, 1, 1, 1, 1, 1, 1, 1};       ///< exhaust velocity scale
  std::array<double, kMaxEngines> engine_misalignment_pitch_rad{};                   ///< [rad] thrust misalignment
  std::array<double, kMaxEngines> engine_misalignment_yaw_rad{};                     ///< [rad]
  /// [rad] gimbal actuator null offset (bias) per engine, added to the command before the gimbal
  /// limit (EngineCluster), separate from the thrust misalignment
  std::array<double, kMaxEngines> engine_gimbal_bias_pitch_rad{};
  std::array<double, kMaxEngines> engine_gimbal_bias_yaw_rad{};                      ///< [rad]
  double throttle_lag_scale = 1;   ///< throttle actuator time constant / nominal (every engine)
  double gimbal_lag_scale = 1;     ///< gimbal actuator time constant / nominal (every engine)
  double grid_fin_lag_scale = 1;   ///< grid-fin actuator time constant / nominal (every fin)
  double dry_mass_delta_kg = 0;       ///< [kg] added at the dry CG
  double propellant_load_scale = 1;   ///< LOX and RP-1 loads scaled
  double cg_offset_y_m = 0, cg_offset_z_m = 0;  ///< [m] lateral CG offset
  double inertia_scale = 1;           ///< all inertia tensor elements
  double ca_scale = 1, cn_scale = 1, density_scale = 1;
  double cm_scale = 1;        ///< static pitch/yaw moment coefficients (on top of cn_scale)
  double grid_fin_scale = 1;  ///< grid-fin force coefficients
  bool has_wind = false;
  WindProfile wind;                   ///< this run's wind (when has_wind)
  /// [m/s] NED error of the day-of-launch wind forecast the GNC flies with
  /// (DescentConfig::wind_forecast): added to the flown profile at every altitude.
  Eigen::Vector3d wind_forecast_error_N_mps = Eigen::Vector3d::Zero();
  double target_offset_north_m = 0, target_offset_east_m = 0;  ///< [m] true target (deck) offset from the nominal
  std::vector<EngineFailure> failures;       ///< in addition to the mission's
  std::vector<GnssDropout> gnss_dropouts;    ///< in addition to the mission's
  /// Sensor errors and noise: null = the mission's default deterministic source keyed by run_index.
  std::shared_ptr<const NormalSource> noise;
};

/// Result of one run.
struct MissionRecord {
  Outcome outcome = Outcome::in_flight;
  std::string reason;                 ///< one sentence: why this outcome
  bool touched_down = false;
  TouchdownAssessment touchdown;      ///< at first leg contact (valid when touched_down)
  double touchdown_north_m = std::numeric_limits<double>::quiet_NaN();  ///< footprint centre in the target frame
  double touchdown_east_m = std::numeric_limits<double>::quiet_NaN();
  double t_end_s = 0;
  double propellant_left_kg = 0;      ///< LOX + RP-1 at the end
  double rcs_gas_left_kg = 0;
  double max_qbar_pa = 0, t_max_qbar_s = 0;  ///< whole flight (the descent's peak is usually higher)
  double max_qbar_ascent_pa = 0, t_max_qbar_ascent_s = 0;  ///< ascent "max-Q" (before MECO)
  double max_axial_g = 0, t_max_axial_g_s = 0;
  double nav_error_at_touchdown_m = std::numeric_limits<double>::quiet_NaN();  ///< |p_est - p_true| at the end
  /// [m/s] NED: what the in-flight wind estimate (descent.wind_estimate_tau_s) added to the lane's
  /// wind forecast; zero without it. Against a forecast error e it tends to -e.
  Eigen::Vector3d wind_forecast_correction_N_mps = Eigen::Vector3d::Zero();
  std::array<double, kNumMissionEvents> event_t_s;  ///< NaN where the event did not happen
  std::vector<std::string> event_notes;             ///< human-readable log (phase triggers with values)
  MissionRecord() { event_t_s.fill(std::numeric_limits<double>::quiet_NaN()); }
};

/// Options of a batch.
struct MissionOptions {
  /// Record a trajectory for these lanes (true) at `output_rate_hz` (0: the mission's run.output_rate_hz).
  std::vector<bool> record_trajectory;
  double output_rate_hz = 0;
};

/// The lock-step engine over a batch of lanes.
class MissionBatch {
 public:
  /// Prepares `lanes.size()` lanes (>= 1) of `mission`. Throws InputError for inputs the
  /// mission cannot fly (e.g. an engine index out of range).
  MissionBatch(const MissionConfig& mission, std::vector<LaneInputs> lanes, MissionOptions options = {});
  ~MissionBatch();
  MissionBatch(const MissionBatch&) = delete;
  MissionBatch& operator=(const MissionBatch&) = delete;

  /// Flies every lane to its end (outcome set for all).
  void run();
  int n_lanes() const;
  const MissionRecord& record(int lane) const;
  /// Trajectory of a lane recorded with options.record_trajectory (nullptr otherwise).
  const TrajectoryRecorder* trajectory(int lane) const;
  /// Derivative evaluations per lane so far (RK4: 4 per step), for benchmarks.
  long derivative_evaluations() const;
  /// GNSS fixes lane `lane`'s filter has processed so far (applied or gated; none with perfect
  /// navigation), for tests and diagnostics.
  std::uint64_t gnss_fixes_processed(int lane) const;
  /// [N m] The holdable cone's model of the body's aerodynamic moment about the CG `cg_B_m`
  /// (magnitude): the vehicle table at 180 deg - `deg` (whole degrees in [0, 30]) total angle of
  /// attack, Mach `mach`, dynamic pressure `qbar_pa`, from a table of the coefficients at whole
  /// degrees on the aero table's Mach breakpoints (body_aero_moment_B_nm to rounding). For tests.
  double cone_moment_nm(int deg, double mach, double qbar_pa, const Vec3& cg_B_m) const;
  /// The GNC's landing-point prediction for lane `lane` from the point-mass state (ECEF position
  /// p_E_m [m], velocity v_E_mps [m/s], mass [kg]) with the lane's current estimates (drag scale,
  /// wind forecast, landing engine): the coast and drag, the landing burn lit when stopping at the
  /// predictor's planned throttle needs all of it, ending where it stops or at `stop_alt_m` [m]
  /// above the ellipsoid (docs/gnc/mission_phases.md, "Descent guidance"). The grid-fin descent
  /// aims with it; with `with_entry_burn`, the planned entry burn as well where it lies ahead (as
  /// the entry burn steers with it). Returns false if it finds no end within its 4000 steps. For
  /// tests and diagnostics; it changes nothing.
  bool predict_landing_point(int lane, const Vec3& p_E_m, const Vec3& v_E_mps, double mass_kg, double stop_alt_m,
                             Vec3& point_E_m, double& tof_s, bool with_entry_burn = false) const;
  /// One query of predict_landing_points: its arguments as predict_landing_point's.
  struct LandingPointQuery {
    int lane = 0;
    Vec3 p_E_m = Vec3::Zero(), v_E_mps = Vec3::Zero();
    double mass_kg = 0, stop_alt_m = 0;
    bool with_entry_burn = false;
  };
  struct LandingPointResult {
    bool ok = false;  ///< predict_landing_point's return value
    Vec3 point_E_m = Vec3::Zero();
    double tof_s = 0;
  };
  /// predict_landing_point for many queries, flown together as the GNC flies the predictions
  /// its lanes ask for in one step (vectorised over the queries); each result is the one its query
  /// gives alone, bit for bit. For tests and diagnostics; it changes nothing.
  std::vector<LandingPointResult> predict_landing_points(const std::vector<LandingPointQuery>& queries) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Trajectory columns of a mission flight (the flight columns plus phase, per-engine throttle,
/// gimbal, propellant, navigation error, grid fins, RCS).
std::vector<ColumnSpec> mission_columns(int n_engines, int n_fins);

}  // namespace touchdown::core
