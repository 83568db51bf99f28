// Records and determinism of the campaign runner (campaigns/campaign_runner.h) on the 8 s test
// mission (tests/data/campaigns/short.toml): the run-ordered records and trajectories are bitwise
// identical for 1 or 2 threads, any chunk size, shard splits merged, and a run re-flown alone.
// Interruption, resume and adaptive stopping: campaign_resume_test.cpp.
#include "campaigns/campaign_runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "campaigns/results_file.h"
#include "common/error.h"
#include "runner_test_support.h"

namespace {

using namespace runner_test;
using ::testing::HasSubstr;

TEST_F(CampaignRunner, WritesEveryRunWithDrawsOutcomesAndSampleTrajectories) {
  const tc::RunnerSummary s = tc::run_campaign(campaign(), options("a.h5", 1, 128));
  EXPECT_TRUE(s.complete);
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(s.n_done, 12u);
  EXPECT_EQ(s.n_flown, 12u);
  const tc::ResultsReader r = tc::ResultsReader::open(dir_ / "a.h5");
  EXPECT_EQ(r.n_rows(), 12u);
  EXPECT_EQ(r.metadata().master_seed, 77u);
  EXPECT_EQ(r.metadata().campaign_toml, campaign().spec.config_text);
  EXPECT_EQ(r.metadata().mission_toml, campaign().mission.config_text);
  EXPECT_EQ(r.metadata().aero_db_sha256.size(), 64u);
  EXPECT_THAT(r.metadata().outcome_classes, ::testing::ElementsAre("in_flight", "landed", "hard_landing", "tipped_over",
                                                                    "missed_target", "out_of_propellant",
                                                                    "structural_limit", "numerical_failure", "timeout"));
  // Every draw column, the outputs, the event times.
  for (const char* name : {"engine_thrust_scale[8]", "engine_out_occurred", "gnss_outage_start_s[1]", "outcome",
                           "reason", "touchdown_north_m", "miss_distance_m", "touchdown_tilt_deg",
                           "propellant_left_kg", "max_qbar_pa", "max_axial_g", "nav_error_at_touchdown_m",
                           "t_liftoff_s", "t_engine_failure_s", "wind_forecast_correction_north_mps",
                           "wind_forecast_correction_east_mps"})
    EXPECT_TRUE(r.has_column(name)) << name;
  // 8 s flights never reach the aerodynamic descent, where the wind estimate corrects the forecast.
  for (double c : r.float64("wind_forecast_correction_north_mps", tc::RowOrder::by_run)) EXPECT_EQ(c, 0.0);
  EXPECT_EQ(r.column("touchdown_north_m").frame, "T");
  // The draws in the file are the sampler's.
  const auto runs = r.run_index(tc::RowOrder::by_run);
  const auto thrust = r.float64("engine_thrust_scale[2]", tc::RowOrder::by_run);
  const std::size_t c = campaign().dispersions->sampler().column_index("engine_thrust_scale[2]");
  for (std::size_t k = 0; k < runs.size(); ++k) EXPECT_EQ(thrust[k], campaign().dispersions->sampler().sample_run(runs[k])[c]);
  // The 8 s flights end as timeouts, and an engine failure in the window shows as an event.
  const auto outcomes = r.category("outcome", tc::RowOrder::by_run);
  for (std::uint8_t o : outcomes) EXPECT_EQ(o, static_cast<std::uint8_t>(touchdown::core::Outcome::timeout));
  const auto occurred = r.float64("engine_out_occurred", tc::RowOrder::by_run);
  const auto t_fail = r.float64("t_engine_failure_s", tc::RowOrder::by_run);
  const auto t_draw = r.float64("engine_out_time_s", tc::RowOrder::by_run);
  int failures = 0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (occurred[k] > 0.5) {
      ++failures;
      // A failure acts at the next guidance update (50 Hz in the mission): within one period.
      EXPECT_GE(t_fail[k], t_draw[k]) << "run " << runs[k];
      EXPECT_LE(t_fail[k], t_draw[k] + 0.02 + 1e-9) << "run " << runs[k];
    } else {
      EXPECT_TRUE(std::isnan(t_fail[k])) << "run " << runs[k];
    }
  }
  EXPECT_GT(failures, 0);  // p = 0.5 over 12 runs; the draws are fixed by the seed
  EXPECT_EQ(r.trajectory_runs(), (std::vector<std::uint64_t>{0, 1, 2}));
}

