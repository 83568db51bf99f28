#include "campaigns/campaign_mpi.h"

#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>

#include "common/error.h"

#ifdef TOUCHDOWN_HAVE_MPI
// The C API only (the deprecated C++ bindings would need libmpi_cxx).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace touchdown::campaigns {
namespace fs = std::filesystem;

bool mpi_built() {
#ifdef TOUCHDOWN_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool mpi_launched() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name)) return std::atoi(value) > 1;
  }
  return false;
}

fs::path mpi_shard_path(const fs::path& output, int rank, int ranks) {
  fs::path p = output;
  const std::string name = output.stem().string() + ".rank-" + std::to_string(rank) + "-of-" + std::to_string(ranks) +
                           output.extension().string();
  p.replace_filename(name);
  return p;
}

#ifndef TOUCHDOWN_HAVE_MPI

MpiCampaignSummary run_campaign_mpi(const fs::path&, const CampaignOverrides&, RunnerOptions) {
  throw WorkError("this touchdown was built without MPI (install libopenmpi-dev and reconfigure), so it cannot run "
                  "under mpirun; use --shard K/N and `touchdown merge` instead");
}

#else

namespace {

/// True if `output` is a finished results file of the same campaign (a resume after the merge).
bool already_merged(const fs::path& output, const ResultsMetadata& meta) {
  std::error_code ec;
  if (!fs::exists(output, ec)) return false;
  const ResultsReader reader = ResultsReader::open(output);
  const ResultsMetadata& m = reader.metadata();
  return reader.is_complete() && m.campaign_toml == meta.campaign_toml && m.mission_toml == meta.mission_toml &&
         m.master_seed == meta.master_seed && m.n_runs == meta.n_runs && m.settings == meta.settings &&
         m.shard_count == 1;
}

}  // namespace

