#include "campaigns/campaign_runner.h"

#include <omp.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <exception>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>

#include "aerodb/sha256.h"
#include "common/error.h"
#include "core/vehicle_config.h"

namespace touchdown::campaigns {
namespace fs = std::filesystem;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Stop requests: one flag for the signal handler, request_campaign_stop() and the test hook.

std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

extern "C" void touchdown_campaign_stop_handler(int sig) {
  if (g_signals.fetch_add(1) >= 1) {  // second signal: terminate now (committed chunks are safe)
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_stop.store(true);
  static const char kMessage[] =
      "\ntouchdown: stopping after the chunks in flight (again to abort; --resume continues)\n";
  const ssize_t ignored = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  (void)ignored;
}

/// Installs the SIGINT/SIGTERM handlers for its lifetime and restores the previous ones.
class SignalGuard {
 public:
  explicit SignalGuard(bool install) : installed_(install) {
    if (!installed_) return;
    struct sigaction action {};
    action.sa_handler = touchdown_campaign_stop_handler;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~SignalGuard() {
    if (!installed_) return;
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  bool installed_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// ---------------------------------------------------------------------------------------------
// Small helpers.

std::string format_number(double v, int precision = 6) {
  std::ostringstream o;
  o.precision(precision);
  o << v;
  return o.str();
}

std::string read_binary(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot read the file to record its SHA-256");
  std::string bytes;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) bytes.append(buffer, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw InputError(path.string() + ": read error while computing its SHA-256");
  return bytes;
}

std::uint64_t parse_u64(std::string_view text, bool& ok) {
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  ok = ec == std::errc() && end == text.data() + text.size() && !text.empty();
  return value;
}

/// Registry for reading a campaign file whose mission could not be determined: the real
/// registry's names with a 9-engine vehicle, so that parse_campaign reports the file's problems.
ParameterRegistry fallback_registry() {
  core::MissionConfig dummy;
  dummy.environment.vehicle.engines.p_BoGimbal_B_m.resize(9);
  return mission_parameter_registry(dummy);
}

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long total = std::lround(s);
  char text[32];
  if (total >= 3600)
    std::snprintf(text, sizeof text, "%ldh%02ldm", total / 3600, (total / 60) % 60);
  else if (total >= 60)
    std::snprintf(text, sizeof text, "%ldm%02lds", total / 60, total % 60);
  else
    std::snprintf(text, sizeof text, "%lds", total);
  return text;
}

// ---------------------------------------------------------------------------------------------
// The per-run record: output columns after the draw columns, in this order (fill_result_row
// writes by position, so the two lists below must stay in the same order).

std::vector<ResultColumn> output_columns() {
  std::vector<std::string> outcome_names;
  for (core::Outcome o : core::kAllOutcomes) outcome_names.emplace_back(core::to_string(o));
  std::vector<ResultColumn> c = {
      category_column("outcome", outcome_names, "outcome class (core/outcome.h)"),
      text_column("reason", kReasonBytes, "why the run ended with its outcome (empty when landed)"),
      int64_column("touched_down", "1", "1 if a leg tip (or the booster) reached the ground or deck, else 0"),
      float64_column("touchdown_north_m", "m", "footprint centre north of the run's target (deck centre) at first contact", "T"),
      float64_column("touchdown_east_m", "m", "footprint centre east of the run's target (deck centre) at first contact", "T"),
      float64_column("miss_distance_m", "m", "horizontal distance of the footprint centre from the target at first contact"),
      float64_column("touchdown_v_vertical_mps", "m/s", "downward speed of Bcm at first contact"),
      float64_column("touchdown_v_horizontal_mps", "m/s", "horizontal speed of Bcm relative to the deck at first contact"),
      float64_column("touchdown_tilt_deg", "deg", "angle of the body axis from the vertical at first contact"),
      float64_column("touchdown_rate_dps", "deg/s", "angular rate magnitude at first contact"),
      int64_column("touchdown_tips_on_deck", "1", "leg tips on the deck at first contact (-1: no contact)"),
      float64_column("touchdown_deck_margin_m", "m", "smallest distance of a leg tip inside the deck edge (< 0: off)"),
      float64_column("tip_over_energy_ratio", "1", "tip-over criterion: rotational energy / energy to tip (>= 1 tips over)"),
      float64_column("t_end_s", "s", "mission time at the end of the run"),
      float64_column("propellant_left_kg", "kg", "LOX + RP-1 left at the end"),
      float64_column("rcs_gas_left_kg", "kg", "RCS gas left at the end"),
      float64_column("max_qbar_pa", "Pa", "largest dynamic pressure in flight"),
      float64_column("t_max_qbar_s", "s", "time of the largest dynamic pressure"),
      float64_column("max_axial_g", "1", "largest axial specific force in units of g0 = 9.80665 m/s^2"),
      float64_column("t_max_axial_g_s", "s", "time of the largest axial specific force"),
      float64_column("nav_error_at_touchdown_m", "m", "navigation position error |p_est - p_true| at the end"),
      float64_column("wind_forecast_correction_north_mps", "m/s",
                     "north wind the in-flight estimate added to the run's forecast (0 without it; tends to minus the forecast error)"),
      float64_column("wind_forecast_correction_east_mps", "m/s", "east wind the in-flight estimate added to the run's forecast"),
  };
  for (int e = 0; e < core::kNumMissionEvents; ++e) {
    const std::string name = core::to_string(static_cast<core::MissionEvent>(e));
    c.push_back(float64_column("t_" + name + "_s", "s", "time of the mission event '" + name + "' (NaN: did not happen)"));
  }
  return c;
}

std::size_t n_output_columns() {
  static const std::size_t n = output_columns().size();
  return n;
}

// ---------------------------------------------------------------------------------------------
// Progress display (main thread only).

class Progress {
 public:
  Progress(ProgressStyle style, double interval_s, std::string prefix, std::uint64_t planned, std::uint64_t done0)
      : interval_s_(interval_s), prefix_(std::move(prefix)), planned_(planned), done0_(done0) {
    if (style == ProgressStyle::automatic) style = ::isatty(STDERR_FILENO) ? ProgressStyle::bar : ProgressStyle::log;
    style_ = style;
    start_ = last_ = std::chrono::steady_clock::now();
  }

  void update(std::uint64_t done, std::uint64_t landed, bool final_line) {
    if (style_ == ProgressStyle::quiet) return;
    const auto now = std::chrono::steady_clock::now();
    const double since_last = std::chrono::duration<double>(now - last_).count();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double due = style_ == ProgressStyle::bar ? 0.2 : interval_s_;
    if (!final_line && since_last < due) return;
    last_ = now;
    const double rate = elapsed > 0 ? static_cast<double>(done - done0_) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(planned_ - std::min(done, planned_)) / rate : kNaN;
    const double percent = planned_ > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(planned_) : 100.0;
    const double landed_percent = done > 0 ? 100.0 * static_cast<double>(landed) / static_cast<double>(done) : 0.0;
    char stats[256];
    std::snprintf(stats, sizeof stats, "%llu/%llu runs (%.1f %%), %.1f runs/s, ETA %s, landed %llu (%.2f %%)",
                  static_cast<unsigned long long>(done), static_cast<unsigned long long>(planned_), percent, rate,
                  duration_text(eta).c_str(), static_cast<unsigned long long>(landed), landed_percent);
    if (style_ == ProgressStyle::bar) {
      constexpr int kWidth = 28;
      const int filled = static_cast<int>(std::lround(kWidth * std::min(1.0, percent / 100.0)));
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.append(static_cast<std::size_t>(kWidth - filled), '.');
      std::fprintf(stderr, "\r%s[%s] %s\033[K%s", prefix_.c_str(), bar.c_str(), stats, final_line ? "\n" : "");
    } else {
      std::fprintf(stderr, "%scampaign: %s\n", prefix_.c_str(), stats);
    }
    std::fflush(stderr);
  }

 private:
  ProgressStyle style_ = ProgressStyle::log;
  double interval_s_;
  std::string prefix_;
  std::uint64_t planned_, done0_;
  std::chrono::steady_clock::time_point start_, last_;
};

// ---------------------------------------------------------------------------------------------
// Chunks.

struct TrajectoryRows {
  std::uint64_t i_run = 0;
  std::size_t n_samples = 0;
  std::vector<double> row_major;
};

struct ChunkResult {
  ResultsChunk rows;
  std::vector<std::uint8_t> outcomes;  // per row
  std::vector<TrajectoryRows> trajectories;
  explicit ChunkResult(const std::vector<ResultColumn>& columns) : rows(columns) {}
};

/// Flies the runs `runs` as one batch and returns their rows (any thread).
std::unique_ptr<ChunkResult> fly_chunk(const Campaign& c, const std::vector<ResultColumn>& columns,
                                       const std::vector<std::uint64_t>& runs) {
  const std::size_t n = runs.size();
  const DispersionSampler& sampler = c.dispersions->sampler();
  std::vector<double> draws(n * sampler.n_columns());
  std::vector<core::LaneInputs> lanes;
  lanes.reserve(n);
  core::MissionOptions options;
  options.output_rate_hz = c.decimate_hz;
  options.record_trajectory.assign(n, false);
  for (std::size_t k = 0; k < n; ++k) {
    const std::span<double> row(draws.data() + k * sampler.n_columns(), sampler.n_columns());
    sampler.sample_run(runs[k], row);
    lanes.push_back(c.dispersions->lane_inputs(runs[k], row));
    options.record_trajectory[k] = c.trajectories.includes(runs[k]);
  }
  core::MissionBatch batch(c.mission, std::move(lanes), options);
  batch.run();
  auto result = std::make_unique<ChunkResult>(columns);
  result->rows.resize(n);
  result->outcomes.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const int lane = static_cast<int>(k);
    const core::MissionRecord& record = batch.record(lane);
    result->rows.run_index()[k] = runs[k];
    fill_result_row(c, runs[k], std::span<const double>(draws.data() + k * sampler.n_columns(), sampler.n_columns()),
                    record, result->rows, k);
    result->outcomes[k] = static_cast<std::uint8_t>(record.outcome);
    if (const core::TrajectoryRecorder* t = batch.trajectory(lane)) {
      TrajectoryRows rows;
      rows.i_run = runs[k];
      rows.n_samples = t->rows();
      const std::size_t n_columns = t->columns().size();
      rows.row_major.resize(rows.n_samples * n_columns);
      for (std::size_t col = 0; col < n_columns; ++col) {
        const std::vector<double>& values = t->column(col);
        for (std::size_t r = 0; r < rows.n_samples; ++r) rows.row_major[r * n_columns + col] = values[r];
      }
      result->trajectories.push_back(std::move(rows));
    }
  }
  return result;
}

/// Outcome counts per round (the adaptive rule needs the landed count of each prefix of rounds).
struct Tally {
  std::uint64_t round_runs;  // runs per round (n_runs when not adaptive)
  std::vector<std::uint64_t> done, landed;  // per round
  std::array<std::uint64_t, core::kNumOutcomes> outcomes{};
  std::uint64_t total_done = 0;

  Tally(std::uint64_t n_runs, std::uint64_t per_round)
      : round_runs(per_round), done((n_runs + per_round - 1) / per_round, 0), landed(done.size(), 0) {}
  void add(std::uint64_t i_run, std::uint8_t outcome) {
    const std::size_t r = static_cast<std::size_t>(i_run / round_runs);
    ++done[r];
    ++total_done;
    if (outcome < core::kNumOutcomes) ++outcomes[outcome];
    if (outcome == static_cast<std::uint8_t>(core::Outcome::landed)) ++landed[r];
  }
  std::uint64_t landed_total() const { return outcomes[static_cast<std::size_t>(core::Outcome::landed)]; }
};

}  // namespace

// =============================================================================================
// Parsing of the command-line forms.

TrajectorySelection parse_trajectory_selection(std::string_view text, const std::string& where) {
  if (text == "none") return {TrajectoryOutput::none, 0};
  if (text == "all") return {TrajectoryOutput::all, 0};
  if (text.substr(0, 7) == "sample:") {
    bool ok = false;
    const std::uint64_t k = parse_u64(text.substr(7), ok);
    if (ok && k >= 1) return {TrajectoryOutput::sample, k};
  }
  throw InputError(where + " = '" + std::string(text) + "': expected none, all or sample:K with K an integer >= 1");
}

std::string to_string(const TrajectorySelection& s) {
  switch (s.mode) {
    case TrajectoryOutput::none: return "none";
    case TrajectoryOutput::all: return "all";
    case TrajectoryOutput::sample: return "sample:" + std::to_string(s.sample_runs);
  }
  return "none";
}

ShardSpec parse_shard(std::string_view text, const std::string& where) {
  const auto slash = text.find('/');
  bool ok_k = false, ok_n = false;
  if (slash != std::string_view::npos) {
    const std::uint64_t k = parse_u64(text.substr(0, slash), ok_k);
    const std::uint64_t n = parse_u64(text.substr(slash + 1), ok_n);
    if (ok_k && ok_n && n >= 1 && k < n) return {k, n};
  }
  throw InputError(where + " = '" + std::string(text) +
                   "': expected K/N with integers N >= 1 and 0 <= K < N (shard K flies the runs i with i % N == K)");
}

// =============================================================================================
// Loading.

Campaign load_mission_campaign(const fs::path& campaign_file, const CampaignOverrides& overrides) {
  const std::string file = campaign_file.string();
  const std::string text = core::read_text_file(campaign_file);
  const fs::path base_dir = campaign_file.parent_path();
  // The mission names the parameters, so it is loaded first.
  std::optional<std::string> mission_key;
  try {
    const toml::table root = toml::parse(text, file);
    if (auto m = root["mission"].value<std::string>()) mission_key = *m;
  } catch (const toml::parse_error&) {
  }
  Campaign c;
  if (overrides.mission_file) {
    // The command line's mission replaces the file's (which may then be absent).
    if (overrides.mission_file->empty()) throw InputError("--mission: empty path (expected a mission TOML file)");
    try {
      c.mission = core::load_mission(*overrides.mission_file);
    } catch (const InputError& e) {
      throw InputError("--mission " + *overrides.mission_file + ": " + e.what());
    }
    c.mission_override = overrides.mission_file;
  } else {
    if (!mission_key) {
      parse_campaign(text, file, fallback_registry(), base_dir);  // throws, listing the file's problems
      throw InputError(file + ": mission: missing (the base mission file, e.g. mission = \"../missions/asds.toml\")");
    }
    fs::path mission_path(*mission_key);
    if (mission_path.is_relative()) mission_path = base_dir / mission_path;
    try {
      c.mission = core::load_mission(mission_path);
    } catch (const InputError& e) {
      throw InputError(file + ": mission = \"" + *mission_key + "\": " + e.what());
    }
  }
  c.spec = parse_campaign(text, file, mission_parameter_registry(c.mission), base_dir);

  IssueList issues("command line");
  c.n_runs = c.spec.n_runs;
  c.seed = c.spec.seed;
  if (overrides.n_runs) {
    if (*overrides.n_runs < 1) issues.add("--runs = " + std::to_string(*overrides.n_runs) + ": must be >= 1");
    c.n_runs = *overrides.n_runs;
  }
  if (overrides.seed) {
    if (*overrides.seed > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      issues.add("--seed = " + std::to_string(*overrides.seed) + ": must be in [0, 2^63 - 1]");
    c.seed = *overrides.seed;
  }
  c.trajectories = {c.spec.output.trajectories, c.spec.output.sample_runs};
  if (overrides.trajectories) c.trajectories = *overrides.trajectories;
  c.decimate_hz = overrides.decimate_hz ? *overrides.decimate_hz : c.spec.output.decimate_hz;
  const double step_rate_hz = 1.0 / c.mission.run.step_s;
  if (!(std::isfinite(c.decimate_hz) && c.decimate_hz > 0 && c.decimate_hz <= step_rate_hz * (1 + 1e-9)))
    issues.add(std::string(overrides.decimate_hz ? "--decimate-hz" : file + ": output.decimate_hz") + " = " +
               format_number(c.decimate_hz) + ": must be > 0 and at most the mission's step rate " +
               format_number(step_rate_hz) + " Hz");
  if (overrides.until_ci) {
    const double x = *overrides.until_ci;
    if (!(std::isfinite(x) && x > 0 && x < 1))
      issues.add("--until-ci = " + format_number(x) + ": must be a width in (0, 1) (e.g. 0.01 for +-0.5 %)");
    c.until_ci = x;
  }
  if (overrides.ci_check_runs) {
    if (*overrides.ci_check_runs < 1) issues.add("--ci-check-runs = 0: must be >= 1");
    if (!overrides.until_ci) issues.add("--ci-check-runs applies only with --until-ci");
    c.ci_check_runs = std::max<std::uint64_t>(1, *overrides.ci_check_runs);
  }
  issues.throw_if_any();

  c.dispersions = std::make_shared<MissionDispersions>(c.mission, c.spec, c.seed);
  // Column names must not collide with the outputs (an event named like an output column).
  {
    IssueList clash(file);
    std::vector<std::string> outputs;
    for (const ResultColumn& col : output_columns()) outputs.push_back(col.name);
    for (const std::string& name : c.dispersions->result_column_names())
      if (std::find(outputs.begin(), outputs.end(), name) != outputs.end() || name == "run_index")
        clash.add(file + ": draw column '" + name + "' has the name of a per-run output column: rename the event");
    clash.throw_if_any();
  }
  const core::VehicleConfig& v = c.mission.vehicle();
  if (!v.aero_database_path.empty()) c.aero_db_sha256 = aerodb::sha256_hex(read_binary(v.aero_database_path));
  if (v.grid_fins && !v.grid_fins->table_path.empty())
    c.grid_fin_db_sha256 = aerodb::sha256_hex(read_binary(v.grid_fins->table_path));
  return c;
}

// =============================================================================================
// Schema, metadata, records.

ResultsSchema campaign_results_schema(const Campaign& c) {
  ResultsSchema schema;
  const auto& draws = c.dispersions->columns();
  const auto& names = c.dispersions->result_column_names();
  for (std::size_t k = 0; k < draws.size(); ++k)
    schema.columns.push_back(float64_column(names[k], draws[k].unit,
                                            std::string(draws[k].dispersed ? "dispersion draw '" : "nominal (not dispersed) '") +
                                                draws[k].name + "'"));
  for (ResultColumn& col : output_columns()) schema.columns.push_back(std::move(col));
  if (c.trajectories.any()) {
    const core::VehicleConfig& v = c.mission.vehicle();
    const int n_engines = static_cast<int>(v.engines.p_BoGimbal_B_m.size());
    const int n_fins = v.grid_fins ? v.grid_fins->count : 0;
    schema.trajectory_columns = core::mission_columns(n_engines, n_fins);
  }
  return schema;
}

ResultsMetadata campaign_results_metadata(const Campaign& c, ShardSpec shard,
                                          std::vector<std::pair<std::string, std::string>> notes) {
  ResultsMetadata m;
  m.campaign_toml = c.spec.config_text;
  m.mission_toml = c.mission.config_text;
  m.vehicle_toml = c.mission.vehicle().config_text;
  m.aero_db_sha256 = c.aero_db_sha256;
  m.master_seed = c.seed;
  m.n_runs = c.n_runs;
  m.shard_count = shard.count;
  m.shard_index = shard.index;
  for (core::Outcome o : core::kAllOutcomes) m.outcome_classes.emplace_back(core::to_string(o));
  m.settings = {{"trajectories", to_string(c.trajectories)},
                {"decimate_hz", format_number(c.decimate_hz, 17)},
                {"until_ci", c.until_ci ? format_number(*c.until_ci, 17) : std::string("none")},
                {"ci_check_runs", c.until_ci ? std::to_string(c.ci_check_runs) : std::string("none")},
                {"grid_fin_db_sha256", c.grid_fin_db_sha256.empty() ? std::string("none") : c.grid_fin_db_sha256},
                {"shard_scheme", "i % shard_count == shard_index"}};
  // Only when given: files of campaigns flown on their own mission keep the settings they had.
  if (c.mission_override) m.settings.emplace_back("mission_file", *c.mission_override);
  m.notes = std::move(notes);
  m.notes.emplace_back("campaign_file", c.spec.source_file);
  m.notes.emplace_back("mission_file", c.mission.source_file);
  m.notes.emplace_back("vehicle_file", c.mission.vehicle().source_file);
  m.notes.emplace_back("aero_db_file", c.mission.vehicle().aero_database_path);
  return m;
}

void fill_result_row(const Campaign& c, std::uint64_t /*i_run*/, std::span<const double> draws,
                     const core::MissionRecord& r, ResultsChunk& chunk, std::size_t row) {
  const std::size_t n_draws = c.dispersions->columns().size();
  TOUCHDOWN_CHECK(draws.size() == n_draws, draws.size(), n_draws);
  TOUCHDOWN_CHECK(chunk.columns().size() == n_draws + n_output_columns(), chunk.columns().size());
  for (std::size_t k = 0; k < n_draws; ++k) chunk.float64(k)[row] = draws[k];
  std::size_t col = n_draws;
  auto f64 = [&](double v) { chunk.float64(col++)[row] = v; };
  auto i64 = [&](std::int64_t v) { chunk.int64(col++)[row] = v; };
  const core::TouchdownAssessment& a = r.touchdown;
  const bool td = r.touched_down;
  chunk.category(col++)[row] = static_cast<std::uint8_t>(r.outcome);
  chunk.text(col++)[row] = r.reason;
  i64(td ? 1 : 0);
  f64(td ? r.touchdown_north_m : kNaN);
  f64(td ? r.touchdown_east_m : kNaN);
  f64(td ? a.miss_m : kNaN);
  f64(td ? a.v_vertical_mps : kNaN);
  f64(td ? a.v_horizontal_mps : kNaN);
  f64(td ? a.tilt_deg : kNaN);
  f64(td ? a.rate_dps : kNaN);
  i64(td ? a.tips_on_deck : -1);
  f64(td ? a.deck_margin_m : kNaN);
  f64(td ? a.tip_over.energy_ratio : kNaN);
  f64(r.t_end_s);
  f64(r.propellant_left_kg);
  f64(r.rcs_gas_left_kg);
  f64(r.max_qbar_pa);
  f64(r.t_max_qbar_s);
  f64(r.max_axial_g);
  f64(r.t_max_axial_g_s);
  f64(r.nav_error_at_touchdown_m);
  f64(r.wind_forecast_correction_N_mps.x());
  f64(r.wind_forecast_correction_N_mps.y());
  for (int e = 0; e < core::kNumMissionEvents; ++e) f64(r.event_t_s[static_cast<std::size_t>(e)]);
  TOUCHDOWN_CHECK(col == chunk.columns().size(), col, chunk.columns().size());
}

core::MissionRecord fly_run_alone(const Campaign& c, std::uint64_t i_run, core::TrajectoryRecorder* trajectory) {
  TOUCHDOWN_CHECK(i_run < c.n_runs, i_run, c.n_runs);
  core::MissionOptions options;
  options.output_rate_hz = c.decimate_hz;
  options.record_trajectory = {trajectory != nullptr};
  core::MissionBatch batch(c.mission, {c.dispersions->lane_inputs(i_run)}, options);
  batch.run();
  if (trajectory) *trajectory = *batch.trajectory(0);
  return batch.record(0);
}

WilsonInterval wilson_interval_95(std::uint64_t successes, std::uint64_t n) {
  TOUCHDOWN_CHECK(n >= 1 && successes <= n, successes, n);
  constexpr double z = 1.959963984540054;  // Phi^-1(0.975)
  const double nd = static_cast<double>(n);
  const double p = static_cast<double>(successes) / nd;
  const double z2n = z * z / nd;
  const double centre = (p + 0.5 * z2n) / (1.0 + z2n);
  const double half = z * std::sqrt(p * (1.0 - p) / nd + z * z / (4.0 * nd * nd)) / (1.0 + z2n);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

void request_campaign_stop() { g_stop.store(true); }
bool campaign_stop_requested() { return g_stop.load(); }

std::string summary_line(const RunnerSummary& s) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(2);
  o << s.n_done << " of " << s.n_planned << " runs done";
  if (s.n_done > 0) {
    const WilsonInterval w = wilson_interval_95(s.n_landed(), s.n_done);
    o << ": " << s.n_landed() << " landed (" << 100.0 * static_cast<double>(s.n_landed()) / static_cast<double>(s.n_done)
      << " %, Wilson 95 % [" << 100.0 * w.lower << ", " << 100.0 * w.upper << "] %)";
    bool first = true;
    for (core::Outcome out : core::kAllOutcomes) {
      const std::uint64_t k = s.outcome_counts[static_cast<std::size_t>(out)];
      if (out == core::Outcome::landed || k == 0) continue;
      o << (first ? "; " : ", ") << k << " " << core::to_string(out);
      first = false;
    }
  }
  o << "; " << s.n_flown << " flown now in ";
  o.precision(1);
  o << s.wall_s << " s on " << s.threads << (s.threads == 1 ? " thread" : " threads");
  if (s.wall_s > 0 && s.n_flown > 0) o << " (" << static_cast<double>(s.n_flown) / s.wall_s << " runs/s)";
  if (s.stopped_by_ci) o << "; stopped by --until-ci (width " << std::setprecision(4) << s.ci_width << ")";
  return o.str();
}

// =============================================================================================
// The runner.

std::size_t balanced_chunk_lanes(std::uint64_t runs_left, std::span<const ThreadLoad> loads, std::size_t me,
                                 double now_s, std::size_t chunk_lanes) {
  TOUCHDOWN_CHECK(me < loads.size(), me, loads.size());
  if (runs_left == 0) return 0;
  // Each thread's seconds per run and the time it is free again.
  double sum_rate = 0.0;
  int n_rated = 0;
  for (const ThreadLoad& l : loads)
    if (l.s_per_run > 0.0) sum_rate += l.s_per_run, ++n_rated;
  const double fallback = n_rated > 0 ? sum_rate / n_rated : 1.0;  // no rate yet: one run per unit of time
  struct Free {
    double at, s_per_run;
  };
  std::vector<Free> free(loads.size());
  for (std::size_t j = 0; j < loads.size(); ++j) {
    const ThreadLoad& l = loads[j];
    const double spr = l.s_per_run > 0.0 ? l.s_per_run : fallback;
    double at = now_s;
    if (j != me && l.lanes > 0)
      at = n_rated > 0 ? std::max(now_s, l.started_s + static_cast<double>(l.lanes) * spr)
                       : now_s + static_cast<double>(l.lanes) * spr;
    free[j] = {at, spr};
  }
  // The common end time T: runs_left = sum over the threads free before T of (T - at) / s_per_run.
  std::vector<Free> sorted = free;
  std::sort(sorted.begin(), sorted.end(), [](const Free& a, const Free& b) { return a.at < b.at; });
  double rate_sum = 0.0, weighted_at = 0.0, end_s = now_s;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    rate_sum += 1.0 / sorted[k].s_per_run;
    weighted_at += sorted[k].at / sorted[k].s_per_run;
    end_s = (static_cast<double>(runs_left) + weighted_at) / rate_sum;
    if (k + 1 == sorted.size() || end_s <= sorted[k + 1].at) break;
  }
  const double mine = (end_s - now_s) / free[me].s_per_run;
  // Whole blocks, to the nearest: rounding up by most of a block overloads a slow thread, and what
  // rounding down leaves over is taken by the first thread free.
  const double block = static_cast<double>(kMinChunkLanes);
  std::uint64_t share = mine > block ? static_cast<std::uint64_t>(std::max(1.0, std::round(mine / block))) * kMinChunkLanes
                                     : static_cast<std::uint64_t>(std::max(1.0, std::ceil(mine - 1e-9)));
  share = std::min<std::uint64_t>(share, runs_left);
  return static_cast<std::size_t>(std::min<std::uint64_t>(share, chunk_lanes));
}

RunnerSummary run_campaign(const Campaign& c, const RunnerOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.chunk_lanes < 1) throw InputError("--chunk-lanes = 0: must be >= 1");
  if (o.shard.count < 1 || o.shard.index >= o.shard.count)
    throw InputError("--shard " + std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count) + ": expected 0 <= K < N");
  if (c.until_ci && o.shard.count > 1 && !o.round_reduce)
    throw InputError("--until-ci needs the outcome of every run so far and cannot be combined with --shard: run the "
                     "adaptive campaign in one process, or on MPI ranks (mpirun), which share the count after every round");
  const int threads = o.threads > 0 ? o.threads : std::max(1, omp_get_max_threads());
  const ResultsSchema schema = campaign_results_schema(c);
  const ResultsMetadata meta = campaign_results_metadata(c, o.shard, o.notes);
  const std::uint64_t round_runs = c.until_ci ? c.ci_check_runs : c.n_runs;
  Tally tally(c.n_runs, round_runs);

