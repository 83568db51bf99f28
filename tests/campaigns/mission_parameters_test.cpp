// The mission's dispersible parameters (campaigns/mission_parameters.h): the registry, the wind
// profile model against its closed form, the map from draws to LaneInputs, and the rejection of
// distributions that can leave a parameter's physical range.
#include "campaigns/mission_parameters.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "campaigns/run_noise.h"
#include "common/error.h"
#include "core/mission_config.h"

namespace {

namespace tc = touchdown::campaigns;
using ::testing::HasSubstr;

const touchdown::core::MissionConfig& mission() {
  static const touchdown::core::MissionConfig m =
      touchdown::core::load_mission(std::string(TOUCHDOWN_SOURCE_DIR) + "/tests/data/campaigns/short_mission.toml");
  return m;
}

tc::CampaignSpec spec_from(const std::string& body) {
  const std::string text = "mission = \"short_mission.toml\"\nn_runs = 10\nseed = 3\n" + body;
  return tc::parse_campaign(text, "campaign.toml", tc::mission_parameter_registry(mission()),
                            std::string(TOUCHDOWN_SOURCE_DIR) + "/tests/data/campaigns");
}

std::string error_of(const std::string& body) {
  try {
    const tc::CampaignSpec spec = spec_from(body);
    tc::MissionDispersions d(mission(), spec, spec.seed);
  } catch (const touchdown::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MissionParameters, RegistersPerEngineParametersForEveryEngine) {
  const tc::ParameterRegistry r = tc::mission_parameter_registry(mission());
  const std::size_t n_engines = mission().vehicle().engines.p_BoGimbal_B_m.size();
  ASSERT_EQ(n_engines, 9u);
  for (const char* name : {"engine_thrust_scale", "engine_isp_scale", "engine_misalignment_pitch_rad",
                           "engine_misalignment_yaw_rad", "engine_gimbal_bias_pitch_rad", "engine_gimbal_bias_yaw_rad"}) {
    const tc::ParameterInfo* p = r.find(name);
    ASSERT_NE(p, nullptr) << name;
    EXPECT_TRUE(p->vector);
    EXPECT_EQ(p->count, n_engines);
  }
  EXPECT_EQ(r.find("inertia_scale")->nominal, 1.0);
  EXPECT_EQ(r.find("wind_jet_altitude_m")->nominal, 12000.0);
  EXPECT_EQ(r.find("dry_mass_delta_kg")->unit, "kg");
  EXPECT_EQ(tc::mission_parameter_bounds(mission()).size(), r.parameters().size());
}

TEST(WindProfileModel, MatchesThePowerLawAndTheJetShape) {
  constexpr double kTol_mps = 1e-12;  // closed-form values at the profile's own points
  tc::WindProfileParameters p;
  p.surface_speed_mps = 6.0;
  p.jet_speed_mps = 30.0;
  p.jet_altitude_m = 12000.0;
  p.jet_direction_rad = 1.5 * std::numbers::pi;  // from the west: blows toward the east
  p.veer_rad = -0.5;
  const touchdown::core::WindProfile w = tc::wind_profile_from_parameters(p);
  EXPECT_NO_THROW(w.validate("test"));
  auto speed = [&](double z) { return w.at(z).head<2>().norm(); };
  EXPECT_NEAR(speed(10.0), 6.0, kTol_mps);
  EXPECT_NEAR(speed(0.0), 6.0, kTol_mps);  // held at the 10 m value below the reference height
  EXPECT_NEAR(speed(100.0), 6.0 * std::pow(10.0, 1.0 / 7.0), kTol_mps);
  EXPECT_NEAR(speed(1000.0), 6.0 * std::pow(100.0, 1.0 / 7.0), kTol_mps);
  EXPECT_NEAR(speed(12000.0), 30.0, kTol_mps);
  EXPECT_NEAR(speed(16000.0), 30.0 * (1.0 - 0.7 * 0.5), kTol_mps);
  EXPECT_NEAR(speed(20000.0), 0.3 * 30.0, kTol_mps);
  EXPECT_NEAR(speed(60000.0), 0.3 * 30.0, kTol_mps);
  // Linear between the surface layer top and the jet.
  const double u1000 = 6.0 * std::pow(100.0, 1.0 / 7.0);
  EXPECT_NEAR(speed(6500.0), u1000 + (30.0 - u1000) * 0.5, 1e-9);
  // Direction: from the west at the jet (v_east > 0, v_north = 0), veered at the surface.
  const Eigen::Vector3d jet = w.at(12000.0);
  EXPECT_NEAR(jet.x(), 0.0, 1e-12);
  EXPECT_GT(jet.y(), 0.0);
  EXPECT_EQ(jet.z(), 0.0);
  const Eigen::Vector3d surface = w.at(0.0);
  const double from_rad = std::atan2(-surface.y(), -surface.x());
  EXPECT_NEAR(std::remainder(from_rad - (1.5 * std::numbers::pi - 0.5), 2 * std::numbers::pi), 0.0, 1e-12);
}

TEST(MissionDispersions, MapsDrawsToLaneInputs) {
  const tc::CampaignSpec spec = spec_from(R"(
[dispersions.engine_thrust_scale]
distribution = "normal"
sigma = 0.01
[dispersions.engine_isp_scale]
distribution = "normal"
sigma = 0.002
[dispersions.wind_surface_speed_mps]
distribution = "uniform"
min = 2.0
max = 4.0
[dispersions.cm_scale]
distribution = "uniform"
min = 0.8
max = 0.9
[dispersions.grid_fin_scale]
distribution = "uniform"
min = 1.1
max = 1.2
[dispersions.wind_forecast_error_east_mps]
distribution = "uniform"
min = 2.0
max = 3.0
[dispersions.engine_gimbal_bias_yaw_rad]
distribution = "uniform"
min = 0.001
max = 0.002
[dispersions.gimbal_lag_scale]
distribution = "uniform"
min = 1.2
max = 1.3
[dispersions.grid_fin_lag_scale]
distribution = "uniform"
min = 0.6
max = 0.7
[events.eo]
kind = "engine_failure"
probability = 1.0
window_s = [3.0, 4.0]
engines = 9
[events.gps]
kind = "gnss_dropout"
count_probabilities = [0.0, 0.0, 1.0]
window_s = [1.0, 2.0]
duration_s = [0.5, 1.0]
)");
  const tc::MissionDispersions d(mission(), spec, 11);
  ASSERT_TRUE(d.disperses_wind());
  const std::vector<double> draws = d.sampler().sample_run(5);
  const touchdown::core::LaneInputs in = d.lane_inputs(5, draws);
  EXPECT_EQ(in.run_index, 5u);
  const std::size_t c_t = d.sampler().column_index("engine_thrust_scale[4]");
  const std::size_t c_i = d.sampler().column_index("engine_isp_scale[4]");
  EXPECT_EQ(in.engine_isp_scale[4], draws[c_i]);
  EXPECT_EQ(in.engine_flow_scale[4], draws[c_t] / draws[c_i]);  // momentum thrust = flow * v_e
  EXPECT_EQ(in.cm_scale, draws[d.sampler().column_index("cm_scale")]);
  EXPECT_GE(in.cm_scale, 0.8);
  EXPECT_LE(in.cm_scale, 0.9);
  EXPECT_EQ(in.grid_fin_scale, draws[d.sampler().column_index("grid_fin_scale")]);
  EXPECT_GE(in.grid_fin_scale, 1.1);
  EXPECT_EQ(in.wind_forecast_error_N_mps.x(), 0.0);  // not dispersed: nominal 0
  EXPECT_EQ(in.wind_forecast_error_N_mps.y(), draws[d.sampler().column_index("wind_forecast_error_east_mps")]);
  EXPECT_GE(in.wind_forecast_error_N_mps.y(), 2.0);
  EXPECT_EQ(in.wind_forecast_error_N_mps.z(), 0.0);
  // Actuator dispersions: per-engine gimbal bias and per-run lag scales; the undispersed ones stay nominal.
  EXPECT_EQ(in.engine_gimbal_bias_yaw_rad[7], draws[d.sampler().column_index("engine_gimbal_bias_yaw_rad[7]")]);
  EXPECT_GE(in.engine_gimbal_bias_yaw_rad[7], 0.001);
  EXPECT_NE(in.engine_gimbal_bias_yaw_rad[7], in.engine_gimbal_bias_yaw_rad[6]);  // independent per engine
  EXPECT_EQ(in.engine_gimbal_bias_pitch_rad[7], 0.0);
  EXPECT_EQ(in.gimbal_lag_scale, draws[d.sampler().column_index("gimbal_lag_scale")]);
  EXPECT_GE(in.gimbal_lag_scale, 1.2);
  EXPECT_EQ(in.grid_fin_lag_scale, draws[d.sampler().column_index("grid_fin_lag_scale")]);
  EXPECT_LE(in.grid_fin_lag_scale, 0.7);
  EXPECT_EQ(in.throttle_lag_scale, 1.0);
  ASSERT_EQ(in.failures.size(), 1u);
  EXPECT_EQ(in.failures[0].engine, static_cast<int>(draws[d.sampler().column_index("eo.engine")]));
  EXPECT_GE(in.failures[0].t_s, 3.0);
  EXPECT_LE(in.failures[0].t_s, 4.0);
  ASSERT_EQ(in.gnss_dropouts.size(), 2u);
  for (const auto& g : in.gnss_dropouts) {
    EXPECT_GE(g.end_s - g.start_s, 0.5);
    EXPECT_LE(g.end_s - g.start_s, 1.0);
  }
  ASSERT_TRUE(in.has_wind);
  const double u_s = draws[d.sampler().column_index("wind_surface_speed_mps")];
  EXPECT_NEAR(in.wind.at(10.0).head<2>().norm(), u_s, 1e-12);
  // Sensor noise: the run's Philox source.
  const auto* noise = dynamic_cast<const tc::RunNormalSource*>(in.noise.get());
  ASSERT_NE(noise, nullptr);
  EXPECT_EQ(noise->master_seed(), 11u);
  EXPECT_EQ(noise->i_run(), 5u);
  // Results-file names: dots become underscores.
  EXPECT_THAT(d.result_column_names(), ::testing::Contains("eo_time_s"));
  EXPECT_THAT(d.result_column_names(), ::testing::Contains("gps_start_s[1]"));
}

TEST(MissionDispersions, NominalCampaignIsTheNominalFlight) {
  const tc::CampaignSpec spec = spec_from("");
  const tc::MissionDispersions d(mission(), spec, 1);
  EXPECT_FALSE(d.disperses_wind());
  const touchdown::core::LaneInputs in = d.lane_inputs(3);
  const touchdown::core::LaneInputs nominal;
  EXPECT_EQ(in.engine_flow_scale, nominal.engine_flow_scale);
  EXPECT_EQ(in.dry_mass_delta_kg, 0.0);
  EXPECT_EQ(in.inertia_scale, 1.0);
  EXPECT_EQ(in.cm_scale, 1.0);
  EXPECT_EQ(in.grid_fin_scale, 1.0);
  EXPECT_FALSE(in.has_wind);
  EXPECT_TRUE(in.failures.empty());
}

TEST(MissionDispersions, RejectsDistributionsThatLeaveThePhysicalRange) {
  // A 20 % normal inertia scale reaches 1 - 8.29 * 0.2 < 0.
  const std::string e = error_of("[dispersions.inertia_scale]\ndistribution = \"normal\"\nsigma = 0.2\n");
  EXPECT_THAT(e, HasSubstr("campaign.toml:4:1: dispersions.inertia_scale: normal(mean 1, sigma 0.2) can draw -0.6"));
  EXPECT_THAT(e, HasSubstr("an inertia scale must be > 0"));
  EXPECT_THAT(e, HasSubstr("truncated_normal"));
  // The same scale truncated inside the range is accepted.
  EXPECT_EQ(error_of("[dispersions.inertia_scale]\ndistribution = \"truncated_normal\"\nsigma = 0.2\nmin = 0.5\nmax = 1.5\n"), "");
  // Propellant beyond the tank volume (the LOX tank holds 0.56 % more than the nominal load).
  EXPECT_THAT(error_of("[dispersions.propellant_load_scale]\ndistribution = \"uniform\"\nmin = 1.0\nmax = 1.01\n"),
              HasSubstr("fit the tanks"));
  // Every problem is listed at once.
  const std::string two = error_of(
      "[dispersions.wind_jet_altitude_m]\ndistribution = \"normal\"\nsigma = 3000.0\n"
      "[dispersions.engine_misalignment_yaw_rad]\ndistribution = \"uniform\"\nmin = -0.2\nmax = 0.0\n");
  EXPECT_THAT(two, HasSubstr("2 problems"));
  EXPECT_THAT(two, HasSubstr("dispersions.wind_jet_altitude_m"));
  EXPECT_THAT(two, HasSubstr("dispersions.engine_misalignment_yaw_rad: uniform[-0.2, 0] can draw -0.2"));
}

TEST(MissionDispersions, RejectsAnEngineFailureOfAnEngineTheVehicleLacks) {
  const std::string e = error_of("[events.eo]\nkind = \"engine_failure\"\nprobability = 0.1\nwindow_s = [0.0, 1.0]\nengines = 12\n");
  EXPECT_THAT(e, HasSubstr("campaign.toml:4:1: events.eo.engines = 12: the vehicle 'booster' has 9 engines"));
}

}  // namespace

TEST(DefaultCampaign, AFlatAscentIsCaughtByTheLoadBoundedFlightPathHold) {
  // Run 332 of the default campaign (seed 20261213; run 1995 until session 15, whose navigation
  // changes moved it): an 11 m/s surface wind leans the pitch-over early, and the flight-path-angle
  // hold, limited to 3 deg off the velocity, cannot take it back. MECO comes low and at a dynamic
  // pressure of kilopascals (run 1995: 47 km and 4 kPa instead of 70 km and 0.3 kPa), the flip
  // tumbles against the aerodynamic moment until the RCS gas is gone, and the booster falls to
  // 100 kPa (structural_limit; 7 of 2000 runs in session 15). Allowing the hold 90 kPa deg / qbar
  // (at most 8 deg) low in the ascent keeps the turn on its reference, and the run flies on.
  const std::string root = TOUCHDOWN_SOURCE_DIR;
  const touchdown::core::MissionConfig m = touchdown::core::load_mission(root + "/data/missions/asds.toml");
  ASSERT_GT(m.ascent.gamma_qalpha_max_parad, 0.0);
  const tc::CampaignSpec spec =
      tc::load_campaign(root + "/data/campaigns/default.toml", tc::mission_parameter_registry(m));
  const tc::MissionDispersions d(m, spec, spec.seed);
  const touchdown::core::LaneInputs in = d.lane_inputs(332);
  touchdown::core::MissionConfig unbounded = m;
  unbounded.ascent.gamma_qalpha_max_parad = 0.0;
  touchdown::core::MissionBatch with(m, {in}), without(unbounded, {in});
  with.run();
  without.run();
  const auto t_flip_end = [](const touchdown::core::MissionRecord& r) {
    return r.event_t_s[static_cast<std::size_t>(touchdown::core::MissionEvent::flip_end)];
  };
  // The case itself (if the default campaign changes, pick another run that shows it).
  ASSERT_EQ(without.record(0).outcome, touchdown::core::Outcome::structural_limit) << without.record(0).reason;
  ASSERT_TRUE(std::isnan(t_flip_end(without.record(0))));
  EXPECT_FALSE(std::isnan(t_flip_end(with.record(0))));
  EXPECT_TRUE(with.record(0).touched_down) << touchdown::core::to_string(with.record(0).outcome) << ": "
                                           << with.record(0).reason;
}

TEST(DefaultCampaign, TheDragEstimateIgnoresSidewaysForceBeforeTheEntryBurn) {
  // Run 180 of the default campaign at seed 101: at 65-60 km, as the booster turns to its entry
  // attitude, the RCS and the body's lift add 0.1-0.2 m/s^2 sideways to 0.2-0.3 m/s^2 of drag. The
  // drag estimate took the specific force's magnitude and rose 20 % in the last seconds before the
  // entry burn, which then aimed 600 m long, and the booster came down 168 m off (missed_target,
  // session 7). Measured against the airflow the estimate stays on the drag, and the run lands.
  const std::string root = TOUCHDOWN_SOURCE_DIR;
  const touchdown::core::MissionConfig m = touchdown::core::load_mission(root + "/data/missions/asds.toml");
  const tc::CampaignSpec spec =
      tc::load_campaign(root + "/data/campaigns/default.toml", tc::mission_parameter_registry(m));
  const tc::MissionDispersions d(m, spec, 101);
  touchdown::core::MissionBatch batch(m, {d.lane_inputs(180)});
  batch.run();
  const touchdown::core::MissionRecord& r = batch.record(0);
  // If the default campaign changes, pick another run whose drag estimate jumps before the burn.
  EXPECT_EQ(r.outcome, touchdown::core::Outcome::landed) << touchdown::core::to_string(r.outcome) << ": " << r.reason;
  EXPECT_LT(std::hypot(r.touchdown_north_m, r.touchdown_east_m), 10.0);
}