TEST_F(CampaignRunner, RecordsDoNotDependOnThreadsOrChunkSize) {
  tc::run_campaign(campaign(), options("t1.h5", 1, 128));
  tc::run_campaign(campaign(), options("t2.h5", 2, 5));
  tc::run_campaign(campaign(), options("c1.h5", 2, 1));
  const Snapshot a = snapshot(dir_ / "t1.h5");
  expect_identical(a, snapshot(dir_ / "t2.h5"), "2 threads, 5-lane chunks");
  expect_identical(a, snapshot(dir_ / "c1.h5"), "1-lane chunks");
}

TEST_F(CampaignRunner, MergedShardsEqualTheSingleRun) {
  tc::run_campaign(campaign(), options("all.h5", 1, 128));
  std::vector<fs::path> shards;
  for (std::uint64_t k = 0; k < 3; ++k) {
    tc::RunnerOptions o = options("s" + std::to_string(k) + ".h5", 1, 3);
    o.shard = {k, 3};
    const tc::RunnerSummary s = tc::run_campaign(campaign(), o);
    EXPECT_EQ(s.n_done, 4u);
    EXPECT_TRUE(s.complete);
    shards.push_back(o.output);
  }
  const tc::ResultsReader shard1 = tc::ResultsReader::open(shards[1]);
  for (std::uint64_t run : shard1.run_index()) EXPECT_EQ(run % 3, 1u);
  tc::merge_results(shards, dir_ / "merged.h5");
  expect_identical(snapshot(dir_ / "all.h5"), snapshot(dir_ / "merged.h5"), "3 shards merged");
}

TEST_F(CampaignRunner, ARunFlownAloneReproducesItsRecord) {
  tc::run_campaign(campaign(), options("a.h5", 2, 4));
  const Snapshot a = snapshot(dir_ / "a.h5");
  const tc::ResultsSchema schema = tc::campaign_results_schema(campaign());
  for (std::uint64_t run : {1ULL, 7ULL}) {
    touchdown::core::TrajectoryRecorder trajectory(touchdown::core::mission_columns(9, 4));
    const touchdown::core::MissionRecord record = tc::fly_run_alone(campaign(), run, &trajectory);
    tc::ResultsChunk chunk(schema.columns, 1);
    chunk.resize(1);
    tc::fill_result_row(campaign(), run, campaign().dispersions->sampler().sample_run(run), record, chunk, 0);
    std::size_t c = 0;
    for (const tc::ResultColumn& col : schema.columns) {
      std::string alone;
      switch (col.type) {
        case tc::ColumnType::float64: alone = bytes_of(std::vector<double>{chunk.float64(c)[0]}); break;
        case tc::ColumnType::int64: alone = bytes_of(std::vector<std::int64_t>{chunk.int64(c)[0]}); break;
        case tc::ColumnType::category: alone = bytes_of(std::vector<std::uint8_t>{chunk.category(c)[0]}); break;
        case tc::ColumnType::text: alone = chunk.text(c)[0] + '\0'; break;
      }
      std::string in_file;
      if (col.type == tc::ColumnType::text) {
        std::size_t start = 0;
        for (std::uint64_t k = 0; k < run; ++k) start = a.columns[c].find('\0', start) + 1;
        in_file = a.columns[c].substr(start, a.columns[c].find('\0', start) - start + 1);
      } else {
        const std::size_t width = alone.size();
        in_file = a.columns[c].substr(run * width, width);
      }
      EXPECT_TRUE(alone == in_file) << "run " << run << " column " << col.name;
      ++c;
    }
    // Run 1 keeps a trajectory (sample:3): the one flown alone is the same, sample for sample.
    if (run == 1) {
      const tc::RunTrajectory t = tc::ResultsReader::open(dir_ / "a.h5").trajectory(1);
      ASSERT_EQ(t.n_samples, trajectory.rows());
      for (std::size_t col = 0; col < t.n_columns; ++col)
        for (std::size_t row = 0; row < t.n_samples; ++row)
          ASSERT_EQ(std::memcmp(&t.row_major[row * t.n_columns + col], &trajectory.column(col)[row], sizeof(double)), 0)
              << "column " << col << " row " << row;
    }
  }
}

