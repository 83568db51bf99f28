#pragma once
/// The dispersion-campaign runner: flies a campaign's runs through the lock-step mission engine in
/// chunks of lanes, on OpenMP threads, streaming each finished chunk into the results file
/// (docs/campaign_runner.md is the user documentation; docs/results_format.md the file contract).
///
/// Determinism. Run i's inputs are a pure function of (master seed, i) (the dispersion draws,
/// DispersionSampler, and the sensor noise, RunNormalSource), and the mission engine's result for a
/// lane depends only on its inputs. Which chunk, thread, shard or MPI rank flies a run, and in
/// which order chunks complete, therefore never changes its record; the results file's run-ordered
/// view is bitwise identical for any thread count, chunk size, shard split, rank count or
/// interruption and resume, and fly_run_alone() reproduces a record exactly (tests:
/// tests/campaigns/campaign_runner_test.cpp, tests/cli/campaign_cli_test.cpp).
///
/// Work split:
/// - Rounds. Without an adaptive stopping rule the campaign is one round, runs [0, n_runs). With
///   `--until-ci X` the runs are flown in rounds of ci_check_runs (default kCiCheckRuns = 200:
///   [0, 200), [200, 400), ...), and
///   after each round the Wilson 95 % interval of the landing success rate over all runs so far is
///   evaluated; the campaign stops at the first round end where its width is below X (or at
///   n_runs). Checkpoints are fixed run counts, so the stopping point, too, does not depend on
///   threads or chunks.
/// - Chunks. Within a round each thread takes the next up to `chunk_lanes` runs (ascending, of
///   its shard, not yet in the file) and flies them as one MissionBatch; near the end of a round
///   chunks shrink to an equal share per thread of the work outstanding, the runs left plus what
///   the other threads' chunks in flight have still to fly (balanced_chunk_lanes), so the threads
///   finish together, and a chunk holds at most kMaxTrajectoryLanesPerChunk runs that record a
///   trajectory (bounded memory).
/// - Shards. `--shard K/N` flies the runs i with i % N == K (interleaved, so every shard is a
///   uniform sample of the campaign and shards take equal time); `touchdown merge` joins them.
///
/// Streaming and interruption: only the calling (main) thread writes the file; a chunk's records
/// (and trajectories) are committed as one append. A stop request (SIGINT, SIGTERM or
/// request_campaign_stop()) lets the chunks in flight finish and be written, then returns with
/// the file resumable; a second SIGINT/SIGTERM terminates at once (the file keeps every committed
/// chunk, see results_file.h).
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "campaigns/campaign_spec.h"
#include "campaigns/mission_parameters.h"
#include "campaigns/results_file.h"
#include "core/mission.h"
#include "core/mission_config.h"
#include "core/outcome.h"

