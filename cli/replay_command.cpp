// `touchdown replay RESULTS.h5 (--worst K [--by miss|speed|propellant|tilt] | --run ID) -o DIR`:
// re-flies chosen campaign runs at the full step rate from their recorded draws, checks each
// against its campaign record bit for bit, and writes CZML replays and replays.json (replay.h).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "cli.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/utc.h"
#include "common/version.h"
#include "core/mission.h"
#include "fly_mission.h"
#include "post/czml.h"
#include "replay.h"

namespace touchdown::cli {
namespace {

namespace fs = std::filesystem;
using campaigns::ColumnType;
using campaigns::ResultsReader;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// J2000.0 epoch (2000-01-01 12:00:00 TT) in UTC: TT - UTC = 32.184 s + 32 leap seconds in 2000
/// (IERS Bulletin C; Vallado, "Fundamentals of Astrodynamics and Applications", 4th ed., sec. 3.5).
constexpr const char* kJ2000Utc = "2000-01-01T11:58:55.816Z";
/// WGS-84 semi-major axis [m] and first eccentricity squared (NIMA TR8350.2, 3rd ed., table 3.1).
constexpr double kWgs84A_m = 6378137.0;
constexpr double kWgs84E2 = 6.69437999014e-3;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string format_value(double v, int precision = 6) {
  std::ostringstream o;
  o.precision(precision);
  o << v;
  return o.str();
}

std::string setting_of(const campaigns::ResultsMetadata& m, const std::string& key) {
  for (const auto& [k, v] : m.settings)
    if (k == key) return v;
  return "";
}
std::string note_of(const campaigns::ResultsMetadata& m, const std::string& key) {
  for (const auto& [k, v] : m.notes)
    if (k == key) return v;
  return "";
}

/// Text as the results file stores it: cut to `width` bytes at a UTF-8 character boundary
/// (results_file.cpp put_text).
std::string stored_text(const std::string& text, std::size_t width) {
  std::size_t n = std::min(text.size(), width);
  if (n < text.size())
    while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0U) == 0x80U) --n;
  return text.substr(0, n);
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

std::string bits_text(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g (0x%016llx)", v, static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
  return text;
}

/// "line N: 'recorded' in the results file, 'current' now" for the first line that differs.
std::string first_difference(const std::string& recorded, const std::string& current) {
  std::istringstream a(recorded), b(current);
  std::string la, lb;
  for (std::size_t line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "they differ only in line endings";
    if (!ga || !gb || la != lb)
      return "first at line " + std::to_string(line) + ": '" + (ga ? la : std::string("<end>")) + "' in the results file, '" +
             (gb ? lb : std::string("<end>")) + "' now";
  }
}

/// Row of `i_run` in file order (the reader validated uniqueness).
std::uint64_t file_row_of(const ResultsReader& reader, std::uint64_t i_run) {
  const std::vector<std::uint64_t> runs = reader.run_index();
  for (std::size_t row = 0; row < runs.size(); ++row)
    if (runs[row] == i_run) return row;
  throw InputError(reader.path().string() + ": run " + std::to_string(i_run) + " is not in the file");
}

/// Column of the criterion from the file, in run order (speed combined).
std::vector<double> criterion_values(const ResultsReader& reader, ReplayCriterion c) {
  auto need = [&](const char* name) {
    if (!reader.has_column(name) || reader.column(name).type != ColumnType::float64)
      throw InputError(reader.path().string() + ": --by " + to_string(c) + " needs the float64 column '" + name +
                       "', which the file does not have");
    return reader.float64(name, campaigns::RowOrder::by_run);
  };
  switch (c) {
    case ReplayCriterion::miss: return need("miss_distance_m");
    case ReplayCriterion::tilt: return need("touchdown_tilt_deg");
    case ReplayCriterion::propellant: return need("propellant_left_kg");
    case ReplayCriterion::speed: {
      std::vector<double> v = need("touchdown_v_vertical_mps");
      const std::vector<double> h = need("touchdown_v_horizontal_mps");
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::hypot(v[i], h[i]);
      return v;
    }
  }
  return {};
}

const char* criterion_phrase(ReplayCriterion c) {
  switch (c) {
    case ReplayCriterion::miss: return "largest miss distance";
    case ReplayCriterion::speed: return "highest touchdown speed";
    case ReplayCriterion::propellant: return "least propellant left";
    case ReplayCriterion::tilt: return "largest touchdown tilt";
  }
  return "";
}
const char* criterion_unit(ReplayCriterion c) {
  switch (c) {
    case ReplayCriterion::miss: return "m";
    case ReplayCriterion::speed: return "m/s";
    case ReplayCriterion::propellant: return "kg";
    case ReplayCriterion::tilt: return "deg";
  }
  return "";
}
const char* criterion_column(ReplayCriterion c) {
  switch (c) {
    case ReplayCriterion::miss: return "miss_distance_m";
    case ReplayCriterion::speed: return "hypot(touchdown_v_vertical_mps, touchdown_v_horizontal_mps)";
    case ReplayCriterion::propellant: return "propellant_left_kg";
    case ReplayCriterion::tilt: return "touchdown_tilt_deg";
  }
  return "";
}

/// Result of comparing one replay with its campaign record.
struct Check {
  std::size_t n_values = 0;        // recorded values compared
  std::size_t n_draws_checked = 0; // draw columns re-sampled and compared
  std::vector<std::string> mismatches;
  std::size_t n_traj_samples = 0;  // recorded trajectory samples compared (0: none in the file)
  std::size_t n_traj_values = 0;
  bool reproduced() const { return mismatches.empty(); }
};

/// Compares row 0 of `replayed` (filled by fill_result_row from the replay) with file row `row`.
void compare_record(const ResultsReader& reader, std::uint64_t row, const campaigns::ResultsChunk& replayed, Check& check) {
  const auto& columns = replayed.columns();
  const std::vector<campaigns::ColumnValues> values = replayed.values();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const campaigns::ResultColumn& col = columns[c];
    ++check.n_values;
    switch (col.type) {
      case ColumnType::float64: {
        const double stored = reader.float64_rows(col.name, row, 1)[0];
        const double now = std::get<0>(values[c])[0];
        if (!same_bits(stored, now))
          check.mismatches.push_back(col.name + ": recorded " + bits_text(stored) + ", replayed " + bits_text(now));
        break;
      }
      case ColumnType::int64: {
        const std::int64_t stored = reader.int64_rows(col.name, row, 1)[0];
        const std::int64_t now = std::get<1>(values[c])[0];
        if (stored != now)
          check.mismatches.push_back(col.name + ": recorded " + std::to_string(stored) + ", replayed " + std::to_string(now));
        break;
      }
      case ColumnType::category: {
        const std::uint8_t stored = reader.category_rows(col.name, row, 1)[0];
        const std::uint8_t now = std::get<2>(values[c])[0];
        auto name = [&](std::uint8_t code) { return code < col.categories.size() ? col.categories[code] : std::to_string(code); };
        if (stored != now) check.mismatches.push_back(col.name + ": recorded " + name(stored) + ", replayed " + name(now));
        break;
      }
      case ColumnType::text: {
        const std::string stored = reader.text_rows(col.name, row, 1)[0];
        const std::string now = stored_text(std::get<3>(values[c])[0], col.text_bytes);
        if (stored != now) check.mismatches.push_back(col.name + ": recorded '" + stored + "', replayed '" + now + "'");
        break;
      }
    }
  }
}