  g_stop.store(false);
  g_signals.store(0);
  SignalGuard guard(o.handle_signals);

  // Open the file; when resuming, count what it holds first (the reader sees the committed rows,
  // which are exactly the rows resume() keeps).
  ResultsWriterOptions wo;
  wo.sync_to_disk = o.sync_to_disk;
  std::error_code ec;
  const bool resuming = o.resume && fs::exists(o.output, ec);
  if (resuming) {
    const ResultsReader reader = ResultsReader::open(o.output);
    constexpr std::uint64_t kBlock = 65536;
    const bool has_outcome = reader.has_column("outcome");
    for (std::uint64_t row = 0; has_outcome && row < reader.n_rows(); row += kBlock) {
      const std::uint64_t n = std::min(kBlock, reader.n_rows() - row);
      const auto runs = reader.run_index_rows(row, n);
      const auto outcomes = reader.category_rows("outcome", row, n);
      for (std::size_t k = 0; k < runs.size(); ++k)
        if (runs[k] < c.n_runs) tally.add(runs[k], outcomes[k]);
    }
  }
  ResultsWriter writer = resuming ? ResultsWriter::resume(o.output, schema, meta, wo)
                                  : ResultsWriter::create(o.output, schema, meta, wo);
  if (writer.n_rows() != tally.total_done)  // the writer is the authority; they agree by construction
    throw WorkError(o.output.string() + ": resumed " + std::to_string(writer.n_rows()) + " rows but counted " +
                    std::to_string(tally.total_done));