MpiCampaignSummary run_campaign_mpi(const fs::path& campaign_file, const CampaignOverrides& overrides,
                                    RunnerOptions options) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  struct Finalizer {
    ~Finalizer() { MPI_Finalize(); }
  } finalizer;
  MpiCampaignSummary out;
  MPI_Comm_rank(MPI_COMM_WORLD, &out.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &out.ranks);
  const int rank = out.rank, ranks = out.ranks;
  const std::string tag = "rank " + std::to_string(rank) + "/" + std::to_string(ranks) + ": ";

  // Threads per rank: share the node's processors among its ranks.
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node);
  int local_ranks = 1;
  MPI_Comm_size(node, &local_ranks);
  MPI_Comm_free(&node);
  if (options.threads <= 0 && !std::getenv("OMP_NUM_THREADS"))
    options.threads = std::max(1, omp_get_num_procs() / std::max(1, local_ranks));

  const fs::path final_output = options.output;
  int code = 0;
  bool input_error = false;
  bool skipped = false;  // the merged file was already complete
  std::string message;
  RunnerSummary mine;
  try {
    if (options.shard.count != 1)
      throw InputError("--shard cannot be combined with mpirun: the MPI ranks are the shards (rank r flies shard r/R)");
    const Campaign campaign = load_mission_campaign(campaign_file, overrides);
    if (ranks == 1) {
      mine = run_campaign(campaign, options);
    } else {
      const ShardSpec shard{static_cast<std::uint64_t>(rank), static_cast<std::uint64_t>(ranks)};
      std::error_code ec;
      if (options.resume && !fs::exists(mpi_shard_path(final_output, rank, ranks), ec) &&
          already_merged(final_output, campaign_results_metadata(campaign, {}))) {
        skipped = true;
        const ResultsReader reader = ResultsReader::open(final_output);
        const auto runs = reader.run_index();
        const auto outcomes = reader.category("outcome");
        mine.n_planned = shard.runs_in(campaign.n_runs);
        for (std::size_t k = 0; k < runs.size(); ++k)
          if (shard.contains(runs[k])) {
            ++mine.n_done;
            if (outcomes[k] < core::kNumOutcomes) ++mine.outcome_counts[outcomes[k]];
          }
        mine.complete = true;
      } else {
        options.shard = shard;
        options.output = mpi_shard_path(final_output, rank, ranks);
        // --until-ci: after every round the ranks add up their landed counts (and stop together
        // when any of them must stop), so each applies the rule to the whole campaign's count.
        options.round_reduce = [](std::uint64_t& landed, bool& stop) {
          unsigned long long landed_here = landed, total = 0;
          MPI_Allreduce(&landed_here, &total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
          int stop_mine = stop ? 1 : 0, stop_any = 0;
          MPI_Allreduce(&stop_mine, &stop_any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
          landed = total;
          stop = stop_any != 0;
        };
        options.progress_prefix = tag;
        if (rank != 0) options.progress = ProgressStyle::quiet;
        mine = run_campaign(campaign, options);
      }
    }
  } catch (const InputError& e) {
    code = 2;
    input_error = true;
    message = e.what();
  } catch (const std::exception& e) {
    code = 1;
    message = e.what();
  }
  if (code == 0 && mine.interrupted) code = 130;

  // Messages: an InputError is the same on every rank (same files), so rank 0 says it once.
  int code_rank0 = code;
  MPI_Bcast(&code_rank0, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (code == 1 || code == 2) {
    if (!input_error || rank == 0 || code_rank0 != 2)
      std::cerr << "touchdown: " << (code == 2 ? "error: " : "failed: ") << (ranks > 1 ? tag : "") << message << "\n";
  }
  int worst = 0;
  MPI_Allreduce(&code, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);

  // Totals over the ranks.
  {
    unsigned long long mine_counts[4 + core::kNumOutcomes], total_counts[4 + core::kNumOutcomes];
    mine_counts[0] = mine.n_planned;
    mine_counts[1] = mine.n_done;
    mine_counts[2] = mine.n_flown;
    mine_counts[3] = mine.n_resumed;
    for (int k = 0; k < core::kNumOutcomes; ++k) mine_counts[4 + k] = mine.outcome_counts[static_cast<std::size_t>(k)];
    MPI_Allreduce(mine_counts, total_counts, 4 + core::kNumOutcomes, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    out.total = mine;
    out.total.n_planned = total_counts[0];
    out.total.n_done = total_counts[1];
    out.total.n_flown = total_counts[2];
    out.total.n_resumed = total_counts[3];
    for (int k = 0; k < core::kNumOutcomes; ++k) out.total.outcome_counts[static_cast<std::size_t>(k)] = total_counts[4 + k];
    double wall = mine.wall_s;
    MPI_Allreduce(&mine.wall_s, &wall, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    out.total.wall_s = wall;
    int threads = mine.threads;
    MPI_Allreduce(&mine.threads, &threads, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    out.total.threads = threads;
    int all_complete = mine.complete ? 1 : 0, complete = 0;
    MPI_Allreduce(&all_complete, &complete, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    out.total.complete = complete == 1;
    out.total.interrupted = worst == 130;
  }

  // Merge on rank 0 once every shard is complete.
  if (worst == 0 && ranks > 1 && out.total.complete) {
    int merge_code = 0;
    if (rank == 0 && !skipped) {
      std::vector<fs::path> shards;
      for (int r = 0; r < ranks; ++r) shards.push_back(mpi_shard_path(final_output, r, ranks));
      try {
        merge_results(shards, final_output);
        for (const fs::path& p : shards) {
          std::error_code ec;
          fs::remove(p, ec);
        }
      } catch (const InputError& e) {
        merge_code = 2;
        std::cerr << "touchdown: error: merging the rank files: " << e.what() << "\n";
      } catch (const std::exception& e) {
        merge_code = 1;
        std::cerr << "touchdown: failed: merging the rank files: " << e.what() << "\n";
      }
    }
    MPI_Bcast(&merge_code, 1, MPI_INT, 0, MPI_COMM_WORLD);
    worst = merge_code;
    out.merged = merge_code == 0;
  } else if (worst == 0 && ranks == 1) {
    out.merged = mine.complete;
  }
  out.exit_code = worst;
  return out;
}

#endif

}  // namespace touchdown::campaigns