/// Compares the file's decimated trajectory of the run (if any) with the full-rate replay: every
/// recorded sample must appear in the replay at the same time with every column bitwise equal.
void compare_trajectory(const ResultsReader& reader, std::uint64_t i_run, const core::TrajectoryRecorder& full, Check& check) {
  if (!reader.has_trajectory(i_run)) return;
  const campaigns::RunTrajectory recorded = reader.trajectory(i_run);
  const auto& names = reader.schema().trajectory_columns;
  if (names.size() != full.columns().size()) {
    check.mismatches.push_back("trajectory: " + std::to_string(names.size()) + " columns recorded, " +
                               std::to_string(full.columns().size()) + " replayed");
    return;
  }
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c].name != full.columns()[c].name) {
      check.mismatches.push_back("trajectory column " + std::to_string(c) + ": '" + names[c].name + "' recorded, '" +
                                 full.columns()[c].name + "' replayed");
      return;
    }
  const std::vector<double>& t_full = full.column(0);
  std::size_t j = 0;
  std::size_t n_bad = 0;
  for (std::size_t s = 0; s < recorded.n_samples; ++s) {
    const double t = recorded.at(s, 0);
    while (j < t_full.size() && t_full[j] < t) ++j;
    if (j == t_full.size() || !same_bits(t_full[j], t)) {
      if (n_bad++ < 5) check.mismatches.push_back("trajectory sample " + std::to_string(s) + " at t = " + bits_text(t) +
                                                  " s: no replayed sample at that time");
      continue;
    }
    ++check.n_traj_samples;
    for (std::size_t c = 0; c < names.size(); ++c) {
      ++check.n_traj_values;
      if (!same_bits(recorded.at(s, c), full.column(c)[j]) && n_bad++ < 5)
        check.mismatches.push_back("trajectory sample " + std::to_string(s) + " (t = " + format_value(t) + " s) column " +
                                   names[c].name + ": recorded " + bits_text(recorded.at(s, c)) + ", replayed " +
                                   bits_text(full.column(c)[j]));
    }
  }
  if (n_bad > 5) check.mismatches.push_back("trajectory: " + std::to_string(n_bad - 5) + " more differences");
}

