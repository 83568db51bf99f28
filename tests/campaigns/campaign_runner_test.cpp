// Records and determinism of the campaign runner (campaigns/campaign_runner.h) on the 8 s test
// mission (tests/data/campaigns/short.toml): the run-ordered records and trajectories are bitwise
// identical for 1 or 2 threads, any chunk size, shard splits merged, and a run re-flown alone.
// Interruption, resume and adaptive stopping: campaign_resume_test.cpp.
#include "campaigns/campaign_runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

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