TEST(WilsonInterval, MatchesNewcombesTable) {
  // Newcombe (1998), Statistics in Medicine 17:857-872, table II, method 3 (Wilson score):
  // 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605; 0/20 -> 0.0000-0.1611; 1/29 -> 0.0061-0.1718.
  constexpr double kTol = 5e-5;  // the table's four decimals
  auto check = [&](std::uint64_t x, std::uint64_t n, double lo, double hi) {
    const tc::WilsonInterval w = tc::wilson_interval_95(x, n);
    EXPECT_NEAR(w.lower, lo, kTol) << x << "/" << n;
    EXPECT_NEAR(w.upper, hi, kTol) << x << "/" << n;
  };
  check(81, 263, 0.2553, 0.3662);
  check(15, 148, 0.0624, 0.1605);
  check(0, 20, 0.0, 0.1611);
  check(1, 29, 0.0061, 0.1718);
}

TEST(ChunkBalancing, SharesTheOutstandingWorkIncludingTheChunksInFlight) {
  constexpr double kSpr = 0.01;  // [s] per run
  using Loads = std::vector<tc::ThreadLoad>;
  const auto lanes = [](std::uint64_t left, const Loads& loads, double now, std::size_t chunk = 128) {
    return tc::balanced_chunk_lanes(left, loads, 0, now, chunk);
  };
  // Far from the end: whole chunks.
  EXPECT_EQ(lanes(10000, Loads{{0, 0, kSpr}, {128, 0, kSpr}}, 0.0), 128u);
  // 128 runs left, the other thread's 128-run chunk just begun: all 128 (an equal share of the runs
  // left alone would be 64).
  EXPECT_EQ(lanes(128, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 5.0), 128u);
  // Its chunk 90 % done, 0.128 s to go: (128 + 12.8) / 2 = 70.4, the nearest whole block of 8: 72.
  EXPECT_EQ(lanes(128, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 5.0 + 1.152), 72u);
  // It is past its expected end: it is taken to be free now, an equal share.
  EXPECT_EQ(lanes(128, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 9.0), 64u);
  // The other thread flies twice as fast, free now: a third of the runs left (42.7 -> 40).
  EXPECT_EQ(lanes(128, Loads{{0, 0, kSpr}, {0, 0, kSpr / 2}}, 9.0), 40u);
  // This thread has no rate yet: it takes the mean of the others'.
  EXPECT_EQ(lanes(128, Loads{{0, 0, 0.0}, {128, 5.0, kSpr}}, 5.0), 128u);
  // No rate measured at all: the chunk in flight counts in full, whatever its age.
  EXPECT_EQ(lanes(128, Loads{{0, 0, 0.0}, {128, 5.0, 0.0}}, 100.0), 128u);
  // Three threads, one 64-run chunk just begun: its 64 runs to go are more than an equal share of
  // all (53.3), so the two free threads share the 96 runs left.
  EXPECT_EQ(lanes(96, Loads{{0, 0, kSpr}, {64, 1.0, kSpr}, {0, 0, kSpr}}, 1.0), 48u);
  // ... and with 192 left they share the 256 outstanding: 85.3 -> 88.
  EXPECT_EQ(lanes(192, Loads{{0, 0, kSpr}, {64, 1.0, kSpr}, {0, 0, kSpr}}, 1.0), 88u);
  // Small shares are not rounded up to a block; never more than the runs left or the chunk size.
  EXPECT_EQ(lanes(12, Loads{{0, 0, kSpr}, {0, 0, kSpr}}, 0.0), 6u);
  EXPECT_EQ(lanes(5, Loads{{0, 0, kSpr}, {0, 0, kSpr}}, 0.0), 3u);
  EXPECT_EQ(lanes(1, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 5.0), 1u);
  EXPECT_EQ(lanes(0, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 5.0), 0u);
  EXPECT_EQ(lanes(128, Loads{{0, 0, kSpr}, {128, 5.0, kSpr}}, 5.0, 32), 32u);
  EXPECT_EQ(lanes(7, Loads{{0, 0, kSpr}}, 0.0), 7u);  // one thread: all of it
}