std::string run_file_stem(const ReplayChoice& choice, const std::optional<ReplayCriterion>& by) {
  char text[96];
  if (by)
    std::snprintf(text, sizeof text, "worst%02zu_%s_run%06llu", choice.rank, to_string(*by),
                  static_cast<unsigned long long>(choice.run_index));
  else
    std::snprintf(text, sizeof text, "run%06llu", static_cast<unsigned long long>(choice.run_index));
  return text;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

ReplayCriterion parse_replay_criterion(const std::string& text) {
  if (text == "miss") return ReplayCriterion::miss;
  if (text == "speed") return ReplayCriterion::speed;
  if (text == "propellant") return ReplayCriterion::propellant;
  if (text == "tilt") return ReplayCriterion::tilt;
  throw InputError("--by = '" + text + "': expected miss, speed, propellant or tilt");
}

const char* to_string(ReplayCriterion c) {
  switch (c) {
    case ReplayCriterion::miss: return "miss";
    case ReplayCriterion::speed: return "speed";
    case ReplayCriterion::propellant: return "propellant";
    case ReplayCriterion::tilt: return "tilt";
  }
  return "?";
}

std::vector<ReplayChoice> rank_worst_runs(std::span<const std::uint64_t> run_index, std::span<const double> values,
                                          ReplayCriterion criterion, std::size_t k) {
  TOUCHDOWN_CHECK(run_index.size() == values.size(), run_index.size(), values.size());
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (std::isfinite(values[i])) order.push_back(i);
  const bool ascending = criterion == ReplayCriterion::propellant;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (values[a] != values[b]) return ascending ? values[a] < values[b] : values[a] > values[b];
    return run_index[a] < run_index[b];
  });
  if (order.size() > k) order.resize(k);
  std::vector<ReplayChoice> out;
  const std::size_t n_candidates = static_cast<std::size_t>(
      std::count_if(values.begin(), values.end(), [](double v) { return std::isfinite(v); }));
  for (std::size_t r = 0; r < order.size(); ++r) {
    ReplayChoice c;
    c.run_index = run_index[order[r]];
    c.rank = r + 1;
    c.value = values[order[r]];
    c.reason = std::string(criterion_phrase(criterion)) + ": " + format_value(c.value) + " " + criterion_unit(criterion) +
               " (rank " + std::to_string(c.rank) + " of " + std::to_string(n_candidates) + " runs with a value)";
    out.push_back(std::move(c));
  }
  return out;
}

