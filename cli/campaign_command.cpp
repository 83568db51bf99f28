// `touchdown campaign CAMPAIGN.toml -o RESULTS.h5`: a dispersion campaign through the lock-step
// mission engine on all cores (docs/campaign_runner.md), in one process, as one shard of a batch
// job (--shard K/N), or on MPI ranks when started by mpirun.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "campaigns/campaign_mpi.h"
#include "campaigns/campaign_runner.h"
#include "cli.h"
#include "common/error.h"

namespace touchdown::cli {
namespace {

struct CampaignCommandOptions {
  std::string input;
  std::string output = "results.h5";
  std::optional<std::uint64_t> runs, seed;
  int threads = 0;
  std::size_t chunk_lanes = 128;
  std::string shard;
  bool resume = false;
  std::optional<double> until_ci;
  std::optional<std::uint64_t> ci_check_runs;
  std::string trajectories;
  std::optional<double> decimate_hz;
  std::optional<std::string> mission;
  std::string progress = "auto";
  bool no_sync = false;
  std::string command_line;
};

campaigns::ProgressStyle parse_progress(const std::string& text) {
  if (text == "auto") return campaigns::ProgressStyle::automatic;
  if (text == "bar") return campaigns::ProgressStyle::bar;
  if (text == "log") return campaigns::ProgressStyle::log;
  if (text == "quiet") return campaigns::ProgressStyle::quiet;
  throw InputError("--progress = '" + text + "': expected auto, bar, log or quiet");
}

/// Test hook (docs/campaign_runner.md, "Test hooks"): TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS="K:SIGNAL"
/// raises SIGNAL (a number) on the main thread after the K-th committed chunk.
std::optional<std::pair<std::uint64_t, int>> raise_hook() {
  const char* text = std::getenv("TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS");
  if (!text) return std::nullopt;
  unsigned long long k = 0;
  int sig = 0;
  if (std::sscanf(text, "%llu:%d", &k, &sig) != 2 || k < 1 || sig < 1)
    throw InputError(std::string("TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS = '") + text + "': expected K:SIGNAL (e.g. 2:2)");
  return std::make_pair(static_cast<std::uint64_t>(k), sig);
}

int run_campaign_command(const CampaignCommandOptions& o) {
  campaigns::CampaignOverrides overrides;
  overrides.n_runs = o.runs;
  overrides.seed = o.seed;
  overrides.until_ci = o.until_ci;
  overrides.ci_check_runs = o.ci_check_runs;
  overrides.decimate_hz = o.decimate_hz;
  overrides.mission_file = o.mission;  // an empty --mission reaches load_mission_campaign's error
  if (!o.trajectories.empty()) overrides.trajectories = campaigns::parse_trajectory_selection(o.trajectories, "--trajectories");
  campaigns::RunnerOptions options;
  options.output = o.output;
  if (o.threads < 0) throw InputError("--threads = " + std::to_string(o.threads) + ": must be >= 1 (0: all cores)");
  options.threads = o.threads;
  if (o.chunk_lanes < 1) throw InputError("--chunk-lanes = 0: must be >= 1");
  options.chunk_lanes = o.chunk_lanes;
  if (!o.shard.empty()) options.shard = campaigns::parse_shard(o.shard, "--shard");
  options.resume = o.resume;
  options.progress = parse_progress(o.progress);
  options.sync_to_disk = !o.no_sync;
  options.raise_after_chunks = raise_hook();
  options.notes = {{"command_line", o.command_line}};

  if (campaigns::mpi_launched()) {
    if (!campaigns::mpi_built())
      throw InputError("started by an MPI launcher, but this touchdown was built without MPI: rebuild with OpenMPI "
                       "(libopenmpi-dev) or use --shard K/N and `touchdown merge`");
    const campaigns::MpiCampaignSummary s = campaigns::run_campaign_mpi(o.input, overrides, options);
    if (s.rank == 0 && (s.exit_code == 0 || s.exit_code == 130)) {
      std::printf("%s\n", campaigns::summary_line(s.total).c_str());
      if (s.exit_code == 130)
        std::printf("interrupted: the rank files %s ... keep every finished chunk; run again with --resume\n",
                    campaigns::mpi_shard_path(o.output, 0, s.ranks).string().c_str());
      else
        std::printf("results: %s (%d ranks)\n", o.output.c_str(), s.ranks);
    }
    return s.exit_code;
  }

  const campaigns::Campaign campaign = campaigns::load_mission_campaign(o.input, overrides);
  const campaigns::RunnerSummary s = campaigns::run_campaign(campaign, options);
  std::printf("%s\n", campaigns::summary_line(s).c_str());
  if (s.interrupted) {
    std::printf("interrupted: %s keeps %llu finished runs; run the same command with --resume to complete it\n",
                o.output.c_str(), static_cast<unsigned long long>(s.n_done));
    return 130;
  }
  if (campaign.until_ci && !s.stopped_by_ci)
    std::printf("note: --until-ci %g not reached within %llu runs (final width %.4g); raise --runs to go further\n",
                *campaign.until_ci, static_cast<unsigned long long>(campaign.n_runs), s.ci_width);
  std::printf("results: %s\n", o.output.c_str());
  return 0;
}

}  // namespace

void add_campaign_command(CLI::App& root, Registry& registry) {
  auto options = std::make_shared<CampaignCommandOptions>();
  CLI::App* app = root.add_subcommand(
      "campaign", "fly a dispersion campaign (all cores; --shard K/N for batch jobs; mpirun for MPI ranks)");
  app->add_option("campaign", options->input, "campaign TOML file (docs/campaign_format.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("-o,--output", options->output, "results HDF5 file (default results.h5)");
  app->add_option("--runs", options->runs, "number of runs (overrides n_runs; the cap with --until-ci)");
  app->add_option("--seed", options->seed, "master seed (overrides seed)");
  app->add_option("--threads", options->threads, "OpenMP threads (default: all cores)");
  app->add_option("--chunk-lanes", options->chunk_lanes, "lanes per chunk (default 128; results do not depend on it)");
  app->add_option("--shard", options->shard, "fly only the runs i with i % N == K, as K/N");
  app->add_flag("--resume", options->resume, "continue an interrupted results file (same campaign and options)");
  app->add_option("--until-ci", options->until_ci,
                  "stop once the Wilson 95 % interval of the landing rate is narrower than this width (e.g. 0.01)")
      ->check(finite_number());
  app->add_option("--ci-check-runs", options->ci_check_runs,
                  "with --until-ci: evaluate the rule every this many runs (default 200)");
  app->add_option("--trajectories", options->trajectories, "decimated trajectories: none, sample:K (runs 0..K-1) or all");
  app->add_option("--decimate-hz", options->decimate_hz, "trajectory rate [Hz] (overrides output.decimate_hz)")
      ->check(finite_number());
  app->add_option("--mission", options->mission,
                  "fly the campaign's dispersions on this mission TOML instead of the one its 'mission' key names");
  app->add_option("--progress", options->progress, "auto (bar on a terminal, log lines otherwise), bar, log or quiet");
  app->add_flag("--no-sync", options->no_sync, "do not fsync each committed chunk (kill -9 safety is kept)");
  registry.emplace_back(app, [options, app] {
    // The effective command line, for the file's notes (options as parsed, in a fixed order).
    std::string& line = options->command_line;
    line = "touchdown campaign " + options->input + " -o " + options->output;
    for (const CLI::Option* opt : app->get_options())
      if (opt->count() > 0 && opt->get_name() != "campaign" && opt->get_name() != "-o,--output" &&
          opt->get_name() != "--help" && opt->get_name() != "-h,--help") {
        line += " " + opt->get_name(false, true).substr(opt->get_name(false, true).rfind(',') + 1);
        for (const std::string& r : opt->results()) line += " " + r;
      }
    return run_campaign_command(*options);
  });
}

}  // namespace touchdown::cli