TEST(ChunkBalancing, ThreadsEndARoundTogetherWithoutFragments) {
  // The runner's grab loop, simulated: each thread takes a chunk when it is free; a chunk of n runs
  // takes n times its thread's cost per run plus a fixed overhead. The schedule should end the
  // threads together without small chunks.
  constexpr double kOverhead_s = 0.02;
  struct Sim {
    std::vector<std::size_t> chunks;
    double end_gap_s = 0.0, makespan_s = 0.0;
  };
  const auto simulate = [&](std::uint64_t n_runs, const std::vector<double>& cost) {
    const std::size_t n = cost.size();
    Sim sim;
    constexpr std::size_t kMaxThreads = 4;
    std::vector<tc::ThreadLoad> loads(n);
    std::array<double, kMaxThreads> free_at{}, flown_s{}, flown_runs{};
    std::array<bool, kMaxThreads> done{};
    std::uint64_t left = n_runs;
    for (;;) {
      std::size_t t = n;  // the next thread free
      for (std::size_t j = 0; j < n; ++j)
        if (!done[j] && (t == n || free_at[j] < free_at[t])) t = j;
      if (t == n) break;
      const double now = free_at[t];
      if (loads[t].lanes > 0) {
        flown_s[t] += now - loads[t].started_s;
        flown_runs[t] += static_cast<double>(loads[t].lanes);
        loads[t].s_per_run = flown_s[t] / flown_runs[t];
        loads[t].lanes = 0;
      }
      const std::size_t lanes = tc::balanced_chunk_lanes(left, loads, t, now, 128);
      if (lanes == 0) {
        done[t] = true;
        continue;
      }
      left -= lanes;
      sim.chunks.push_back(lanes);
      loads[t].lanes = lanes;
      loads[t].started_s = now;
      free_at[t] = now + static_cast<double>(lanes) * cost[t] + kOverhead_s;
    }
    sim.makespan_s = *std::max_element(free_at.begin(), free_at.begin() + static_cast<std::ptrdiff_t>(n));
    sim.end_gap_s = sim.makespan_s - *std::min_element(free_at.begin(), free_at.begin() + static_cast<std::ptrdiff_t>(n));
    return sim;
  };
  // Equal threads: 512 runs are four chunks of 128 and end together (an equal share of the runs
  // left alone gave 128, 128, 128, 64, 32, 16, 8, 8).
  const Sim equal = simulate(512, std::vector<double>(2, 0.01));
  EXPECT_EQ(equal.chunks, (std::vector<std::size_t>{128, 128, 128, 128}));
  EXPECT_LT(equal.end_gap_s, 1e-9);
  // One thread 20 % slower (of two, and of three): the round ends within about a block of 8 runs
  // plus an overhead of each other, and within 3 % of an even split of the work. Two threads take
  // no chunk smaller than a block (three split the last block in two).
  const std::vector<std::vector<double>> costs{{0.01, 0.012}, {0.012, 0.01}, {0.01, 0.01, 0.012}};
  for (const std::vector<double>& cost : costs) {
    double rate = 0.0;
    for (double c : cost) rate += 1.0 / c;
    const double ideal_s = 512.0 / rate;
    const Sim uneven = simulate(512, cost);
    std::string seq;
    for (std::size_t c : uneven.chunks) seq += std::to_string(c) + " ";
    EXPECT_LT(uneven.end_gap_s, 8 * 0.012 + kOverhead_s) << seq;
    EXPECT_LT(uneven.makespan_s, 1.03 * ideal_s + 2 * kOverhead_s) << seq << uneven.makespan_s << " vs " << ideal_s;
    if (cost.size() == 2) {
      EXPECT_GE(*std::min_element(uneven.chunks.begin(), uneven.chunks.end()), 8u) << seq;
    }
  }
}

TEST(CampaignOptions, ParsesShardsAndTrajectorySelections) {
  EXPECT_EQ(tc::parse_shard("2/5", "--shard").index, 2u);
  EXPECT_EQ(tc::parse_shard("2/5", "--shard").count, 5u);
  for (const char* bad : {"5/5", "1", "a/3", "1/0", "-1/3", "1/3x"})
    EXPECT_THROW(tc::parse_shard(bad, "--shard"), touchdown::InputError) << bad;
  EXPECT_EQ(tc::to_string(tc::parse_trajectory_selection("sample:7", "--trajectories")), "sample:7");
  EXPECT_EQ(tc::to_string(tc::parse_trajectory_selection("all", "--trajectories")), "all");
  for (const char* bad : {"sample", "sample:0", "some", "sample:x"})
    EXPECT_THROW(tc::parse_trajectory_selection(bad, "--trajectories"), touchdown::InputError) << bad;
  const tc::ShardSpec s{1, 3};
  EXPECT_EQ(s.runs_in(12), 4u);
  EXPECT_EQ(s.runs_in(11), 4u);  // 1, 4, 7, 10
  EXPECT_EQ(s.runs_in(10), 3u);  // 1, 4, 7
}

}  // namespace