campaigns::Campaign campaign_of_results(const ResultsReader& reader, const std::string& campaign_file,
                                        std::string* version_note) {
  const campaigns::ResultsMetadata& meta = reader.metadata();
  const std::string file = reader.path().string();
  std::string path = campaign_file;
  if (path.empty()) {
    path = note_of(meta, "campaign_file");
    if (path.empty())
      throw InputError(file + ": the file does not name its campaign file (no 'campaign_file' note): give --campaign FILE");
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw InputError(file + ": its campaign file '" + path +
                       "' (as recorded, relative to where `touchdown campaign` ran) is not found from " +
                       fs::current_path().string() + ": run replay from that folder or give --campaign FILE");
  }
  // The file's effective settings as overrides, so that the rebuilt campaign is the one that ran.
  campaigns::CampaignOverrides overrides;
  overrides.n_runs = meta.n_runs;
  overrides.seed = meta.master_seed;
  IssueList issues(file + ": cannot replay: the campaign " + path + " is not the campaign of this results file");
  try {
    if (const std::string t = setting_of(meta, "trajectories"); !t.empty())
      overrides.trajectories = campaigns::parse_trajectory_selection(t, "setting trajectories");
    if (const std::string d = setting_of(meta, "decimate_hz"); !d.empty()) overrides.decimate_hz = std::stod(d);
    if (const std::string u = setting_of(meta, "until_ci"); !u.empty() && u != "none") overrides.until_ci = std::stod(u);
    if (const std::string r = setting_of(meta, "ci_check_runs"); !r.empty() && r != "none")
      overrides.ci_check_runs = std::stoull(r);
    if (const std::string mf = setting_of(meta, "mission_file"); !mf.empty()) overrides.mission_file = mf;
  } catch (const std::exception& e) {
    throw InputError(file + ":/settings: cannot read the campaign settings: " + e.what());
  }
  campaigns::Campaign campaign = campaigns::load_mission_campaign(path, overrides);
  const campaigns::ResultsMetadata now =
      campaigns::campaign_results_metadata(campaign, campaigns::ShardSpec{meta.shard_index, meta.shard_count});
  auto differ = [&](const std::string& what, const std::string& recorded, const std::string& current, bool show) {
    if (recorded == current) return;
    issues.add(what + (show ? ": '" + recorded + "' in the results file, '" + current + "' now"
                            : " has changed since the campaign ran: " + first_difference(recorded, current)));
  };
  differ("campaign file " + path, meta.campaign_toml, now.campaign_toml, false);
  differ("mission file " + campaign.mission.source_file, meta.mission_toml, now.mission_toml, false);
  differ("vehicle file " + campaign.mission.vehicle().source_file, meta.vehicle_toml, now.vehicle_toml, false);
  differ("aero database SHA-256", meta.aero_db_sha256, now.aero_db_sha256, true);
  differ("master seed", std::to_string(meta.master_seed), std::to_string(now.master_seed), true);
  differ("n_runs", std::to_string(meta.n_runs), std::to_string(now.n_runs), true);
  {
    std::string a, b;
    for (const auto& s : meta.outcome_classes) a += s + " ";
    for (const auto& s : now.outcome_classes) b += s + " ";
    differ("outcome classes", a, b, true);
  }
  for (const auto& [key, value] : now.settings) differ("setting " + key, setting_of(meta, key), value, true);
  const campaigns::ResultsSchema schema = campaigns::campaign_results_schema(campaign);
  if (schema.columns != reader.schema().columns) {
    std::size_t n_diff = 0;
    const std::size_t n = std::max(schema.columns.size(), reader.schema().columns.size());
    for (std::size_t c = 0; c < n; ++c) {
      const bool in_file = c < reader.schema().columns.size(), in_now = c < schema.columns.size();
      if (in_file && in_now && reader.schema().columns[c] == schema.columns[c]) continue;
      if (++n_diff > 5) continue;
      issues.add("per-run column " + std::to_string(c) + ": '" + (in_file ? reader.schema().columns[c].name : "-") +
                 "' in the results file, '" + (in_now ? schema.columns[c].name : "-") + "' now");
    }
    if (n_diff > 5) issues.add(std::to_string(n_diff - 5) + " more per-run columns differ");
  }
  issues.throw_if_any();
  if (version_note && (meta.software_version != now.software_version || meta.git_sha != now.git_sha))
    *version_note = "the results were written by touchdown " + meta.software_version + " (" + meta.git_sha +
                    "), this is " + now.software_version + " (" + now.git_sha + ")";
  return campaign;
}

