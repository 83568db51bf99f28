// `touchdown fly MISSION.toml`: one mission flight (liftoff to touchdown) through the lock-step
// engine as a batch of one lane; trajectory HDF5, optional JSON summary and CZML replay.
#include "fly_mission.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/version.h"
#include "core/mission.h"
#include "post/czml.h"

namespace touchdown::cli {

nlohmann::json mission_record_json(const core::MissionConfig& mission, const core::MissionRecord& r) {
  using nlohmann::json;
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["mission"] = mission.name;
  j["outcome"] = std::string(core::to_string(r.outcome));
  j["reason"] = r.reason;
  if (r.touched_down) {
    const core::TouchdownAssessment& a = r.touchdown;
    j["touchdown"] = {{"miss_m", number(a.miss_m)},
                      {"north_m", number(r.touchdown_north_m)},
                      {"east_m", number(r.touchdown_east_m)},
                      {"v_vertical_mps", number(a.v_vertical_mps)},
                      {"v_horizontal_mps", number(a.v_horizontal_mps)},
                      {"tilt_deg", number(a.tilt_deg)},
                      {"rate_dps", number(a.rate_dps)},
                      {"tips_on_deck", a.tips_on_deck},
                      {"t_s", number(r.event_t_s[static_cast<std::size_t>(core::MissionEvent::touchdown)])}};
  } else {
    j["touchdown"] = nullptr;
  }
  j["t_end_s"] = number(r.t_end_s);
  j["propellant_left_kg"] = number(r.propellant_left_kg);
  j["rcs_gas_left_kg"] = number(r.rcs_gas_left_kg);
  j["max_qbar_pa"] = number(r.max_qbar_pa);
  j["t_max_qbar_s"] = number(r.t_max_qbar_s);
  j["max_qbar_ascent_pa"] = number(r.max_qbar_ascent_pa);
  j["t_max_qbar_ascent_s"] = number(r.t_max_qbar_ascent_s);
  j["max_axial_g"] = number(r.max_axial_g);
  j["t_max_axial_g_s"] = number(r.t_max_axial_g_s);
  j["nav_error_at_touchdown_m"] = number(r.nav_error_at_touchdown_m);
  j["wind_forecast_correction_north_mps"] = number(r.wind_forecast_correction_N_mps.x());
  j["wind_forecast_correction_east_mps"] = number(r.wind_forecast_correction_N_mps.y());
  // Events in time order (stable for equal times: enumeration order).
  std::vector<std::pair<double, int>> order;
  for (int e = 0; e < core::kNumMissionEvents; ++e)
    if (std::isfinite(r.event_t_s[static_cast<std::size_t>(e)])) order.emplace_back(r.event_t_s[static_cast<std::size_t>(e)], e);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  json events = json::array();
  for (const auto& [t, e] : order)
    events.push_back({{"name", core::to_string(static_cast<core::MissionEvent>(e))}, {"t_s", t}});
  j["events"] = events;
  j["log"] = r.event_notes;
  return j;
}

std::vector<std::string> mission_phase_names() {
  std::vector<std::string> names;
  for (int p = 0; p < static_cast<int>(core::MissionPhase::kCount); ++p)
    names.emplace_back(core::to_string(static_cast<core::MissionPhase>(p)));
  return names;
}

post::TrajectoryColumns to_post_columns(const core::TrajectoryRecorder& traj) {
  post::TrajectoryColumns columns;
  for (std::size_t c = 0; c < traj.columns().size(); ++c)
    columns.columns.push_back({traj.columns()[c].name, traj.columns()[c].units, traj.column(c)});
  return columns;
}

post::CzmlOptions mission_czml_options(const core::MissionConfig& mission, const std::string& name) {
  post::CzmlOptions options;
  options.document_name = name;
  options.phase_names = mission_phase_names();
  post::CzmlTarget target;
  target.lat_deg = mission.target.lat_rad * 180.0 / std::numbers::pi;
  target.lon_deg = mission.target.lon_rad * 180.0 / std::numbers::pi;
  target.alt_m = mission.target.alt_m;
  target.radius_m = mission.deck.shape == core::DeckShape::circle ? 0.5 * mission.deck.diameter_m
                                                                   : 0.5 * mission.deck.length_m;
  target.name = mission.target.name.empty() ? "Target" : mission.target.name;
  options.target = target;
  options.clock_multiplier = 10.0;
  return options;
}

int run_fly_mission(const FlyMissionOptions& o) {
  core::MissionConfig mission = core::load_mission(o.input);
  if (!o.nav_mode.empty()) mission.navigation.mode = core::parse_nav_mode(o.nav_mode, "--nav");
  for (const std::string& spec : o.fail_engines) {
    // ENGINE@T_S, e.g. 3@60
    const auto at = spec.find('@');
    char* end = nullptr;
    const long engine = at == std::string::npos ? 0 : std::strtol(spec.substr(0, at).c_str(), &end, 10);
    const double t_s = at == std::string::npos ? -1.0 : std::strtod(spec.substr(at + 1).c_str(), nullptr);
    const int n_engines = static_cast<int>(mission.vehicle().engines.p_BoGimbal_B_m.size());
    if (at == std::string::npos || engine < 1 || engine > n_engines || !(t_s >= 0.0) || !std::isfinite(t_s))
      throw InputError("--fail-engine " + spec + ": expected ENGINE@T_S with ENGINE in 1.." + std::to_string(n_engines) +
                       " and T_S >= 0 (e.g. 3@60)");
    mission.failures.push_back({static_cast<int>(engine) - 1, t_s});
  }
  core::MissionOptions options;
  options.record_trajectory = {true};
  core::MissionBatch batch(mission, {core::LaneInputs{}}, options);
  batch.run();
  const core::MissionRecord& r = batch.record(0);
  const core::TrajectoryRecorder& traj = *batch.trajectory(0);
  traj.write_hdf5(o.output_h5, mission.config_text,
                  {{"source_file", mission.source_file},
                   {"outcome", std::string(core::to_string(r.outcome))},
                   {"phase_legend", nlohmann::json(mission_phase_names()).dump()}});
  if (!o.output_csv.empty()) traj.write_csv(o.output_csv);
  const nlohmann::json summary = mission_record_json(mission, r);
  if (!o.output_json.empty()) write_text_atomically(o.output_json, summary.dump(2) + "\n");
  if (!o.output_czml.empty())
    post::write_czml(o.output_czml, to_post_columns(traj), mission_czml_options(mission, mission.name));

  // Human summary.
  std::printf("mission %s: %s (%s)\n", mission.name.c_str(), std::string(core::to_string(r.outcome)).c_str(),
              r.reason.empty() ? "all landed criteria met" : r.reason.c_str());
  if (r.touched_down) {
    const core::TouchdownAssessment& a = r.touchdown;
    std::printf("touchdown at t = %.2f s: miss %.2f m, vertical %.2f m/s, horizontal %.2f m/s, tilt %.2f deg, rate %.2f deg/s\n",
                r.t_end_s, a.miss_m, a.v_vertical_mps, a.v_horizontal_mps, a.tilt_deg, a.rate_dps);
  }
  std::printf("propellant left %.0f kg, max qbar %.0f Pa at %.1f s, max axial load %.2f g, nav error %.2f m\n",
              r.propellant_left_kg, r.max_qbar_pa, r.t_max_qbar_s, r.max_axial_g, r.nav_error_at_touchdown_m);
  if (o.verbose)
    for (const std::string& line : r.event_notes) std::printf("  %s\n", line.c_str());
  std::printf("trajectory: %s%s%s%s%s\n", o.output_h5.c_str(), o.output_json.empty() ? "" : ", ", o.output_json.c_str(),
              o.output_czml.empty() ? "" : ", ", o.output_czml.c_str());
  return 0;
}

}  // namespace touchdown::cli
