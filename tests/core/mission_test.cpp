// The mission engine: mission files, the phase sequence of the reference missions with its logged
// triggers, the timeline, engine-out, lane independence (a lane's record does not depend on the
// batch it flies in) and the outputs every flight must have.
#include "core/mission.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/error.h"
#include "core/body_aero.h"
#include "core/earth.h"
#include "core/frames.h"
#include "core/wind.h"

namespace touchdown::core {
namespace {

std::filesystem::path source(const char* relative) { return std::filesystem::path(TOUCHDOWN_SOURCE_DIR) / relative; }

double event_time(const MissionRecord& r, MissionEvent e) { return r.event_t_s[static_cast<std::size_t>(e)]; }

/// Values of the trajectory column `name` (throws std::out_of_range if the recorder has none).
const std::vector<double>& column_named(const TrajectoryRecorder& tr, const std::string& name) {
  const auto& c = tr.columns();
  const auto it = std::find_if(c.begin(), c.end(), [&](const ColumnSpec& s) { return s.name == name; });
  if (it == c.end()) throw std::out_of_range("no trajectory column " + name);
  return tr.column(static_cast<std::size_t>(it - c.begin()));
}

/// One lane of `mission` with inputs `lane`, flown with its trajectory recorded.
std::unique_ptr<MissionBatch> fly_recorded(const MissionConfig& mission, const LaneInputs& lane = LaneInputs{}) {
  MissionOptions options;
  options.record_trajectory = {true};
  auto batch = std::make_unique<MissionBatch>(mission, std::vector<LaneInputs>{lane}, options);
  batch->run();
  return batch;
}

/// One lane of `mission` flown in a steady wind (NED components in m/s, the same at every
/// altitude), its trajectory recorded.
std::unique_ptr<MissionBatch> fly_in_steady_wind(const MissionConfig& mission, const Eigen::Vector3d& wind_N_mps) {
  LaneInputs windy;
  windy.has_wind = true;
  windy.wind = WindProfile::steady(wind_N_mps);
  return fly_recorded(mission, windy);
}

/// Index of the first trajectory sample in phase `ph` (the sample count if there is none).
std::size_t first_sample_in(const TrajectoryRecorder& tr, MissionPhase ph) {
  const std::vector<double>& phase = column_named(tr, "phase");
  return static_cast<std::size_t>(std::find(phase.begin(), phase.end(), static_cast<double>(ph)) - phase.begin());
}

OutcomeCriteria m_limits() { return load_mission(source("data/missions/asds.toml")).limits; }

/// The nominal drone-ship mission, flown once for all tests of this file (about a second).
const MissionRecord& nominal_asds() {
  static const MissionRecord record = [] {
    const MissionConfig m = load_mission(source("data/missions/asds.toml"));
    MissionBatch batch(m, {LaneInputs{}});
    batch.run();
    return batch.record(0);
  }();
  return record;
}

// Issue 4's targets for a nominal flight: landed, miss <= 2 m, vertical <= 1.5 m/s, horizontal
// <= 0.5 m/s, tilt <= 2 deg, rate <= 2 deg/s.
void expect_issue4_landing(const MissionRecord& r) {
  EXPECT_EQ(r.outcome, Outcome::landed) << r.reason;
  EXPECT_LE(r.touchdown.miss_m, 2.0);
  EXPECT_LE(r.touchdown.v_vertical_mps, 1.5);
  EXPECT_LE(r.touchdown.v_horizontal_mps, 0.5);
  EXPECT_LE(r.touchdown.tilt_deg, 2.0);
  EXPECT_LE(r.touchdown.rate_dps, 2.0);
}

TEST(MissionConfig, ReferenceMissionsParse) {
  const MissionConfig asds = load_mission(source("data/missions/asds.toml"));
  EXPECT_EQ(asds.name, "asds");
  EXPECT_FALSE(asds.boostback.enabled);
  EXPECT_EQ(asds.deck.shape, DeckShape::rectangle);
  EXPECT_TRUE(asds.upper_stage.present);
  ASSERT_TRUE(asds.vehicle().landing_legs);
  ASSERT_TRUE(asds.vehicle().grid_fins);
  const MissionConfig rtls = load_mission(source("data/missions/rtls.toml"));
  EXPECT_TRUE(rtls.boostback.enabled);
  EXPECT_EQ(rtls.deck.shape, DeckShape::circle);
  EXPECT_NEAR(rtls.target.lat_rad * 180.0 / 3.14159265358979323846, 28.4858, 1e-9);  // LZ-1
}

TEST(MissionConfig, UpwindAimIsRangeCheckedAndNeedsTheWindForecast) {
  // Session 11: the descent may aim upwind of the target by the forecast surface wind; without a
  // forecast there is nothing to aim by, which is an error rather than a silently ignored key.
  EXPECT_DOUBLE_EQ(load_mission(source("data/missions/asds.toml")).descent.upwind_aim_s, 0.5);
  const std::string vehicle = (source("data/vehicles/booster.toml")).string();
  const std::string head = "name = \"bad\"\nvehicle = \"" + vehicle +
                           "\"\n[launch]\nlat_deg = 28.0\nlon_deg = -80.0\n[target]\nlat_deg = 28.0\nlon_deg = -79.0\n";
  auto error_of = [&](const std::string& descent) -> std::string {
    try {
      (void)parse_mission(head + "[descent]\n" + descent, "aim.toml", source("data/missions"));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string no_forecast = error_of("upwind_aim_s = 0.5\n");
  EXPECT_NE(no_forecast.find("aim.toml:10:16: descent.upwind_aim_s"), std::string::npos) << no_forecast;
  EXPECT_NE(no_forecast.find("needs descent.wind_forecast = true"), std::string::npos) << no_forecast;
  const std::string too_far = error_of("wind_forecast = true\nupwind_aim_s = 11.0\n");
  EXPECT_NE(too_far.find("descent.upwind_aim_s"), std::string::npos) << too_far;
  EXPECT_NE(too_far.find("in [-10, 10] s"), std::string::npos) << too_far;
  EXPECT_EQ(error_of("wind_forecast = true\nupwind_aim_s = 0.5\n"), "");
  // The same for the in-flight wind estimate, which corrects the forecast.
  const std::string no_forecast_estimate = error_of("wind_estimate_tau_s = 2.0\n");
  EXPECT_NE(no_forecast_estimate.find("descent.wind_estimate_tau_s"), std::string::npos) << no_forecast_estimate;
  EXPECT_NE(no_forecast_estimate.find("needs descent.wind_forecast = true"), std::string::npos) << no_forecast_estimate;
  const std::string negative = error_of("wind_forecast = true\nwind_estimate_tau_s = -1.0\n");
  EXPECT_NE(negative.find(">= 0 s"), std::string::npos) << negative;
  const std::string no_q = error_of("wind_forecast = true\nwind_estimate_qbar_min_pa = 0.0\n");
  EXPECT_NE(no_q.find("descent.wind_estimate_qbar_min_pa"), std::string::npos) << no_q;
  EXPECT_EQ(error_of("wind_forecast = true\nwind_estimate_tau_s = 2.0\n"), "");
}

TEST(MissionConfig, BadValuesAreReportedWithLocationKeyAndExpectation) {
  const std::string vehicle = (source("data/vehicles/booster.toml")).string();
  const std::string text = "name = \"bad\"\nvehicle = \"" + vehicle +
                           "\"\n[launch]\nlat_deg = 95.0\nlon_deg = -80.0\n[target]\nlat_deg = 28.0\nlon_deg = -80.0\n"
                           "[ascent]\nqbar_limit_pa = -5.0\nmeco_propellant_kg = 1e4\nbogus_key = 1\ncross_track_max_deg = 12.0\n"
                           "gamma_qalpha_max_kpa_deg = -90.0\ngamma_max_aoa_low_q_deg = 20.0\n"
                           "[coast]\nbraking_fraction = 1.5\n[entry_burn]\nengines = [1, 12]\nearly_predict_period_s = 0.5\n[descent]\nzem_gain = -1.0\nwind_forecast = \"yes\"\npredict_period_s = 0.0\npredictor_high_step_s = -6.0\n"
                           "[landing_burn]\nsensed_disturbance = 1\ngravity_turn_height_m = -10.0\nschedule_bounds_divert_only = 0\n"
                           "steer_percussion_point = \"yes\"\nrcs_pitch_yaw_assist = 2\ndivert_efficiency = 1.5\nlateral_brake_mps2 = -4.0\nlateral_brake_lag_s = -1.0\nglide_slope_deg = -1.0\n"
                           "[navigation]\ngnss_gate_reset_fixes = 2.5\ngnss_rate_before_entry_hz = 3.0\ngnss_rate_before_landing_burn_hz = 4.0\n[control]\nbraking_fraction = 1.5\n"
                           "[run]\n[[run.step_windows]]\nfrom_s = 200.0\nuntil_s = 100.0\nstep_s = 0.03\n"
                           "[[run.step_windows]]\nfrom_s = 50.0\nuntil_s = 300.0\nstep_s = 0.04\n"
                           "[[run.step_windows]]\nfrom_s = 400.0\n[[run.step_windows]]\nfrom_s = 500.0\nuntil_s = 600.0\nstep_s = 1.5\n"
                           "[[failures]]\nengine = 3\n";
  try {
    (void)parse_mission(text, "bad.toml", source("data/missions"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.toml:4:11: launch.lat_deg"), std::string::npos) << what;
    EXPECT_NE(what.find("ascent.qbar_limit_pa"), std::string::npos) << what;
    EXPECT_NE(what.find("> 0 Pa"), std::string::npos) << what;
    EXPECT_NE(what.find("bogus_key"), std::string::npos) << what;
    EXPECT_NE(what.find("entry_burn.engines"), std::string::npos) << what;
    EXPECT_NE(what.find("failures[0].t_s"), std::string::npos) << what;
    // Keys added in session 3: ranges and booleans are checked like the others.
    EXPECT_NE(what.find("ascent.cross_track_max_deg"), std::string::npos) << what;
    EXPECT_NE(what.find("in [0, 10] deg"), std::string::npos) << what;
    EXPECT_NE(what.find("descent.zem_gain"), std::string::npos) << what;
    EXPECT_NE(what.find("descent.wind_forecast"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.sensed_disturbance"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.gravity_turn_height_m"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.schedule_bounds_divert_only"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.steer_percussion_point"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.rcs_pitch_yaw_assist"), std::string::npos) << what;  // session 10
    EXPECT_NE(what.find("landing_burn.divert_efficiency"), std::string::npos) << what;  // session 11
    // Session 6: the ascent's load bound, the landing law's braking budget and the optional cone.
    EXPECT_NE(what.find("ascent.gamma_qalpha_max_kpa_deg"), std::string::npos) << what;
    EXPECT_NE(what.find(">= 0 kPa deg (0: off)"), std::string::npos) << what;
    EXPECT_NE(what.find("ascent.gamma_max_aoa_low_q_deg"), std::string::npos) << what;
    EXPECT_NE(what.find("in [0, 15] deg"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.lateral_brake_mps2"), std::string::npos) << what;
    EXPECT_NE(what.find(">= 0 m/s^2 (0: off)"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.lateral_brake_lag_s"), std::string::npos) << what;
    EXPECT_NE(what.find("landing_burn.glide_slope_deg"), std::string::npos) << what;
    EXPECT_NE(what.find("descent.predict_period_s"), std::string::npos) << what;  // session 14
    EXPECT_NE(what.find("descent.predictor_high_step_s"), std::string::npos) << what;  // session 18
    EXPECT_NE(what.find("entry_burn.early_predict_period_s"), std::string::npos) << what;
    EXPECT_NE(what.find("in [1, 5] s"), std::string::npos) << what;
    EXPECT_NE(what.find("in [0, 20] s (0: off)"), std::string::npos) << what;
    // Session 13: the RCS phase plane's braking curve takes a fraction of the authority.
    EXPECT_NE(what.find("coast.braking_fraction"), std::string::npos) << what;
    // Session 7: the navigation gate's lock-out recovery counts whole fixes.
    EXPECT_NE(what.find("navigation.gnss_gate_reset_fixes"), std::string::npos) << what;
    EXPECT_NE(what.find("an integer in [0, 1000000]"), std::string::npos) << what;
    // Session 15: the filter's fix rate before the entry burn takes whole fixes of the receiver's 10 Hz.
    EXPECT_NE(what.find("navigation.gnss_rate_before_entry_hz"), std::string::npos) << what;
    EXPECT_NE(what.find("must divide the receiver's rate"), std::string::npos) << what;
    EXPECT_NE(what.find("navigation.gnss_rate_before_landing_burn_hz"), std::string::npos) << what;  // session 22
    // Session 8: the attitude loop's braking curve takes a fraction of the authority.
    EXPECT_NE(what.find("control.braking_fraction"), std::string::npos) << what;
    EXPECT_NE(what.find("in [0, 1] (0: off)"), std::string::npos) << what;
    // Step windows: a step must fit the GNC period (0.03 s against 0.02 s), a window must end after
    // it starts, windows must not overlap, and every window names all three keys.
    EXPECT_NE(what.find("run.step_windows[0].step_s"), std::string::npos) << what;
    EXPECT_NE(what.find("multiple or a divisor of the GNC period"), std::string::npos) << what;
    EXPECT_NE(what.find("run.step_windows[0].until_s"), std::string::npos) << what;
    EXPECT_NE(what.find("run.step_windows[1].from_s"), std::string::npos) << what;
    EXPECT_NE(what.find("not overlapping"), std::string::npos) << what;
    EXPECT_NE(what.find("run.step_windows[2].until_s: missing required key"), std::string::npos) << what;
    // A window's step is at most 1 s (the navigation filter's largest step; 0.2 s until session 20).
    EXPECT_NE(what.find("run.step_windows[3].step_s"), std::string::npos) << what;
    EXPECT_NE(what.find("in (0, 1] s"), std::string::npos) << what;
  }
}

TEST(Mission, TheLandingPointPredictionMovesSmoothlyWithTheStartState) {
  // A descent 12 km above the deck at 300 m/s down and 25 m/s east, predicted from start points
  // 0.05 s apart along the velocity over 4 s (two 2 s predictor steps). The landing burn's
  // ignition is interpolated between the predictor's steps, so the predicted landing point moves
  // smoothly (second differences of 2 cm when written); with the ignition on the step grid it
  // jumped by a metre as the grid slid past the ignition. And it agrees with a 0.25 s predictor
  // to within a metre (0.5 m when written).
  const MissionConfig m2 = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(m2.descent.predictor_step_s, 2.0);
  MissionConfig m_fine = m2;
  m_fine.descent.predictor_step_s = 0.25;
  const MissionBatch coarse(m2, {LaneInputs{}}), fine(m_fine, {LaneInputs{}});
  const EarthModel earth;
  const Vec3 p_target = ecef_from_geodetic(earth, {m2.target.lat_rad, m2.target.lon_rad, m2.target.alt_m});
  const Mat3 R_EN_t = R_EN(earth, m2.target.lat_rad, m2.target.lon_rad);
  const Vec3 v0 = R_EN_t * Vec3(0.0, 25.0, 300.0);  // NED: east and down
  const Vec3 p0 = ecef_from_geodetic(earth, {m2.target.lat_rad, m2.target.lon_rad, m2.target.alt_m + 12000.0});
  const double mass_kg = 30000.0, stop_alt_m = m2.target.alt_m + 10.0;
  std::vector<Vec3> points;
  double worst_vs_fine_m = 0.0;
  for (int k = 0; k <= 80; ++k) {
    const Vec3 p = p0 + (0.05 * k) * v0;
    Vec3 a, b;
    double tof_a = 0, tof_b = 0;
    ASSERT_TRUE(coarse.predict_landing_point(0, p, v0, mass_kg, stop_alt_m, a, tof_a)) << k;
    ASSERT_TRUE(fine.predict_landing_point(0, p, v0, mass_kg, stop_alt_m, b, tof_b)) << k;
    worst_vs_fine_m = std::max(worst_vs_fine_m, (a - b).norm());
    points.push_back(R_EN_t.transpose() * (a - p_target));
  }
  // Consecutive start points move the landing point by about 25 m/s x 0.05 s east (the start
  // moves east with the velocity); its second difference is the non-smooth part.
  double worst_second_difference_m = 0.0;
  for (std::size_t k = 1; k + 1 < points.size(); ++k)
    worst_second_difference_m = std::max(worst_second_difference_m, (points[k + 1] - 2.0 * points[k] + points[k - 1]).norm());
  EXPECT_LT(worst_second_difference_m, 0.05);
  EXPECT_LT(worst_vs_fine_m, 1.0);
}

TEST(Mission, TheImpactPredictorsCoarseStepsStayCloseToAFineReference) {
  // Predictions from the coast before the entry burn (the range cutoff and the entry burn's
  // steering predict with the burn ahead; the descent without it): start points 120 km to 70 km
  // above the deck, falling at 900-1350 m/s with 1100 m/s toward the east, 65 t. Against the
  // midpoint rule at 0.1 s, with the drone ship's steps (midpoint rule at 2 s, the classical RK4 at
  // 6 s more than 12 km above the stop altitude: descent.predictor_high_step_s) and with the
  // midpoint rule at 2 s alone:
  // - with the burn ahead, both within 2.5 m (when written 0.6-2.0 m). The step before the burn is
  //   cut to reach the burn's start altitude falling under the present vertical acceleration. Cut
  //   at the step start's sink rate (until session 18), gravity carried the step's end and the
  //   burn's start 0.5 g h^2 lower: 29 m from 120 km with the 6 s steps, 7.3 m with the 2 s steps
  //   (and 3.1-3.3 m from 100 km);
  // - without it, both within 7 m (0.5-5.6 m with the RK4, 4.2-4.7 m without: most of it is made
  //   below 12 km, where both take the midpoint rule).
  const MissionConfig drone_ship = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(drone_ship.descent.predictor_step_s, 2.0);
  ASSERT_EQ(drone_ship.descent.predictor_high_step_s, 6.0);
  MissionConfig mid_only = drone_ship, fine = drone_ship;
  mid_only.descent.predictor_high_step_s = 0.0;
  fine.descent.predictor_step_s = 0.1;
  fine.descent.predictor_high_step_s = 0.0;
  const MissionBatch with_rk4(drone_ship, {LaneInputs{}}), midpoint(mid_only, {LaneInputs{}}),
      reference(fine, {LaneInputs{}});
  const EarthModel earth;
  const Mat3 R_EN_t = R_EN(earth, drone_ship.target.lat_rad, drone_ship.target.lon_rad);
  const double stop_alt_m = drone_ship.target.alt_m + 10.0, mass_kg = 65000.0;
  const std::pair<double, double> starts[] = {{120000.0, 900.0}, {100000.0, 1100.0}, {85000.0, 1250.0}, {70000.0, 1350.0}};
  for (const auto& [height_m, sink_mps] : starts) {
    const Vec3 p = ecef_from_geodetic(
        earth, {drone_ship.target.lat_rad, drone_ship.target.lon_rad - 0.02, drone_ship.target.alt_m + height_m});
    const Vec3 v = R_EN_t * Vec3(0.0, 1100.0, sink_mps);  // NED
    for (const bool with_entry_burn : {true, false}) {
      Vec3 a, b, r;
      double tof_a = 0, tof_b = 0, tof_r = 0;
      ASSERT_TRUE(with_rk4.predict_landing_point(0, p, v, mass_kg, stop_alt_m, a, tof_a, with_entry_burn)) << height_m;
      ASSERT_TRUE(midpoint.predict_landing_point(0, p, v, mass_kg, stop_alt_m, b, tof_b, with_entry_burn)) << height_m;
      ASSERT_TRUE(reference.predict_landing_point(0, p, v, mass_kg, stop_alt_m, r, tof_r, with_entry_burn)) << height_m;
      ASSERT_GT(tof_r, 50.0) << height_m;  // it flew the descent (and the burn) to the deck
      const double rk4_m = (a - r).norm(), mid_m = (b - r).norm();
      if (with_entry_burn) {
        EXPECT_LT(rk4_m, 2.5) << height_m;
        EXPECT_LT(mid_m, 2.5) << height_m;
      } else {
        EXPECT_LT(rk4_m, 7.0) << height_m;
        EXPECT_LT(mid_m, 7.0) << height_m;
      }
    }
  }
}

TEST(Mission, PredictionsFlownTogetherGiveEachTheResultItGivesAlone) {
  // The GNC flies the landing-point predictions its lanes ask for in a step together, one
  // environment evaluation per waiting point in vectorised loops over the predictions (session
  // 21). Each prediction must still give what it gives alone, bit for bit, whatever flies with it
  // and in whatever order: predictions with and without the entry burn ahead from 120-70 km, a
  // ladder of descents from 12 km (the landing burn's trigger interpolated between steps), and one
  // that never comes down (from 1000 km at 12 km/s up, above the escape speed there: no end within
  // the 4000 steps), on three lanes.
  const MissionConfig m = load_mission(source("data/missions/asds.toml"));
  const MissionBatch batch(m, {LaneInputs{}, LaneInputs{}, LaneInputs{}});
  const EarthModel earth;
  const Mat3 R_EN_t = R_EN(earth, m.target.lat_rad, m.target.lon_rad);
  const double stop_alt_m = m.target.alt_m + 10.0;
  std::vector<MissionBatch::LandingPointQuery> queries;
  const std::pair<double, double> starts[] = {{120000.0, 900.0}, {100000.0, 1100.0}, {85000.0, 1250.0}, {70000.0, 1350.0}};
  int lane = 0;
  for (const auto& [height_m, sink_mps] : starts) {
    for (const bool with_entry_burn : {true, false}) {
      MissionBatch::LandingPointQuery q;
      q.lane = lane++ % 3;
      q.p_E_m = ecef_from_geodetic(earth, {m.target.lat_rad, m.target.lon_rad - 0.02, m.target.alt_m + height_m});
      q.v_E_mps = R_EN_t * Vec3(0.0, 1100.0, sink_mps);  // NED
      q.mass_kg = 65000.0;
      q.stop_alt_m = stop_alt_m;
      q.with_entry_burn = with_entry_burn;
      queries.push_back(q);
    }
  }
  const Vec3 v_descent = R_EN_t * Vec3(0.0, 25.0, 300.0);
  const Vec3 p_descent = ecef_from_geodetic(earth, {m.target.lat_rad, m.target.lon_rad, m.target.alt_m + 12000.0});
  for (int k = 0; k < 13; ++k) {
    MissionBatch::LandingPointQuery q;
    q.lane = lane++ % 3;
    q.p_E_m = p_descent + (0.3 * k) * v_descent;
    q.v_E_mps = v_descent;
    q.mass_kg = 30000.0;
    q.stop_alt_m = stop_alt_m;
    queries.push_back(q);
  }
  MissionBatch::LandingPointQuery escape;
  escape.lane = 1;
  escape.p_E_m = ecef_from_geodetic(earth, {m.target.lat_rad, m.target.lon_rad, 1.0e6});
  escape.v_E_mps = R_EN_t * Vec3(0.0, 0.0, -12000.0);  // up (10.4 km/s escapes from there)
  escape.mass_kg = 30000.0;
  escape.stop_alt_m = stop_alt_m;
  queries.insert(queries.begin() + 5, escape);
  ASSERT_GT(queries.size(), 16u);  // more than two vectors of 8

  std::vector<MissionBatch::LandingPointQuery> reversed(queries.rbegin(), queries.rend());
  const std::vector<MissionBatch::LandingPointResult> together = batch.predict_landing_points(queries);
  const std::vector<MissionBatch::LandingPointResult> backwards = batch.predict_landing_points(reversed);
  ASSERT_EQ(together.size(), queries.size());
  int landed = 0;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const MissionBatch::LandingPointQuery& q = queries[k];
    Vec3 alone = Vec3::Zero();
    double tof_alone = 0;
    const bool ok = batch.predict_landing_point(q.lane, q.p_E_m, q.v_E_mps, q.mass_kg, q.stop_alt_m, alone, tof_alone,
                                                q.with_entry_burn);
    EXPECT_EQ(together[k].ok, ok) << k;
    const MissionBatch::LandingPointResult& b = backwards[queries.size() - 1 - k];
    EXPECT_EQ(b.ok, ok) << k;
    if (!ok) continue;
    ++landed;
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(together[k].point_E_m[c], alone[c]) << k;  // exactly
      EXPECT_EQ(b.point_E_m[c], alone[c]) << k;
    }
    EXPECT_EQ(together[k].tof_s, tof_alone) << k;
    EXPECT_EQ(b.tof_s, tof_alone) << k;
  }
  EXPECT_EQ(landed, static_cast<int>(queries.size()) - 1);  // all but the escape
  EXPECT_FALSE(together[5].ok);
}

TEST(Mission, TheHoldableConesTableIsTheBodyMomentModel) {
  // The cone bisects over whole degrees with a table of the body's coefficients on the aero
  // table's Mach breakpoints (linear interpolation in Mach between them is the table's own):
  // against body_aero_moment_B_nm at those angles, Mach 0.1-9.5 (clamped outside the table),
  // every degree, CGs along and off the axis, within 1e-12 of the moment.
  const MissionConfig m = load_mission(source("data/missions/asds.toml"));
  const MissionBatch batch(m, {LaneInputs{}});
  const aerodb::AeroTable& table = *m.vehicle().aero_table;
  const BodyCoefficients ix = body_coefficients(table);
  double worst = 0.0, largest = 0.0;
  for (int k = 0; k <= 94; ++k) {
    const double mach = 0.1 + 0.1 * k, qbar = 20000.0, airspeed = 300.0;
    for (int deg = 0; deg <= 30; ++deg) {
      const double th = deg * std::numbers::pi / 180.0;
      for (const Vec3& cg : {Vec3(14.0, 0.0, 0.0), Vec3(18.5, 0.05, -0.08)}) {
        const double want =
            body_aero_moment_B_nm(table, ix, mach, airspeed * Vec3(-std::cos(th), 0.0, std::sin(th)), qbar, cg).norm();
        const double got = batch.cone_moment_nm(deg, mach, qbar, cg);
        worst = std::max(worst, std::fabs(got - want));
        largest = std::max(largest, want);
      }
    }
  }
  EXPECT_GT(largest, 1e5);  // hundreds of kN m at 30 deg
  EXPECT_LT(worst, 1e-12 * largest);
}

TEST(Mission, ThePredictorStepBarelyMovesTheNominalFlight) {
  // The impact predictor's step (descent.predictor_step_s; the drone ship's 2 s) sets only the
  // midpoint rule's error on the coast and drag: the entry burn's start and end are hit by cutting
  // the step and the landing burn's ignition and end are interpolated between steps. So the range
  // cutoff, the entry burn and the landing burn come at nearly the same times at 0.5, 1 and 2 s,
  // and the flight lands at nearly the same point. (With the ignition on the step grid the
  // predicted landing point moved with the grid.)
  const MissionConfig base = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(base.descent.predictor_step_s, 2.0);
  std::vector<MissionRecord> records;
  for (const double step_s : {0.5, 1.0, 2.0}) {
    MissionConfig m = base;
    m.descent.predictor_step_s = step_s;
    MissionBatch batch(m, {LaneInputs{}});
    batch.run();
    records.push_back(batch.record(0));
    EXPECT_EQ(records.back().outcome, Outcome::landed) << step_s;
  }
  // (The entry burn lights on its window's 0.1 s grid: one step apart at most. The landing burn
  // lights where the descent, steered on each prediction for 2 s (descent.predict_period_s; 1 s
  // until session 16, when 0.2 s was the tolerance here), reaches its point: 0.32 s apart today.)
  const std::pair<MissionEvent, double> events[] = {
      {MissionEvent::meco, 0.05}, {MissionEvent::entry_burn_start, 0.1 + 1e-9}, {MissionEvent::landing_burn_start, 0.4}};
  for (std::size_t k = 1; k < records.size(); ++k) {  // against the 0.5 s predictor
    for (const auto& [e, tol] : events)
      EXPECT_NEAR(event_time(records[k], e), event_time(records[0], e), tol) << to_string(e) << ", run " << k;
    EXPECT_LT(std::hypot(records[k].touchdown_north_m - records[0].touchdown_north_m,
                         records[k].touchdown_east_m - records[0].touchdown_east_m),
              0.5)
        << "run " << k;
  }
}

TEST(Mission, StepWindowsStepCoarselyAndChangeTheLandingLittle) {
  // The drone-ship mission steps at 0.4 s from 0 s to 150 s (ascent), 0.1 s from 150 s to 162 s
  // (MECO), 0.2 s from 162 s to 200 s (flip), 1 s from 200 s to 395 s (coast), 0.1 s from 395 s to
  // 514 s (entry burn, aerodynamic descent, the first ignitions) and 0.04 s from 514 s to 522 s
  // (the landing burn) (run.step_windows; since session 20): 4 derivative evaluations saved per
  // fine step skipped, and the flight lands as before.
  const MissionConfig windowed = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(windowed.run.step_windows.size(), 6u);
  MissionConfig fine = windowed;
  fine.run.step_windows.clear();
  MissionBatch a(windowed, {LaneInputs{}}), b(fine, {LaneInputs{}});
  a.run();
  b.run();
  long saved = 0;
  for (const StepWindow& w : windowed.run.step_windows) {
    const double fine_steps = (w.until_s - w.from_s) / windowed.run.step_s;
    saved += 4 * std::lround(fine_steps - fine_steps * windowed.run.step_s / w.step_s);
  }
  // Both flights end within a few steps of each other: compare the evaluations over the same span.
  const long tail = std::lround(std::fabs(a.record(0).t_end_s - b.record(0).t_end_s) / windowed.run.step_s) * 4 + 4;
  EXPECT_NEAR(static_cast<double>(b.derivative_evaluations() - a.derivative_evaluations()), static_cast<double>(saved),
              static_cast<double>(tail));
  EXPECT_EQ(a.record(0).outcome, Outcome::landed);
  EXPECT_EQ(b.record(0).outcome, Outcome::landed);
  EXPECT_LT(std::hypot(a.record(0).touchdown_north_m - b.record(0).touchdown_north_m,
                       a.record(0).touchdown_east_m - b.record(0).touchdown_east_m),
            1.0);
  // Event times: the GNC runs at 25, 10, 5, 2.5 and 1 Hz in the windows. MECO and the entry burn's end
  // are cut inside a step (at the planned time and the predicted end-speed crossing), so MECO
  // falls within a fine step of the fine flight's (0.003 s when written; cut on the 0.1 s grid it
  // came up to a step late); the entry burn lights on its window's 0.1 s grid, at most one step
  // from the fine flight's (0.06 s earlier when written, one step, 0.1 s, later since session 18),
  // its end about as much later (0.102 s since session 20), and the landing burn where the
  // predictor finds its point on the slightly different descent (0.36 s later when written).
  const std::pair<MissionEvent, double> events[] = {{MissionEvent::meco, 0.02},
                                                    {MissionEvent::entry_burn_start, 0.1 + 1e-9},
                                                    {MissionEvent::entry_burn_end, 0.12},
                                                    {MissionEvent::landing_burn_start, 0.5}};
  for (const auto& [e, tol] : events) {
    const double t_a = a.record(0).event_t_s[static_cast<std::size_t>(e)];
    const double t_b = b.record(0).event_t_s[static_cast<std::size_t>(e)];
    EXPECT_NEAR(t_a, t_b, tol) << to_string(e);
  }
}

TEST(Mission, GyroSamplesFollowTheRateWithinAStepSoAStepChangeDuringTheFlipLeavesNoAttitudeError) {
  // A coarse-step window that opens in the middle of the flip (164-190 s in the nominal flight):
  // the flip spins up at 0.02 s steps and down at 0.1 s steps. A gyro that saw the end-of-step rate
  // for the whole step would lead the body by h/2 and keep (change of rate) x (0.1 - 0.02) s / 2,
  // up to 0.3 deg for the flip's 0.15 rad/s (0.49 deg measured with the end-of-step rate, and the
  // filter then no longer accepts the GNSS fixes); interpolated over the step, nothing is left
  // but the IMU's own errors (a navigation-grade gyro: ~0.003 deg over the coast).
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(m.run.step_windows.size(), 6u);
  ASSERT_EQ(m.run.step_windows[1].step_s, 0.1);
  ASSERT_EQ(m.run.step_windows[1].until_s, 162.0);
  ASSERT_EQ(m.run.step_windows[2].from_s, 162.0);
  ASSERT_EQ(m.run.step_windows[2].until_s, 200.0);
  // MECO's window ends before the flip; the flip's opens at 176 s.
  m.run.step_windows[1].until_s = 161.0;
  m.run.step_windows[2] = StepWindow{176.0, 200.0, 0.1};
  const std::unique_ptr<MissionBatch> flown = fly_recorded(m);
  const MissionBatch& batch = *flown;
  const MissionRecord& r = batch.record(0);
  ASSERT_LT(event_time(r, MissionEvent::flip_start), 176.0);
  ASSERT_GT(event_time(r, MissionEvent::flip_end), 176.0);
  const TrajectoryRecorder* traj = batch.trajectory(0);
  ASSERT_NE(traj, nullptr);
  std::size_t i_t = 0, i_att = 0;
  for (std::size_t c = 0; c < traj->columns().size(); ++c) {
    if (traj->columns()[c].name == "t_s") i_t = c;
    if (traj->columns()[c].name == "nav_att_err_deg") i_att = c;
  }
  ASSERT_GT(i_att, 0u);
  double worst_deg = 0.0;
  const double t_coast_end = event_time(r, MissionEvent::entry_burn_start);
  for (std::size_t k = 0; k < traj->rows(); ++k) {
    const double t = traj->column(i_t)[k];
    if (t > event_time(r, MissionEvent::flip_end) + 5.0 && t < t_coast_end) worst_deg = std::max(worst_deg, traj->column(i_att)[k]);
  }
  EXPECT_LT(worst_deg, 0.01) << "attitude error in the coast after the flip";
  EXPECT_LT(r.nav_error_at_touchdown_m, 1.0);
}

TEST(Mission, TheFilterHoldsTheAscentVelocityOnCoarseStepsWithoutGatingAFix) {
  // The drone-ship mission's ascent is flown at 0.4 s steps (data/missions/asds.toml; 0.1 s until
  // session 16, 0.2 s until session 20). The IMU is given the step's mean specific force (the RK4
  // stages' weights); the last stage alone leads it by h/2 df/dt (about 0.035 m/s^2 at 4 g on
  // 0.1 s steps), which the filter took for a velocity error of 0.33 m/s by 146 s at 0.1 s, and its
  // chi-square gate then rejected 20 GNSS fixes in a row. With the mean: 0.07 m/s at most at
  // 0.1 s, 0.10 m/s at 0.2 s and 0.4 s (the GNSS's own noise), no fix gated.
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  ASSERT_FALSE(m.run.step_windows.empty());
  ASSERT_EQ(m.run.step_windows.front().step_s, 0.4);
  m.limits.max_time_s = m.run.step_windows.front().until_s;
  const std::unique_ptr<MissionBatch> flown = fly_recorded(m);
  const MissionBatch& batch = *flown;
  const TrajectoryRecorder& tr = *batch.trajectory(0);
  const std::vector<double>& t = column_named(tr, "t_s");
  const std::vector<double>& err = column_named(tr, "nav_vel_err_mps");
  double worst = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= 20.0) worst = std::max(worst, err[k]);
  EXPECT_GE(t.back(), m.limits.max_time_s - m.run.step_windows.front().step_s);
  EXPECT_LT(worst, 0.12);
  for (const std::string& line : batch.record(0).event_notes) EXPECT_EQ(line.find("rejected by the gate"), std::string::npos) << line;
}

TEST(Mission, TheFilterTakesOneFixASecondBeforeTheEntryBurnFiveUntilTheLandingBurnAndEveryFixInIt) {
  // The drone-ship mission's filter takes the 10 Hz receiver's fixes at 1 Hz until the entry burn
  // starts (navigation.gnss_rate_before_entry_hz), at 5 Hz until the landing burn lights
  // (navigation.gnss_rate_before_landing_burn_hz), all of them from then on; flown without the
  // settings, it takes all of them throughout (all that the steps sample). Counts within a few
  // fixes (the latency and the phase changes fall between epochs); the flight lands either way.
  MissionConfig sparse = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(sparse.navigation.gnss_rate_before_entry_hz, 1.0);
  ASSERT_EQ(sparse.navigation.gnss_rate_before_landing_burn_hz, 5.0);
  ASSERT_EQ(sparse.navigation.gnss.rate_hz, 10.0);
  MissionConfig every = sparse;
  every.navigation.gnss_rate_before_entry_hz = 0.0;
  every.navigation.gnss_rate_before_landing_burn_hz = 0.0;
  MissionBatch a(sparse, {LaneInputs{}}), b(every, {LaneInputs{}});
  a.run();
  b.run();
  for (const MissionBatch* batch : {&a, &b}) {
    const MissionRecord& r = batch->record(0);
    EXPECT_EQ(r.outcome, Outcome::landed) << r.reason;
  }
  const double t_entry = event_time(a.record(0), MissionEvent::entry_burn_start);
  const double t_landing = event_time(a.record(0), MissionEvent::landing_burn_start);
  const double t_end_a = a.record(0).t_end_s, t_end_b = b.record(0).t_end_s;
  ASSERT_TRUE(std::isfinite(t_entry) && std::isfinite(t_landing) && std::isfinite(t_end_a) && std::isfinite(t_end_b));
  const double expected_a = t_entry * 1.0 + (t_landing - t_entry) * 5.0 + (t_end_a - t_landing) * 10.0;
  EXPECT_NEAR(static_cast<double>(a.gnss_fixes_processed(0)), expected_a, 3.0);
  // Every fix the flight samples: a step longer than the receiver's 0.1 s (the ascent's 0.4 s, the
  // flip's 0.2 s, the coast's 1 s) sees one epoch per step (GnssReceiver::observe).
  double unsampled = 0.0;
  for (const StepWindow& w : every.run.step_windows)
    if (w.step_s > 0.1 + 1e-9) unsampled += (w.until_s - w.from_s) * (10.0 - 1.0 / w.step_s);
  EXPECT_GT(unsampled, 0.0);
  EXPECT_NEAR(static_cast<double>(b.gnss_fixes_processed(0)), t_end_b * 10.0 - unsampled, 3.0);
}

TEST(Mission, NominalDroneShipFlightRunsEveryPhaseInOrderToTouchdown) {
  const MissionRecord& r = nominal_asds();
  const MissionEvent order[] = {MissionEvent::liftoff,          MissionEvent::throttle_down,  MissionEvent::throttle_up,
                                MissionEvent::meco,             MissionEvent::stage_separation, MissionEvent::flip_start,
                                MissionEvent::flip_end,         MissionEvent::grid_fin_deploy, MissionEvent::entry_burn_start,
                                MissionEvent::entry_burn_end,   MissionEvent::landing_burn_start, MissionEvent::legs_deploy,
                                MissionEvent::touchdown,        MissionEvent::engine_cutoff};
  double previous = -1.0;
  for (MissionEvent e : order) {
    const double t = event_time(r, e);
    ASSERT_TRUE(std::isfinite(t)) << to_string(e) << " did not happen; outcome " << to_string(r.outcome) << ": "
                                  << r.reason;
    EXPECT_GE(t, previous) << to_string(e);
    previous = t;
  }
  EXPECT_TRUE(std::isnan(event_time(r, MissionEvent::boostback_start)));
  EXPECT_TRUE(r.touched_down);
  EXPECT_TRUE(is_touchdown_outcome(r.outcome)) << to_string(r.outcome) << ": " << r.reason;
  // Every trigger is logged with its value.
  bool meco_logged = false;
  for (const std::string& line : r.event_notes) meco_logged = meco_logged || line.find("meco (propellant") != std::string::npos;
  EXPECT_TRUE(meco_logged);
}

TEST(Mission, NominalTimelineAndLoads) {
  const MissionRecord& r = nominal_asds();
  // Throttle-down for the dynamic-pressure bucket near 45 s and max-Q near 60 s (the thesis: 30 s and
  // 50 s); MECO when the recovery propellant is left (docs/gnc/mission_phases.md explains the
  // later MECO than the thesis's 95 s: this booster carries a second stage).
  EXPECT_NEAR(event_time(r, MissionEvent::throttle_down), 45.0, 10.0);
  EXPECT_NEAR(r.t_max_qbar_ascent_s, 60.0, 15.0);
  EXPECT_LT(r.max_qbar_ascent_pa, 35e3);  // the bucket holds the 30 kPa limit within its overshoot
  EXPECT_LT(r.max_qbar_pa, m_limits().max_dynamic_pressure_pa);
  EXPECT_NEAR(event_time(r, MissionEvent::meco), 158.0, 8.0);
  EXPECT_LT(r.max_axial_g, 8.0);
  EXPECT_GT(r.propellant_left_kg, 0.0);
  EXPECT_LT(r.nav_error_at_touchdown_m, 5.0);  // GNSS-aided filter: metres, not tens of metres
  // Landed: on the deck within metres (range cutoff at MECO, entry burn aimed at the predicted
  // landing point, grid fins, landing burn), soft and upright (about 0.3 m, 1.1 m/s vertical,
  // 0.3 m/s horizontal, 0.2 deg, 0.7 deg/s), within issue 4's targets. The last seconds are
  // sensitive to the landing law's settings (docs/gnc/mission_phases.md).
  expect_issue4_landing(r);
  EXPECT_EQ(r.touchdown.tips_on_deck, 4);
  // The entry burn ends with the predicted landing point near the target (logged with the event).
  bool entry_logged = false;
  for (const std::string& line : r.event_notes) {
    const auto k = line.find("entry_burn_end");
    if (k == std::string::npos) continue;
    const auto m = line.find("predicted miss ");
    ASSERT_NE(m, std::string::npos) << line;
    EXPECT_LT(std::stod(line.substr(m + 15)), 100.0) << line;
    entry_logged = true;
  }
  EXPECT_TRUE(entry_logged);
}

TEST(Mission, TheFlipStopsWithoutOvershootAndTheCoastHoldsOnLittleNitrogen) {
  // The nominal drone-ship flight's RCS: the flip (180 deg on two axes) stops along the phase
  // plane's braking curve, and the coast holds the retrograde direction as it turns under gravity.
  // Session 12's law overshot the flip's end by 13 deg, spent 50 kg in the coast chattering at
  // the deadband's edge and landed with 97 kg of the 400 kg; now 190 kg are left.
  const MissionConfig m = load_mission(source("data/missions/asds.toml"));
  const std::unique_ptr<MissionBatch> flown = fly_recorded(m);
  const MissionBatch& batch = *flown;
  const TrajectoryRecorder& tr = *batch.trajectory(0);
  const std::vector<double>& phase = column_named(tr, "phase");
  const std::vector<double>& error = column_named(tr, "att_err_deg");
  const std::vector<double>& gas = column_named(tr, "rcs_gas_kg");
  const std::size_t flip = first_sample_in(tr, MissionPhase::flip), coast = first_sample_in(tr, MissionPhase::coast);
  const std::size_t entry = first_sample_in(tr, MissionPhase::entry_burn);
  ASSERT_LT(flip, coast);
  ASSERT_LT(coast, entry);
  ASSERT_LT(entry, phase.size());
  std::size_t k = flip;
  while (k < coast && error[k] < 90.0) ++k;  // the flip's start, before its first step
  while (k < coast && error[k] >= 10.0) ++k;
  ASSERT_LT(k, coast);
  for (; k < entry; ++k) EXPECT_LT(error[k], 10.0) << "sample " << k << ", phase " << phase[k];
  EXPECT_LT(gas[coast] - gas[entry], 20.0);
  EXPECT_GT(batch.record(0).rcs_gas_left_kg, 150.0);
  expect_issue4_landing(batch.record(0));
}

TEST(Mission, DescentPredictorForeseesWhereAnUnsteeredBoosterComesDown) {
  // The entry burn aims the predictor's landing point (rotating Earth, drag of body and fins with
  // the in-flight drag scale, the landing burn as a gravity turn). With the grid-fin steering off
  // the booster falls 23 km from the end of that burn on its own: it must come down within 150 m
  // (0.7 % of the fall) of the target the prediction put within metres of it.
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  m.descent.zem_gain = 0.0;
  MissionBatch batch(m, {LaneInputs{}});
  batch.run();
  const MissionRecord& r = batch.record(0);
  double predicted_miss_m = -1.0;
  for (const std::string& line : r.event_notes) {
    const auto m_at = line.find("predicted miss ");
    if (line.find("entry_burn_end") != std::string::npos && m_at != std::string::npos)
      predicted_miss_m = std::stod(line.substr(m_at + 15));
  }
  ASSERT_GE(predicted_miss_m, 0.0);
  EXPECT_LT(predicted_miss_m, 30.0);
  ASSERT_TRUE(r.touched_down) << to_string(r.outcome) << ": " << r.reason;
  EXPECT_LT(r.touchdown.miss_m, 150.0);
}

TEST(Mission, TheWindForecastErrorReachesTheGuidance) {
  // Two lanes fly the same 15 m/s wind from the west; one lane's forecast is off by 4 m/s
  // northward. Without the in-flight wind estimate the error moves where guidance thinks the
  // booster drifts, so the touchdowns differ; the range cutoff, which predicts along the track,
  // cuts within a GNC step of the other. With it (the drone-ship mission's setting) the
  // aerodynamic descent takes the error out and the touchdowns come closer.
  const MissionConfig with_estimate = load_mission(source("data/missions/asds.toml"));
  MissionConfig m = with_estimate;
  m.descent.wind_estimate_tau_s = 0.0;
  LaneInputs exact;
  exact.has_wind = true;
  exact.wind = WindProfile::steady(Eigen::Vector3d(0.0, 15.0, 0.0));
  LaneInputs off = exact;
  off.wind_forecast_error_N_mps = Eigen::Vector3d(4.0, 0.0, 0.0);
  auto apart_m = [&](const MissionConfig& mission) {
    MissionBatch batch(mission, {exact, off});
    batch.run();
    const MissionRecord& a = batch.record(0);
    const MissionRecord& b = batch.record(1);
    EXPECT_NEAR(event_time(a, MissionEvent::meco), event_time(b, MissionEvent::meco), 0.021);
    EXPECT_TRUE(a.touched_down && b.touched_down) << a.reason << " / " << b.reason;
    return std::hypot(a.touchdown_north_m - b.touchdown_north_m, a.touchdown_east_m - b.touchdown_east_m);
  };
  const double without = apart_m(m);
  EXPECT_GT(without, 0.05);
  EXPECT_LT(apart_m(with_estimate), 0.5 * without);
}

TEST(Mission, TheWindEstimateTakesTheForecastErrorOutInTheAerodynamicDescent) {
  // Four lanes in a 10 m/s wind from the west; the forecasts are exact, 4 m/s off northward, 3 m/s
  // off westward, 2 + 2 m/s off. From the lateral specific force against the body's and fins'
  // models, the aerodynamic descent moves each forecast by about minus its error; without the
  // estimate (tau 0) nothing moves. All land.
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  ASSERT_GT(m.descent.wind_estimate_tau_s, 0.0);
  LaneInputs exact;
  exact.has_wind = true;
  exact.wind = WindProfile::steady(Eigen::Vector3d(0.0, 10.0, 0.0));
  std::vector<LaneInputs> lanes(4, exact);
  const Eigen::Vector3d errors[4] = {{0, 0, 0}, {4, 0, 0}, {0, -3, 0}, {2, 2, 0}};
  for (int k = 0; k < 4; ++k) lanes[static_cast<std::size_t>(k)].wind_forecast_error_N_mps = errors[k];
  MissionBatch batch(m, lanes);
  batch.run();
  for (int k = 0; k < 4; ++k) {
    const MissionRecord& r = batch.record(k);
    EXPECT_EQ(r.outcome, Outcome::landed) << "lane " << k << ": " << r.reason;
    EXPECT_LT((r.wind_forecast_correction_N_mps + errors[k]).norm(), 0.75)
        << "lane " << k << ": correction " << r.wind_forecast_correction_N_mps.transpose() << " against error "
        << errors[k].transpose();
    EXPECT_EQ(r.wind_forecast_correction_N_mps.z(), 0.0);
  }
  m.descent.wind_estimate_tau_s = 0.0;
  MissionBatch off(m, {lanes[1]});
  off.run();
  EXPECT_EQ(off.record(0).wind_forecast_correction_N_mps, Eigen::Vector3d::Zero());
}

/// Distance [m] of the last trajectory point from the ascent plane (the great circle through the
/// first point along local east: the drone-ship mission's azimuth is 90 deg).
double cross_track_at_end_m(const TrajectoryRecorder& tr) {
  std::size_t ix = 0;
  for (std::size_t c = 0; c < tr.columns().size(); ++c)
    if (tr.columns()[c].name == "x_ecef_m") ix = c;
  const Eigen::Vector3d p0(tr.column(ix)[0], tr.column(ix + 1)[0], tr.column(ix + 2)[0]);
  const Eigen::Vector3d p1(tr.column(ix).back(), tr.column(ix + 1).back(), tr.column(ix + 2).back());
  const double lon0 = std::atan2(p0.y(), p0.x());
  const Eigen::Vector3d east(-std::sin(lon0), std::cos(lon0), 0.0);
  return p1.dot(p0.cross(east).normalized());
}

TEST(Mission, CrossTrackLoopHoldsTheAscentPlaneInACrossWind) {
  // A 20 m/s wind from the north at every altitude, flown to MECO with and without the loop. Without
  // it the zero-alpha gravity turn weathercocks into the wind and keeps the heading it had when the
  // kick ended: the stage drifts kilometres off the plane (and the drone ship is 767 km away).
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  m.limits.max_time_s = 150.0;
  LaneInputs windy;
  windy.has_wind = true;
  windy.wind = WindProfile::steady(Eigen::Vector3d(-20.0, 0.0, 0.0));
  MissionOptions options;
  options.record_trajectory = {true};
  MissionBatch with_loop(m, {windy}, options);
  with_loop.run();
  m.ascent.cross_track_tau_s = 0.0;
  MissionBatch without(m, {windy}, options);
  without.run();
  const double y_loop = cross_track_at_end_m(*with_loop.trajectory(0));
  const double y_open = cross_track_at_end_m(*without.trajectory(0));
  EXPECT_LT(std::fabs(y_loop), 200.0) << "with the loop; without " << y_open;
  EXPECT_GT(std::fabs(y_open), 3.0 * std::fabs(y_loop) + 1000.0) << "without the loop";
}

TEST(Mission, RcsAssistFiresInASaturatedLandingBurnAndChangesNothingBefore) {
  // A 20 m/s wind from the east at every altitude, flown with and without the RCS pitch/yaw
  // assist (the drone-ship mission has it on). The gimbal saturates in the landing burn; there the
  // assist fires thrusters the roll phase plane alone does not, and spends nitrogen on it. Before
  // the landing burn the two flights are the same bits.
  MissionConfig on = load_mission(source("data/missions/asds.toml"));
  ASSERT_TRUE(on.landing_burn.rcs_pitch_yaw_assist);
  MissionConfig off = on;
  off.landing_burn.rcs_pitch_yaw_assist = false;
  const Eigen::Vector3d wind_N(0.0, -20.0, 0.0);
  const auto with = fly_in_steady_wind(on, wind_N), without = fly_in_steady_wind(off, wind_N);
  ASSERT_TRUE(with->record(0).touched_down && without->record(0).touched_down);
  const TrajectoryRecorder& a = *with->trajectory(0);
  const TrajectoryRecorder& b = *without->trajectory(0);
  const std::vector<double>& phase_a = column_named(a, "phase");
  const std::size_t first_burn = first_sample_in(a, MissionPhase::landing_burn);
  ASSERT_LT(first_burn, phase_a.size());
  ASSERT_GT(column_named(b, "phase").size(), first_burn);
  for (const char* name : {"x_ecef_m", "rcs_gas_kg", "moment_cmd_knm"})
    for (std::size_t k = 0; k < first_burn; ++k)
      ASSERT_EQ(column_named(a, name)[k], column_named(b, name)[k]) << name << " at sample " << k;
  // The landing burn saturates the gimbal in this wind (what the assist is for).
  const std::vector<double>& moment = column_named(b, "moment_cmd_knm");
  const std::vector<double>& authority = column_named(b, "authority_knm");
  int saturated = 0;
  for (std::size_t k = first_burn; k < moment.size(); ++k) saturated += moment[k] >= 0.98 * authority[k] ? 1 : 0;
  EXPECT_GT(saturated, 5);
  double firing_a = 0, firing_b = 0;
  for (std::size_t k = first_burn; k < phase_a.size(); ++k) firing_a += column_named(a, "rcs_firing")[k];
  for (std::size_t k = first_burn; k < moment.size(); ++k) firing_b += column_named(b, "rcs_firing")[k];
  EXPECT_GT(firing_a, firing_b + 5.0);
  EXPECT_LT(with->record(0).rcs_gas_left_kg, without->record(0).rcs_gas_left_kg - 0.5);
}

TEST(Mission, DescentAimsUpwindOfTheTargetByTheForecastSurfaceWind) {
  // A steady 12 m/s wind from the east, flown with the descent's aim on the target and with it
  // 1 s of the surface wind upwind (12 m east). The grid-fin descent steers the predicted landing
  // point onto its aim, so the booster lights the landing burn further east by about the aim's
  // shift (15 m when written: the ignition point is not the predicted landing point), and no
  // further north or south than a few metres; a sign error puts it 15 m west. Before the
  // aerodynamic descent the two flights are the same bits, and both land.
  MissionConfig at_target = load_mission(source("data/missions/asds.toml"));
  ASSERT_TRUE(at_target.descent.wind_forecast);
  at_target.descent.upwind_aim_s = 0.0;
  MissionConfig upwind = at_target;
  upwind.descent.upwind_aim_s = 1.0;
  const Eigen::Vector3d wind_N(0.0, -12.0, 0.0);  // blowing toward the west
  const auto a_batch = fly_in_steady_wind(at_target, wind_N), b_batch = fly_in_steady_wind(upwind, wind_N);
  ASSERT_TRUE(a_batch->record(0).touched_down && b_batch->record(0).touched_down);
  const TrajectoryRecorder& a = *a_batch->trajectory(0);
  const TrajectoryRecorder& b = *b_batch->trajectory(0);
  const std::size_t descent_a = first_sample_in(a, MissionPhase::aero_descent);
  ASSERT_LT(descent_a, column_named(a, "phase").size());
  ASSERT_EQ(descent_a, first_sample_in(b, MissionPhase::aero_descent));
  for (std::size_t k = 0; k < descent_a; ++k) ASSERT_EQ(column_named(a, "x_ecef_m")[k], column_named(b, "x_ecef_m")[k]) << k;
  const std::size_t burn_a = first_sample_in(a, MissionPhase::landing_burn), burn_b = first_sample_in(b, MissionPhase::landing_burn);
  ASSERT_LT(burn_a, column_named(a, "phase").size());
  ASSERT_LT(burn_b, column_named(b, "phase").size());
  const double shift_e = column_named(b, "target_e_m")[burn_b] - column_named(a, "target_e_m")[burn_a];
  const double shift_n = column_named(b, "target_n_m")[burn_b] - column_named(a, "target_n_m")[burn_a];
  EXPECT_GT(shift_e, 0.6 * 12.0);
  EXPECT_LT(shift_e, 1.4 * 12.0);
  EXPECT_LT(std::fabs(shift_n), 3.0);
}

TEST(Mission, ReturnToLaunchSiteBoostsBackAndLandsOnTheLandingZone) {
  // The boostback solves for the velocity change that puts the predicted landing point on LZ-1
  // (with the sensitivity of the landing point to it) and cuts at the time that change needs; the
  // entry burn and the descent trim. It came down 10 km short when it steered along the miss.
  // Landed within issue 4's nominal targets (about 0.5 m, 0.8 / 0.1 m/s, 0.8 deg, 0.3 deg/s).
  const MissionConfig m = load_mission(source("data/missions/rtls.toml"));
  MissionBatch batch(m, {LaneInputs{}});
  batch.run();
  const MissionRecord& r = batch.record(0);
  const double bb0 = event_time(r, MissionEvent::boostback_start), bb1 = event_time(r, MissionEvent::boostback_end);
  ASSERT_TRUE(std::isfinite(bb0) && std::isfinite(bb1)) << to_string(r.outcome) << ": " << r.reason;
  EXPECT_GT(bb1, bb0 + 10.0);  // a real burn, not an immediate cutoff
  EXPECT_LT(bb1 - bb0, m.boostback.max_duration_s);  // cut by the solve, not by the time limit
  ASSERT_TRUE(r.touched_down) << to_string(r.outcome) << ": " << r.reason;
  expect_issue4_landing(r);
  EXPECT_GT(r.propellant_left_kg, 0.0);
  EXPECT_LT(r.nav_error_at_touchdown_m, 5.0);
}

TEST(Mission, OuterEngineFailedAt60sStillLands) {
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  m.failures.push_back({3, 60.0});
  const std::unique_ptr<MissionBatch> flown = fly_recorded(m);
  const MissionBatch& batch = *flown;
  const MissionRecord& r = batch.record(0);
  EXPECT_NEAR(event_time(r, MissionEvent::engine_failure), 60.0, 0.05);
  // The entry burn ends on its propellant reserve, and the cut comes the tail-off's propellant
  // early, so that the burn with its tail-off (0.2 s time constant, about 130 kg on three engines)
  // ends at the reserve, as the impact predictor plans it. Tolerance 40 kg: the lead takes the flow
  // times the time constant, while the real tail-off also drops the throttle to its minimum (21 kg
  // above the reserve here, 0.5 m/s of the burn); cut at the reserve itself it ended 121 kg below,
  // and cut on the 0.1 s step grid instead of inside the step 52 kg above (session 16).
  constexpr double kReserveTol_kg = 40.0;
  const TrajectoryRecorder& tr = *batch.trajectory(0);
  const double t_after_tail_off = event_time(r, MissionEvent::entry_burn_end) + 2.0;
  std::size_t k = 0;
  while (k + 1 < tr.rows() && column_named(tr, "t_s")[k] < t_after_tail_off) ++k;
  EXPECT_NEAR(column_named(tr, "propellant_kg")[k], m.entry_burn.min_propellant_kg, kReserveTol_kg);
  const double meco = event_time(r, MissionEvent::meco);
  ASSERT_TRUE(std::isfinite(meco)) << to_string(r.outcome) << ": " << r.reason;
  // Eight engines burn the propellant more slowly: MECO comes later than nominal.
  EXPECT_GT(meco, event_time(nominal_asds(), MissionEvent::meco) + 5.0);
  // Eight engines burn longer to the range cutoff and leave less propellant for the entry burn,
  // which the impact predictor plans with its reserve cut: MECO comes where that shorter burn
  // still brings the booster to the ship, and it lands (before session 7 every engine-out run of
  // the default campaign came down kilometres long).
  EXPECT_EQ(r.outcome, Outcome::landed) << r.reason;
}

TEST(Mission, AnEntryBurnEngineFailureHandsTheBurnToTheNextOppositePair) {
  // Engine 2 (an outer engine of the entry burn's 1, 2, 6; 6 is its opposite) fails on ascent: the
  // entry burn flies on 1 and the working opposite pair nearest in azimuth to 2 (3 and 7; ring of
  // 8 at 45 deg), so it keeps three engines' thrust with no unbalanced moment, and the impact
  // predictor plans that burn. The nominal flight still lands.
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  ASSERT_EQ(m.entry_burn.engines, (std::vector<int>{0, 1, 5}));
  m.failures.push_back({1, 100.0});
  const std::unique_ptr<MissionBatch> flown = fly_recorded(m);
  const MissionBatch& batch = *flown;
  const MissionRecord& r = batch.record(0);
  bool noted = false;
  for (const std::string& note : r.event_notes) noted = noted || note.find("entry burn on engines 1 3 7") != std::string::npos;
  EXPECT_TRUE(noted) << "no event note names the new entry-burn engines";
  const TrajectoryRecorder& tr = *batch.trajectory(0);
  const double t_mid = 0.5 * (event_time(r, MissionEvent::entry_burn_start) + event_time(r, MissionEvent::entry_burn_end));
  bool checked = false;
  for (std::size_t k = 0; k < tr.rows() && !checked; ++k) {
    if (column_named(tr, "t_s")[k] < t_mid) continue;
    for (int e : {1, 3, 7}) EXPECT_GT(column_named(tr, "throttle_e" + std::to_string(e))[k], 0.5) << e;
    for (int e : {2, 4, 5, 6, 8, 9}) EXPECT_EQ(column_named(tr, "throttle_e" + std::to_string(e))[k], 0.0) << e;
    checked = true;
  }
  EXPECT_TRUE(checked);
  EXPECT_EQ(r.outcome, Outcome::landed) << r.reason;
}

TEST(Mission, ALaneFliesTheSameAloneAndInABatchWithOtherRuns) {
  // The whole flight: the other lanes reach every phase at other times (the GNC's per-step choices,
  // e.g. when the grid fins are evaluated, must not couple lanes).
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  LaneInputs other;
  other.run_index = 7;
  other.engine_flow_scale.fill(1.01);
  other.density_scale = 1.05;
  other.propellant_load_scale = 0.995;
  other.has_wind = true;
  other.wind = WindProfile::steady(Eigen::Vector3d(-6.0, 2.0, 0.0));
  other.wind_forecast_error_N_mps = Eigen::Vector3d(-3.0, 1.0, 0.0);
  LaneInputs mine;
  mine.run_index = 3;
  // A wind and a forecast error of its own, so the in-flight wind estimate (batched over lanes
  // for the fins' model) has something to correct.
  mine.has_wind = true;
  mine.wind = WindProfile::steady(Eigen::Vector3d(3.0, 8.0, 0.0));
  mine.wind_forecast_error_N_mps = Eigen::Vector3d(2.0, -1.0, 0.0);
  MissionOptions options;
  options.record_trajectory = {true};
  MissionBatch alone(m, {mine}, options);
  alone.run();
  options.record_trajectory = {false, true, false};
  MissionBatch batch(m, {other, mine, other}, options);
  batch.run();
  const TrajectoryRecorder& a = *alone.trajectory(0);
  const TrajectoryRecorder& b = *batch.trajectory(1);
  ASSERT_EQ(a.rows(), b.rows());
  for (std::size_t c = 0; c < a.columns().size(); ++c)
    for (std::size_t k = 0; k < a.rows(); ++k)
      ASSERT_EQ(std::memcmp(&a.column(c)[k], &b.column(c)[k], sizeof(double)), 0)
          << a.columns()[c].name << " row " << k;
  EXPECT_EQ(alone.record(0).outcome, batch.record(1).outcome);
  EXPECT_EQ(alone.record(0).wind_forecast_correction_N_mps, batch.record(1).wind_forecast_correction_N_mps);
  EXPECT_GT(alone.record(0).wind_forecast_correction_N_mps.norm(), 1.0);
  EXPECT_NE(batch.record(0).max_qbar_pa, batch.record(1).max_qbar_pa);  // the other runs differ
}

TEST(Mission, NonFiniteLaneStopsAsNumericalFailureWithoutTouchingItsNeighbour) {
  MissionConfig m = load_mission(source("data/missions/asds.toml"));
  m.limits.max_time_s = 20.0;
  LaneInputs bad;
  bad.ca_scale = std::numeric_limits<double>::quiet_NaN();
  MissionOptions options;
  options.record_trajectory = {true, true};
  MissionBatch batch(m, {LaneInputs{}, bad}, options);
  batch.run();
  EXPECT_EQ(batch.record(1).outcome, Outcome::numerical_failure) << batch.record(1).reason;
  EXPECT_EQ(batch.record(0).outcome, Outcome::timeout);
  MissionBatch alone(m, {LaneInputs{}}, MissionOptions{{true}});
  alone.run();
  EXPECT_EQ(alone.trajectory(0)->column(3).back(), batch.trajectory(0)->column(3).back());
}

}  // namespace
}  // namespace touchdown::core
