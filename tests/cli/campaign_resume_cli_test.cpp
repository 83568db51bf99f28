// `touchdown campaign` as a batch scheduler and an impatient user run it: shard files joined by
// `touchdown merge` equal the single run, and Ctrl-C (SIGINT) or kill -9 followed by --resume
// equal the uninterrupted run, bit for bit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "campaign_cli_support.h"
#include "campaigns/results_file.h"

namespace {

using namespace campaign_cli_test;
using ::testing::HasSubstr;

TEST_F(CampaignCli, ShardFilesMergedEqualTheSingleRun) {
  ASSERT_EQ(run("campaign " + kCampaign + " -o " + path("one.h5") + kQuiet).exit_code, 0);
  std::string shards;
  for (int k = 0; k < 2; ++k) {
    const Result r = run("campaign " + kCampaign + " -o " + path("s" + std::to_string(k) + ".h5") + " --shard " +
                         std::to_string(k) + "/2 --threads 1 --chunk-lanes 2" + kQuiet);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("6 of 6 runs done"));
    shards += " " + path("s" + std::to_string(k) + ".h5");
  }
  const Result m = run("merge" + shards + " -o " + path("merged.h5"));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_THAT(m.out, HasSubstr("12 runs"));
  EXPECT_EQ(contents(path("one.h5")), contents(path("merged.h5")));
  // A missing shard is refused.
  const Result bad = run("merge " + path("s0.h5") + " -o " + path("half.h5"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("runs are in no input"));
}

TEST_F(CampaignCli, AMissionOnTheCommandLineReplacesTheCampaignsAndResumeAndReplayKeepIt) {
  // The campaign's dispersions flown on another mission (here the test mission cut at 6 s instead
  // of 8 s, its vehicle path made absolute for the copy's folder): recorded as the setting
  // mission_file with the mission's text, so that --resume without it is refused, and replay
  // rebuilds the campaign with it.
  std::string text = read(kMission);
  const std::string vehicle_key = "vehicle = \"../../../data/vehicles/booster.toml\"";
  const std::string limit_key = "max_time_s = 8.0";
  ASSERT_NE(text.find(vehicle_key), std::string::npos);
  ASSERT_NE(text.find(limit_key), std::string::npos);
  text.replace(text.find(vehicle_key), vehicle_key.size(),
               "vehicle = \"" + std::string(TOUCHDOWN_SOURCE_DIR) + "/data/vehicles/booster.toml\"");
  text.replace(text.find(limit_key), limit_key.size(), "max_time_s = 6.0");
  const fs::path other = write("other_mission.toml", text);
  const std::string flags = " --threads 1 --chunk-lanes 3" + std::string(kQuiet);
  const Result cut = run("campaign " + kCampaign + " --mission " + other.string() + " -o " + path("m.h5") + flags,
                         "TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS=1:2");
  ASSERT_EQ(cut.exit_code, 130) << cut.err;
  {
    const tc::ResultsReader r = tc::ResultsReader::open(path("m.h5"));
    EXPECT_EQ(r.metadata().mission_toml, text);
    bool recorded = false;
    for (const auto& [key, value] : r.metadata().settings) recorded = recorded || (key == "mission_file" && value == other.string());
    EXPECT_TRUE(recorded);
    const std::vector<double> t_end = r.float64("t_end_s", tc::RowOrder::by_run);
    for (double t : t_end) EXPECT_LE(t, 6.0 + 1e-9);  // the other mission's limit, not the campaign's
  }
  const Result without = run("campaign " + kCampaign + " -o " + path("m.h5") + " --resume" + flags);
  EXPECT_EQ(without.exit_code, 2);
  EXPECT_THAT(without.err, HasSubstr("mission TOML differs"));
  EXPECT_THAT(without.err, HasSubstr("mission_file=" + other.string()));
  const Result with = run("campaign " + kCampaign + " --mission " + other.string() + " -o " + path("m.h5") + " --resume" + flags);
  ASSERT_EQ(with.exit_code, 0) << with.err;
  ASSERT_EQ(run("campaign " + kCampaign + " --mission " + other.string() + " -o " + path("whole.h5") + kQuiet).exit_code, 0);
  EXPECT_EQ(contents(path("whole.h5")), contents(path("m.h5")));
  const Result replay = run("replay " + path("m.h5") + " --campaign " + kCampaign + " --run 1 -o " + path("replay"));
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  EXPECT_THAT(replay.out, HasSubstr("reproduced exactly"));
  const Result missing = run("campaign " + kCampaign + " --mission " + path("nope.toml") + " -o " + path("n.h5") + kQuiet);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("--mission " + path("nope.toml")));
  const Result empty = run("campaign " + kCampaign + " --mission '' -o " + path("e.h5") + kQuiet);
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_THAT(empty.err, HasSubstr("--mission: empty path"));
}

TEST_F(CampaignCli, CtrlCStopsCleanlyAndResumeCompletesIdentically) {
  ASSERT_EQ(run("campaign " + kCampaign + " -o " + path("full.h5") + kQuiet).exit_code, 0);
  // SIGINT (2) after the first committed 3-lane chunk, through the real signal handler.
  const Result cut = run("campaign " + kCampaign + " -o " + path("cut.h5") + " --threads 1 --chunk-lanes 3" + kQuiet,
                         "TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS=1:2");
  ASSERT_EQ(cut.exit_code, 130) << cut.err;
  EXPECT_THAT(cut.err, HasSubstr("stopping after the chunks in flight"));
  EXPECT_THAT(cut.out, HasSubstr("--resume"));
  EXPECT_EQ(tc::ResultsReader::open(path("cut.h5")).n_rows(), 3u);
  const Result rest = run("campaign " + kCampaign + " -o " + path("cut.h5") + " --resume --threads 2" + kQuiet);
  ASSERT_EQ(rest.exit_code, 0) << rest.err;
  EXPECT_THAT(rest.out, HasSubstr("9 flown now"));
  EXPECT_EQ(contents(path("full.h5")), contents(path("cut.h5")));
}

TEST_F(CampaignCli, KillMinus9LeavesAResumableFile) {
  ASSERT_EQ(run("campaign " + kCampaign + " -o " + path("full.h5") + kQuiet).exit_code, 0);
  // SIGKILL (9) after the second committed chunk: no handler, no cleanup.
  const Result killed = run("campaign " + kCampaign + " -o " + path("k.h5") + " --threads 1 --chunk-lanes 2" + kQuiet,
                            "TOUCHDOWN_TEST_RAISE_AFTER_CHUNKS=2:9");
  ASSERT_EQ(killed.exit_code, 128 + 9) << killed.err;
  {
    const tc::ResultsReader r = tc::ResultsReader::open(path("k.h5"));
    EXPECT_FALSE(r.is_complete());
    EXPECT_EQ(r.n_rows(), 4u);
  }
  const Result rest = run("campaign " + kCampaign + " -o " + path("k.h5") + " --resume" + kQuiet);
  ASSERT_EQ(rest.exit_code, 0) << rest.err;
  EXPECT_EQ(contents(path("full.h5")), contents(path("k.h5")));
}

}  // namespace