namespace touchdown::campaigns {

/// Default runs per round of the adaptive stopping rule (evaluated at multiples of this).
inline constexpr std::uint64_t kCiCheckRuns = 200;
/// Most runs with a recorded trajectory in one chunk (a 10 Hz trajectory of a 600 s flight is a
/// few MB per run).
inline constexpr std::size_t kMaxTrajectoryLanesPerChunk = 16;
/// SIMD block of the mission engine's lanes: chunks made smaller by the end-of-round balancing are
/// rounded up to a multiple of it once an equal share per thread exceeds it.
inline constexpr std::size_t kMinChunkLanes = 8;

/// A thread of the runner as the end-of-round balancing sees it.
struct ThreadLoad {
  std::size_t lanes = 0;  ///< runs of its chunk in flight (0: none)
  double started_s = 0;   ///< [s] steady-clock time that chunk started
  double s_per_run = 0;   ///< [s] per run of the chunks it has flown (0: none yet)
};

/// Lanes of the next chunk of thread `me` of `loads` (at most `chunk_lanes` and `runs_left`), so
/// that the threads end the round together: the runs left are shared out as water fills a vessel,
/// each thread taking what it can fly, at its own seconds per run, until the common end time, after
/// the chunk it is flying (`me` is between chunks). A thread's rate is its own, else the mean of the
/// threads that have one; with none yet, all fly at one rate and a chunk in flight counts in full.
/// Rounded to whole SIMD blocks of kMinChunkLanes lanes when larger than one.
///
/// Counting the chunks in flight matters at the end of a round. With 128 runs left and the other
/// thread's 128-run chunk just begun, an equal share of the runs left alone is 64. The thread taking
/// it would then take 32, 16, 8 and 8 while the other finished its chunk: smaller batches, which cost
/// more per run. 2 threads took 4 % more CPU than 1 on 512 runs that way (session 19). The share of
/// the outstanding work is all 128.
std::size_t balanced_chunk_lanes(std::uint64_t runs_left, std::span<const ThreadLoad> loads, std::size_t me,
                                 double now_s, std::size_t chunk_lanes);
/// Width of the `reason` text column [bytes].
inline constexpr std::size_t kReasonBytes = 256;

/// Which runs keep a decimated trajectory (campaign [output], overridden by --trajectories).
struct TrajectorySelection {
  TrajectoryOutput mode = TrajectoryOutput::none;
  std::uint64_t sample_runs = 0;  ///< with `sample`: runs 0 .. sample_runs - 1
  bool includes(std::uint64_t i_run) const {
    return mode == TrajectoryOutput::all || (mode == TrajectoryOutput::sample && i_run < sample_runs);
  }
  bool any() const { return mode == TrajectoryOutput::all || (mode == TrajectoryOutput::sample && sample_runs > 0); }
};

/// Parses "none", "all" or "sample:K" (K an integer >= 1). Throws InputError
/// "<where> = '<text>': expected none, all or sample:K with K >= 1".
TrajectorySelection parse_trajectory_selection(std::string_view text, const std::string& where);
/// "none", "all" or "sample:K".
std::string to_string(const TrajectorySelection& selection);

/// `--shard K/N`: this process flies runs i with i % count == index.
struct ShardSpec {
  std::uint64_t index = 0;  ///< K, < count
  std::uint64_t count = 1;  ///< N, >= 1
  bool contains(std::uint64_t i_run) const { return i_run % count == index; }
  /// Runs of [0, n_runs) in the shard.
  std::uint64_t runs_in(std::uint64_t n_runs) const { return n_runs > index ? (n_runs - index + count - 1) / count : 0; }
};

/// Parses "K/N" (integers, N >= 1, 0 <= K < N). Throws InputError naming `where` and the text.
ShardSpec parse_shard(std::string_view text, const std::string& where);

/// Command-line settings that override the campaign file.
struct CampaignOverrides {
  std::optional<std::uint64_t> n_runs;                 ///< --runs (>= 1)
  std::optional<std::uint64_t> seed;                   ///< --seed (0 ... 2^63 - 1)
  std::optional<TrajectorySelection> trajectories;     ///< --trajectories
  std::optional<double> decimate_hz;                   ///< [Hz] --decimate-hz (> 0)
  std::optional<double> until_ci;                      ///< --until-ci width, in (0, 1)
  std::optional<std::uint64_t> ci_check_runs;          ///< --ci-check-runs (>= 1; default kCiCheckRuns)
  /// --mission: fly the campaign's dispersions on this mission file instead of the one its
  /// `mission` key names (a relative path is taken from the working directory, as on a command
  /// line). Recorded in the results file's settings as `mission_file`, so that --resume and
  /// replay rebuild the same campaign.
  std::optional<std::string> mission_file;
};

/// A campaign bound to its mission, with the effective settings (file values with the overrides
/// applied).
struct Campaign {
  CampaignSpec spec;
  core::MissionConfig mission;
  std::uint64_t n_runs = 0;  ///< planned runs (the cap with until_ci)
  std::uint64_t seed = 0;
  TrajectorySelection trajectories;
  double decimate_hz = 10.0;      ///< [Hz]
  std::optional<double> until_ci;  ///< Wilson 95 % interval width to stop at
  std::uint64_t ci_check_runs = kCiCheckRuns;  ///< the rule is evaluated every this many runs
  std::shared_ptr<const MissionDispersions> dispersions;
  std::string aero_db_sha256;      ///< SHA-256 of the vehicle's aero database source file
  std::string grid_fin_db_sha256;  ///< SHA-256 of the grid-fin table source file ("" without)
  std::optional<std::string> mission_override;  ///< CampaignOverrides::mission_file, as given
};

/// Loads a campaign file and its mission: reads the campaign's `mission` key, loads the mission
/// (and vehicle), parses the campaign against the mission's registry
/// (mission_parameter_registry), applies `overrides` and checks the dispersions against the
/// mission (MissionDispersions). Throws InputError listing the problems of the file that has
/// them, before any run (bad overrides are named by their option: "--runs", "--until-ci", ...).
Campaign load_mission_campaign(const std::filesystem::path& campaign_file, const CampaignOverrides& overrides = {});

/// The results file schema of a campaign: per-run columns (docs/campaign_runner.md, "Per-run
/// record") and, when trajectories are recorded, the mission's trajectory columns.
ResultsSchema campaign_results_schema(const Campaign& campaign);

/// The results file metadata of a campaign (identity: the three input files verbatim, aero and
/// grid-fin table SHA-256 in aero_db_sha256 / settings, software version and git revision, seed,
/// n_runs, effective trajectory/decimation/stopping settings) for shard `shard`; `notes` are
/// stored as free notes.
ResultsMetadata campaign_results_metadata(const Campaign& campaign, ShardSpec shard,
                                          std::vector<std::pair<std::string, std::string>> notes = {});

/// Writes row `row` of `chunk` (columns of campaign_results_schema) from run `i_run`'s draws
/// and record.
void fill_result_row(const Campaign& campaign, std::uint64_t i_run, std::span<const double> draws,
                     const core::MissionRecord& record, ResultsChunk& chunk, std::size_t row);

/// Flies run `i_run` alone (a batch of one lane), as `touchdown replay` does: its record equals
/// the campaign's record of that run bit for bit. With `trajectory`, the run's trajectory at the
/// campaign's decimation rate is copied there.
core::MissionRecord fly_run_alone(const Campaign& campaign, std::uint64_t i_run,
                                  core::TrajectoryRecorder* trajectory = nullptr);

/// Wilson score interval at 95 % (z = 1.959964; Wilson 1927, Newcombe 1998 method 3) of
/// `successes` out of `n` (n >= 1).
struct WilsonInterval {
  double lower = 0;
  double upper = 1;
  double width() const { return upper - lower; }
};
WilsonInterval wilson_interval_95(std::uint64_t successes, std::uint64_t n);

/// How progress is shown.
enum class ProgressStyle {
  automatic,  ///< a bar when stderr is a terminal, log lines otherwise
  bar,        ///< one updating line on stderr
  log,        ///< a line on stderr every `log_interval_s` and at the end
  quiet,      ///< nothing
};

/// Options of run_campaign that do not change any record.
struct RunnerOptions {
  std::filesystem::path output;         ///< results file (created, or resumed with `resume`)
  int threads = 0;                      ///< OpenMP threads (0: omp_get_max_threads())
  std::size_t chunk_lanes = 128;        ///< lanes per chunk, >= 1
  ShardSpec shard;
  bool resume = false;                  ///< continue `output` (a missing file starts afresh)
  ProgressStyle progress = ProgressStyle::automatic;
  double log_interval_s = 10.0;         ///< [s] between log lines
  std::string progress_prefix;          ///< e.g. "rank 0/2: "
  bool handle_signals = true;           ///< install SIGINT/SIGTERM handlers while running
  bool sync_to_disk = true;             ///< fsync each commit (ResultsWriterOptions)
  std::vector<std::pair<std::string, std::string>> notes;  ///< free notes for the file
  /// Test hook: after the chunk number `first` (1-based, of this call) is committed, the main
  /// thread raises signal `second` (SIGINT: a clean stop through the handler; SIGKILL: a crash).
  std::optional<std::pair<std::uint64_t, int>> raise_after_chunks;
  /// Adaptive stopping across processes (until_ci with shard.count > 1, e.g. MPI ranks): called once
  /// per round of ci_check_runs runs by every process, in the same order (a collective), with this
  /// process's landed count over its runs in [0, end of the round) and whether it must stop (a stop
  /// request or an error); it replaces them with the sums over all processes and whether any must
  /// stop. Every process then applies the rule to the same totals and stops at the same round.
  std::function<void(std::uint64_t& landed, bool& stop)> round_reduce;
};

/// What a call of run_campaign did.
struct RunnerSummary {
  std::uint64_t n_planned = 0;  ///< runs of this shard (the cap with until_ci)
  std::uint64_t n_done = 0;     ///< runs with a committed record in the file
  std::uint64_t n_flown = 0;    ///< runs flown by this call
  std::uint64_t n_resumed = 0;  ///< runs found in the file when resuming
  std::array<std::uint64_t, core::kNumOutcomes> outcome_counts{};  ///< over the n_done runs
  std::uint64_t n_landed() const { return outcome_counts[static_cast<std::size_t>(core::Outcome::landed)]; }
  bool complete = false;        ///< the file is finished (all planned runs, or stopped by the rule)
  bool interrupted = false;     ///< a stop request ended the call early (the file is resumable)
  bool stopped_by_ci = false;   ///< the adaptive rule stopped the campaign before n_runs
  double ci_width = std::numeric_limits<double>::quiet_NaN();  ///< Wilson width at the end (until_ci)
  double wall_s = 0;            ///< [s]
  int threads = 1;
};

/// Runs (or resumes) the campaign into options.output. Throws InputError for bad options
/// (chunk_lanes 0, shard with until_ci but no round_reduce, a file to resume of another campaign) and WorkError if
/// writing fails; a stop request returns normally with `interrupted` set.
RunnerSummary run_campaign(const Campaign& campaign, const RunnerOptions& options);

/// Asks a running run_campaign to stop after its chunks in flight (async-signal-safe).
void request_campaign_stop();
/// True once a stop was requested (cleared when run_campaign starts).
bool campaign_stop_requested();

/// One line of the end-of-run summary ("2000 runs: 1987 landed (99.35 %, Wilson 95 % [...]), ...").
std::string summary_line(const RunnerSummary& summary);

}  // namespace touchdown::campaigns