  RunnerSummary s;
  s.threads = threads;
  s.n_planned = o.shard.runs_in(c.n_runs);
  s.n_resumed = tally.total_done;
  Progress progress(o.progress, o.log_interval_s, o.progress_prefix, s.n_planned, tally.total_done);
  const std::vector<ResultColumn>& columns = schema.columns;

  std::uint64_t chunks_committed = 0;
  bool stopped_by_ci = false;
  double ci_width = kNaN;
  std::exception_ptr error;
  if (!writer.finished()) {
    // With round_reduce every round ends in the collective, so a stop between rounds is only acted
    // on there (the round's workers see it and return at once).
    for (std::uint64_t begin = 0; begin < c.n_runs && (o.round_reduce || !g_stop.load()) && !error; begin += round_runs) {
      const std::uint64_t end = std::min(c.n_runs, begin + round_runs);
      // Work of the round: runs of the shard in [begin, end) not in the file.
      const RunSet done_before = writer.completed();  // a copy: the workers read it while the main thread writes
      std::mutex cursor_mutex;
      std::uint64_t cursor = begin + (o.shard.index + o.shard.count - begin % o.shard.count) % o.shard.count;
      // The end-of-round balancing's view (under cursor_mutex): each thread's chunk in flight and
      // its seconds per run so far.
      std::vector<ThreadLoad> loads(static_cast<std::size_t>(threads));
      std::vector<double> flown_s(loads.size(), 0.0), flown_runs(loads.size(), 0.0);
      const auto now_s = [] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
      };
      auto grab = [&](std::vector<std::uint64_t>& runs, int thread) {
        runs.clear();
        std::lock_guard<std::mutex> lock(cursor_mutex);
        const double now = now_s();
        const std::size_t me = static_cast<std::size_t>(thread);
        ThreadLoad& mine = loads[me];
        if (mine.lanes > 0) {  // the chunk this thread has just flown (and, on the main thread, written)
          flown_s[me] += now - mine.started_s;
          flown_runs[me] += static_cast<double>(mine.lanes);
          mine.s_per_run = flown_s[me] / flown_runs[me];
          mine.lanes = 0;
        }
        const std::uint64_t left = cursor < end ? (end - cursor + o.shard.count - 1) / o.shard.count : 0;
        const std::size_t target = balanced_chunk_lanes(left, loads, me, now, o.chunk_lanes);
        std::size_t n_traj = 0;
        for (; cursor < end && runs.size() < target; cursor += o.shard.count) {
          if (done_before.contains(cursor)) continue;
          const bool traj = c.trajectories.includes(cursor);
          if (traj && n_traj == kMaxTrajectoryLanesPerChunk) break;
          n_traj += traj ? 1 : 0;
          runs.push_back(cursor);
        }
        mine.lanes = runs.size();
        mine.started_s = now;
      };

      std::mutex queue_mutex;
      std::condition_variable queue_cv;
      std::deque<std::unique_ptr<ChunkResult>> queue;
      std::atomic<int> workers_finished{0};
      std::atomic<bool> failed{false};
      std::mutex error_mutex;
      auto fail = [&](std::exception_ptr e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = e;
        failed.store(true);
        g_stop.store(true);
      };
      // Main thread: write every queued chunk (HDF5 is only touched here).
      auto drain = [&]() {
        for (;;) {
          std::unique_ptr<ChunkResult> result;
          {
            std::lock_guard<std::mutex> lock(queue_mutex);
            if (queue.empty()) return;
            result = std::move(queue.front());
            queue.pop_front();
          }
          if (failed.load()) continue;  // after a failure nothing more is written
          try {
            for (const TrajectoryRows& t : result->trajectories) writer.add_trajectory(t.i_run, t.row_major, t.n_samples);
            writer.append(result->rows);
            for (std::size_t k = 0; k < result->outcomes.size(); ++k)
              tally.add(result->rows.run_index()[k], result->outcomes[k]);
            s.n_flown += result->outcomes.size();
            ++chunks_committed;
            progress.update(tally.total_done, tally.landed_total(), false);
          } catch (...) {
            fail(std::current_exception());
            continue;
          }
          if (o.raise_after_chunks && chunks_committed == o.raise_after_chunks->first) std::raise(o.raise_after_chunks->second);
        }
      };

#pragma omp parallel num_threads(threads)
      {
        const bool main_thread = omp_get_thread_num() == 0;
        const int team = omp_get_num_threads();
        std::vector<std::uint64_t> runs;
        try {
          while (!g_stop.load()) {
            grab(runs, omp_get_thread_num());
            if (runs.empty()) break;
            std::unique_ptr<ChunkResult> result = fly_chunk(c, columns, runs);
            {
              std::lock_guard<std::mutex> lock(queue_mutex);
              queue.push_back(std::move(result));
            }
            queue_cv.notify_all();
            if (main_thread) drain();
          }
        } catch (...) {
          fail(std::current_exception());
        }
        {
          std::lock_guard<std::mutex> lock(queue_mutex);
          workers_finished.fetch_add(1);
        }
        queue_cv.notify_all();
        if (main_thread) {
          // Keep writing what the other threads finish until they are all done.
          for (;;) {
            drain();
            std::unique_lock<std::mutex> lock(queue_mutex);
            if (workers_finished.load() == team && queue.empty()) break;
            queue_cv.wait_for(lock, std::chrono::milliseconds(50));
          }
        }
      }
      drain();
      bool stop = error || g_stop.load();
      std::uint64_t landed = 0;
      if (c.until_ci) {
        for (std::uint64_t r = 0; r * round_runs < end; ++r) landed += tally.landed[static_cast<std::size_t>(r)];
        if (o.round_reduce) {
          // Every process reaches this point once per round, whatever happened to it (a collective).
          o.round_reduce(landed, stop);
          if (stop && !error) g_stop.store(true);  // another process stops: this one keeps its file resumable
        }
      }
      if (stop) break;
      if (c.until_ci) {
        // Rule at this checkpoint: landed fraction over runs [0, end) (every run of them is done).
        ci_width = wilson_interval_95(landed, end).width();
        if (ci_width < *c.until_ci && end < c.n_runs) {
          stopped_by_ci = true;
          break;
        }
      }
    }
  } else if (c.until_ci && o.round_reduce) {
    // This process's file is finished (a resume after a crash that caught the others before they
    // finished): it still takes part in every round, with its counts, until the rule stops them all
    // at the round where it stopped.
    for (std::uint64_t begin = 0; begin < c.n_runs; begin += round_runs) {
      const std::uint64_t end = std::min(c.n_runs, begin + round_runs);
      std::uint64_t landed = 0;
      for (std::uint64_t r = 0; r * round_runs < end; ++r) landed += tally.landed[static_cast<std::size_t>(r)];
      bool stop = false;
      o.round_reduce(landed, stop);
      if (stop) break;
      ci_width = wilson_interval_95(landed, end).width();
      if (ci_width < *c.until_ci && end < c.n_runs) {
        stopped_by_ci = true;
        break;
      }
    }
  } else if (c.until_ci && tally.total_done > 0) {
    ci_width = wilson_interval_95(tally.landed_total(), tally.total_done).width();
    stopped_by_ci = tally.total_done < c.n_runs;
  }
  if (error) std::rethrow_exception(error);

  const bool all_done = tally.total_done >= s.n_planned;
  s.interrupted = g_stop.load() && !writer.finished() && !all_done && !stopped_by_ci;
  if (!writer.finished() && !s.interrupted && (all_done || stopped_by_ci)) writer.finish();
  s.complete = writer.finished();
  s.n_done = tally.total_done;
  s.outcome_counts = tally.outcomes;
  s.stopped_by_ci = stopped_by_ci;
  s.ci_width = ci_width;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.update(tally.total_done, tally.landed_total(), true);
  return s;
}

}  // namespace touchdown::campaigns