int run_replay(const ReplayOptions& o) {
  if (o.worst.has_value() == !o.runs.empty())
    throw InputError("give either --worst K (with --by) or --run ID, not both and not neither");
  if (o.worst && *o.worst < 1) throw InputError("--worst = 0: must be >= 1");
  if (!o.worst && o.by_given) throw InputError("--by " + o.by + " applies only with --worst K");
  if (!(std::isfinite(o.czml_rate_hz) && o.czml_rate_hz > 0)) throw InputError("--czml-hz = " + format_value(o.czml_rate_hz) + ": must be > 0");
  const std::optional<ReplayCriterion> by = o.worst ? std::optional(parse_replay_criterion(o.by)) : std::nullopt;

  const ResultsReader reader = ResultsReader::open(o.results);
  const std::string file = reader.path().string();
  if (!reader.has_column("outcome") || reader.column("outcome").type != ColumnType::category)
    throw InputError(file + ": not a results file of a mission campaign (touchdown campaign): no category column 'outcome'");
  const std::vector<std::uint64_t> run_index = reader.run_index(campaigns::RowOrder::by_run);

  // The choice.
  std::vector<ReplayChoice> chosen;
  std::size_t n_candidates = 0;
  if (by) {
    const std::vector<double> values = criterion_values(reader, *by);
    n_candidates = static_cast<std::size_t>(std::count_if(values.begin(), values.end(), [](double v) { return std::isfinite(v); }));
    chosen = rank_worst_runs(run_index, values, *by, *o.worst);
  } else {
    IssueList issues("--run");
    for (std::uint64_t i_run : o.runs) {
      if (!std::binary_search(run_index.begin(), run_index.end(), i_run)) {
        issues.add("run " + std::to_string(i_run) + " is not in " + file + " (it holds " + std::to_string(run_index.size()) +
                   " runs" + (run_index.empty() ? "" : ", indices " + std::to_string(run_index.front()) + " to " +
                                                           std::to_string(run_index.back())) + ")");
        continue;
      }
      if (std::any_of(chosen.begin(), chosen.end(), [&](const ReplayChoice& c) { return c.run_index == i_run; })) continue;
      chosen.push_back({i_run, 0, kNaN, "chosen by --run"});
    }
    issues.throw_if_any();
  }

  std::string version_note;
  const campaigns::Campaign campaign = campaign_of_results(reader, o.campaign_file, &version_note);
  if (!version_note.empty()) std::fprintf(stderr, "touchdown replay: note: %s\n", version_note.c_str());
  const core::MissionConfig& mission = campaign.mission;
  const double step_rate_hz = 1.0 / mission.run.step_s;
  if (o.czml_rate_hz > step_rate_hz * (1 + 1e-9))
    throw InputError("--czml-hz = " + format_value(o.czml_rate_hz) + ": must be at most the step rate " +
                     format_value(step_rate_hz) + " Hz");
  const std::size_t stride = static_cast<std::size_t>(std::max(1L, std::lround(step_rate_hz / o.czml_rate_hz)));

  std::error_code ec;
  fs::create_directories(o.output_dir, ec);
  if (ec) throw WorkError(o.output_dir + ": cannot create the replay folder: " + ec.message());
  if (by && chosen.size() < *o.worst)
    std::fprintf(stderr, "touchdown replay: note: only %zu of %zu runs have a value for --by %s; replaying %zu\n", n_candidates,
                 run_index.size(), to_string(*by), chosen.size());

  const campaigns::ResultsSchema schema = campaigns::campaign_results_schema(campaign);
  const auto& draw_names = campaign.dispersions->result_column_names();
  const std::vector<std::uint8_t> outcome_codes = reader.category("outcome", campaigns::RowOrder::by_run);
  const auto& outcome_names = reader.column("outcome").categories;
  json runs_json = json::array();
  bool all_reproduced = true;
  for (const ReplayChoice& choice : chosen) {
    const std::uint64_t i_run = choice.run_index;
    const std::uint64_t row = file_row_of(reader, i_run);
    Check check;
    // The run's recorded draws -> its inputs (the campaign's map), and the sampler's draws as a check.
    std::vector<double> draws(draw_names.size());
    for (std::size_t k = 0; k < draws.size(); ++k) draws[k] = reader.float64_rows(draw_names[k], row, 1)[0];
    std::vector<double> sampled(draws.size());
    campaign.dispersions->sampler().sample_run(i_run, sampled);
    for (std::size_t k = 0; k < draws.size(); ++k) {
      ++check.n_draws_checked;
      if (!same_bits(draws[k], sampled[k]))
        check.mismatches.push_back("draw " + draw_names[k] + ": recorded " + bits_text(draws[k]) + ", the sampler gives " +
                                   bits_text(sampled[k]));
    }
    const core::LaneInputs lane = campaign.dispersions->lane_inputs(i_run, draws);

    // Fly it: one lane of the campaign's engine, every step recorded.
    core::MissionOptions options;
    options.record_trajectory = {true};
    options.output_rate_hz = step_rate_hz;
    core::MissionBatch batch(mission, {lane}, options);
    batch.run();
    const core::MissionRecord& record = batch.record(0);
    const core::TrajectoryRecorder& traj = *batch.trajectory(0);

    campaigns::ResultsChunk replayed(schema.columns, 1);
    replayed.resize(1);
    replayed.run_index()[0] = i_run;
    campaigns::fill_result_row(campaign, i_run, draws, record, replayed, 0);
    compare_record(reader, row, replayed, check);
    compare_trajectory(reader, i_run, traj, check);
    all_reproduced = all_reproduced && check.reproduced();

    // CZML (and optionally the full-rate trajectory).
    const std::string stem = run_file_stem(choice, by);
    const std::string outcome = std::string(core::to_string(record.outcome));
    const std::string title = "run " + std::to_string(i_run) +
                              (by ? " (worst " + std::string(to_string(*by)) + " #" + std::to_string(choice.rank) + ")" : "") +
                              ": " + outcome;
    post::CzmlOptions czml = mission_czml_options(mission, "touchdown replay: " + title);
    czml.sample_stride = stride;
    if (mission.run.t_start_since_j2000_s != 0.0)
      czml.epoch_utc = post::iso8601_add_seconds(kJ2000Utc, mission.run.t_start_since_j2000_s, true);
    if (czml.target) {
      // The run's true deck: the target moved by its dispersed offset, converted with the WGS-84
      // meridian and prime-vertical radii of curvature at the target latitude.
      const double phi = czml.target->lat_deg * std::numbers::pi / 180.0;
      const double w = std::sqrt(1.0 - kWgs84E2 * std::sin(phi) * std::sin(phi));
      const double r_meridian_m = kWgs84A_m * (1.0 - kWgs84E2) / (w * w * w), r_normal_m = kWgs84A_m / w;
      czml.target->lat_deg += lane.target_offset_north_m / r_meridian_m * 180.0 / std::numbers::pi;
      czml.target->lon_deg += lane.target_offset_east_m / (r_normal_m * std::cos(phi)) * 180.0 / std::numbers::pi;
    }
    const fs::path czml_path = fs::path(o.output_dir) / (stem + ".czml");
    post::write_czml(czml_path, to_post_columns(traj), czml);
    std::string h5_name;
    if (o.write_hdf5) {
      h5_name = stem + ".h5";
      traj.write_hdf5(fs::path(o.output_dir) / h5_name, mission.config_text,
                      {{"source_file", mission.source_file},
                       {"outcome", outcome},
                       {"phase_legend", json(mission_phase_names()).dump()},
                       {"replay_of", file + " run " + std::to_string(i_run)}});
    }

    const std::size_t k_run = static_cast<std::size_t>(std::lower_bound(run_index.begin(), run_index.end(), i_run) - run_index.begin());
    json entry = {{"file", czml_path.filename().string()},
                  {"url", "/runs/" + czml_path.filename().string()},
                  {"bytes", fs::file_size(czml_path)},
                  {"run_index", i_run},
                  {"rank", choice.rank},
                  {"reason", choice.reason},
                  {"value", number(choice.value)},
                  {"outcome", outcome},
                  {"recorded_outcome", outcome_names.at(outcome_codes[k_run])},
                  {"outcome_reason", record.reason},
                  {"t_end_s", number(record.t_end_s)},
                  {"reproduced", check.reproduced()},
                  {"values_compared", check.n_values},
                  {"draws_compared", check.n_draws_checked},
                  {"trajectory_samples_compared", check.n_traj_samples},
                  {"mismatches", check.mismatches},
                  {"samples_flown", traj.rows()},
                  {"czml_stride", stride},
                  {"record", mission_record_json(mission, record)}};
    if (!h5_name.empty()) entry["trajectory_h5"] = h5_name;
    runs_json.push_back(entry);

    std::printf("run %llu%s: %s%s\n", static_cast<unsigned long long>(i_run), by ? (" [" + choice.reason + "]").c_str() : "",
                outcome.c_str(), record.reason.empty() ? "" : (" (" + record.reason + ")").c_str());
    if (check.reproduced())
      std::printf("  reproduced exactly: all %zu recorded values bitwise equal (the %zu draws also re-drawn by the sampler)%s\n",
                  check.n_values, check.n_draws_checked,
                  check.n_traj_samples ? (", " + std::to_string(check.n_traj_samples) + " recorded trajectory samples (" +
                                          std::to_string(check.n_traj_values) + " values) bitwise equal").c_str()
                                       : "");
    else {
      std::printf("  NOT reproduced: %zu differences\n", check.mismatches.size());
      for (const std::string& m : check.mismatches) std::printf("    %s\n", m.c_str());
    }
    std::printf("  %zu samples at %.0f Hz; CZML every %zu-th: %s\n", traj.rows(), step_rate_hz, stride, czml_path.string().c_str());
  }

  json index = {{"generator", "touchdown replay"},
                {"filetype", "touchdown_replays"},
                {"format_version", {1, 0}},
                {"software_version", kSoftwareVersion},
                {"git_sha", kGitSha},
                {"created_utc", utc_timestamp_now()},
                {"results_file", file},
                {"campaign_file", campaign.spec.source_file},
                {"step_rate_hz", step_rate_hz},
                {"czml_rate_hz", step_rate_hz / static_cast<double>(stride)},
                {"all_reproduced", all_reproduced},
                {"runs", runs_json}};
  if (by)
    index["selection"] = {{"mode", "worst"},
                          {"k", *o.worst},
                          {"by", to_string(*by)},
                          {"column", criterion_column(*by)},
                          {"order", *by == ReplayCriterion::propellant ? "ascending" : "descending"},
                          {"n_runs", run_index.size()},
                          {"n_candidates", n_candidates}};
  else
    index["selection"] = {{"mode", "run"}, {"runs", o.runs}, {"n_runs", run_index.size()}};
  const fs::path index_path = fs::path(o.output_dir) / "replays.json";
  write_text_atomically(index_path, index.dump(2) + "\n");
  std::printf("%zu replays, %s; index: %s (view them: touchdown view %s)\n", chosen.size(),
              all_reproduced ? "all reproduce their campaign records exactly" : "SOME DO NOT REPRODUCE their campaign records",
              index_path.string().c_str(), o.output_dir.c_str());
  if (!all_reproduced) {
    std::fprintf(stderr, "touchdown replay: failed: a replay does not reproduce its campaign record (listed above)\n");
    return 1;
  }
  return 0;
}

void add_replay_command(CLI::App& root, Registry& registry) {
  auto o = std::make_shared<ReplayOptions>();
  auto worst = std::make_shared<std::size_t>(0);
  CLI::App* app = root.add_subcommand("replay", "Re-fly chosen runs of a campaign at full rate, check them bit for bit "
                                                "against the results file, and write CZML replays for touchdown view");
  app->add_option("results", o->results, "campaign results HDF5 file (touchdown campaign -o)")->required();
  app->add_option("-o,--output", o->output_dir, "replay folder (created; default: replays)");
  CLI::Option* w = app->add_option("--worst", *worst, "replay the K worst runs (see --by)")->check(CLI::PositiveNumber);
  CLI::Option* by = app->add_option("--by", o->by, "what is worst: miss (distance), speed (touchdown), propellant (least left), tilt")
      ->check(CLI::IsMember({"miss", "speed", "propellant", "tilt"}))
      ->capture_default_str();
  CLI::Option* r = app->add_option("--run", o->runs, "replay these run indices (repeat or comma-separate)")->delimiter(',');
  w->excludes(r);
  app->add_option("--campaign", o->campaign_file,
                  "campaign file to rebuild the runs from (default: the one the results file names, from this folder)");
  app->add_option("--czml-hz", o->czml_rate_hz, "CZML sample rate [Hz] (the flight and its check use every step)")
      ->check(finite_number())
      ->capture_default_str();
  app->add_flag("--h5", o->write_hdf5, "also write each replay's full-rate trajectory HDF5");
  registry.emplace_back(app, [o, worst, w, by] {
    ReplayOptions options = *o;
    if (w->count() > 0) options.worst = *worst;
    options.by_given = by->count() > 0;
    return run_replay(options);
  });
}

}  // namespace touchdown::cli
