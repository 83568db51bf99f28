// Interruption, resume and adaptive stopping of the campaign runner (campaigns/campaign_runner.h)
// on the 8 s test mission: a campaign stopped by SIGINT and resumed (with other threads and
// chunks) equals the uninterrupted one bit for bit, a file of another campaign is not resumed,
// and --until-ci stops at a fixed checkpoint whatever the threads; adaptive shards that share their
// counts after every round (as MPI ranks do) merge to the single-process run, also when one of them
// resumes an already finished file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "campaigns/campaign_runner.h"
#include "campaigns/results_file.h"
#include "common/error.h"
#include "runner_test_support.h"

namespace {

using namespace runner_test;
using ::testing::HasSubstr;

TEST_F(CampaignRunner, ResumeAfterAnInterruptionEqualsTheUninterruptedRun) {
  tc::run_campaign(campaign(), options("full.h5", 1, 128));
  // SIGINT through the installed handler after the first 4-run chunk: the runner stops cleanly.
  tc::RunnerOptions o = options("cut.h5", 1, 4);
  o.raise_after_chunks = std::make_pair(std::uint64_t{1}, SIGINT);
  const tc::RunnerSummary cut = tc::run_campaign(campaign(), o);
  EXPECT_TRUE(cut.interrupted);
  EXPECT_FALSE(cut.complete);
  EXPECT_EQ(cut.n_done, 4u);
  {
    const tc::ResultsReader r = tc::ResultsReader::open(o.output);
    EXPECT_FALSE(r.is_complete());
    EXPECT_EQ(r.n_rows(), 4u);
  }
  o.raise_after_chunks.reset();
  o.resume = true;
  o.threads = 2;
  o.chunk_lanes = 3;
  const tc::RunnerSummary rest = tc::run_campaign(campaign(), o);
  EXPECT_TRUE(rest.complete);
  EXPECT_EQ(rest.n_resumed, 4u);
  EXPECT_EQ(rest.n_flown, 8u);
  EXPECT_EQ(rest.n_done, 12u);
  expect_identical(snapshot(dir_ / "full.h5"), snapshot(o.output), "interrupted and resumed");
  // Resuming a finished file changes nothing.
  const tc::RunnerSummary again = tc::run_campaign(campaign(), o);
  EXPECT_TRUE(again.complete);
  EXPECT_EQ(again.n_flown, 0u);
}

TEST_F(CampaignRunner, RefusesToResumeAFileOfAnotherCampaign) {
  tc::run_campaign(campaign(), options("a.h5", 1, 128));
  tc::CampaignOverrides other;
  other.seed = 78;
  const tc::Campaign c2 = tc::load_mission_campaign(kCampaign, other);
  tc::RunnerOptions o = options("a.h5", 1, 128);
  o.resume = true;
  try {
    tc::run_campaign(c2, o);
    FAIL() << "resumed a file of another seed";
  } catch (const touchdown::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("seed"));
  }
}

TEST_F(CampaignRunner, AdaptiveRuleStopsAtTheFirstCheckpointNarrowerThanTheWidth) {
  // Every 8 s run times out: 0 landed of n has the Wilson upper bound z^2 / (n + z^2), width
  // 0.490 at n = 4, 0.325 at n = 8: with --until-ci 0.4 checked every 4 runs the campaign stops
  // at 8 runs, whatever the threads and chunks.
  tc::CampaignOverrides adaptive;
  adaptive.until_ci = 0.4;
  adaptive.ci_check_runs = 4;
  const tc::Campaign c = tc::load_mission_campaign(kCampaign, adaptive);
  for (int threads : {1, 2}) {
    tc::RunnerOptions o = options("ci" + std::to_string(threads) + ".h5", threads, 3);
    const tc::RunnerSummary s = tc::run_campaign(c, o);
    EXPECT_TRUE(s.complete);
    EXPECT_TRUE(s.stopped_by_ci);
    EXPECT_EQ(s.n_done, 8u);
    EXPECT_NEAR(s.ci_width, 3.8414588206941254 / (8 + 3.8414588206941254), 1e-12);
    const tc::ResultsReader r = tc::ResultsReader::open(o.output);
    EXPECT_TRUE(r.is_complete());
    EXPECT_EQ(r.run_index(tc::RowOrder::by_run), (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  }
  tc::RunnerOptions sharded = options("x.h5", 1, 4);
  sharded.shard = {0, 2};
  EXPECT_THROW(tc::run_campaign(c, sharded), touchdown::InputError);
}

// The collective of RunnerOptions::round_reduce for `ranks` runners in threads of this process
// (what MPI_Allreduce does for campaign_mpi.cpp): sums the landed counts, ORs the stop flags, and
// from round `stop_after_round` on (1-based; 0: never) tells every rank to stop (a clean
// interruption of all ranks at the same round). A rank that waits more than 60 s fails the test
// instead of hanging it.
class Rendezvous {
 public:
  explicit Rendezvous(int ranks, int stop_after_round = 0) : ranks_(ranks), stop_after_(stop_after_round) {}
  void reduce(std::uint64_t& landed, bool& stop) {
    std::unique_lock<std::mutex> lock(mutex_);
    const std::uint64_t generation = generation_;
    sum_ += landed;
    any_stop_ = any_stop_ || stop;
    if (++arrived_ == ranks_) {
      ++rounds_;
      out_sum_ = sum_;
      out_stop_ = any_stop_ || (stop_after_ > 0 && rounds_ >= static_cast<std::uint64_t>(stop_after_));
      sum_ = 0;
      any_stop_ = false;
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
    } else if (!cv_.wait_for(lock, std::chrono::seconds(60), [&] { return generation_ != generation; })) {
      throw std::runtime_error("round_reduce: the other ranks did not arrive within 60 s");
    }
    landed = out_sum_;
    stop = out_stop_;
  }
  std::uint64_t rounds() const { return rounds_; }

 private:
  const int ranks_, stop_after_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int arrived_ = 0;
  std::uint64_t generation_ = 0, rounds_ = 0, sum_ = 0, out_sum_ = 0;
  bool any_stop_ = false, out_stop_ = false;
};

TEST_F(CampaignRunner, AdaptiveShardsSharingTheirCountsMergeToTheSingleProcessRunAlsoAfterAResume) {
  // The rule of the adaptive test above (0 landed: stops at 8 runs, checked every 4), flown by two
  // shards in threads of this process that share their counts after every round, as MPI ranks do
  // (no run of the 8 s mission lands, so this checks the rounds, the shared stop and the finished
  // rank's part in them, not the landed sum; the 2-rank MPI test flies the same campaign). Without
  // MPI, so it runs in every build.
  tc::CampaignOverrides adaptive;
  adaptive.until_ci = 0.4;
  adaptive.ci_check_runs = 4;
  const tc::Campaign c = tc::load_mission_campaign(kCampaign, adaptive);
  const tc::RunnerSummary single = tc::run_campaign(c, options("single.h5", 1, 3));
  ASSERT_TRUE(single.stopped_by_ci);
  ASSERT_EQ(single.n_done, 8u);

  auto fly_ranks = [&](const std::string& prefix, Rendezvous& rendezvous, bool resume) {
    std::vector<tc::RunnerSummary> out(2);
    std::vector<std::string> errors(2);
    std::vector<std::thread> ranks;
    for (std::uint32_t k = 0; k < 2; ++k) {
      ranks.emplace_back([&, k] {
        tc::RunnerOptions o = options(prefix + std::to_string(k) + ".h5", 1, 2);
        o.shard = {k, 2};
        o.resume = resume;
        o.handle_signals = false;
        o.round_reduce = [&](std::uint64_t& landed, bool& stop) { rendezvous.reduce(landed, stop); };
        try {
          out[k] = tc::run_campaign(c, o);
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
      });
    }
    for (std::thread& t : ranks) t.join();
    EXPECT_EQ(errors[0], "");
    EXPECT_EQ(errors[1], "");
    return out;
  };

  // Both ranks to the end: the rule stops both at 8 runs, and their files merge to the single run.
  Rendezvous together(2);
  const std::vector<tc::RunnerSummary> a = fly_ranks("a", together, false);
  for (const tc::RunnerSummary& s : a) {
    EXPECT_TRUE(s.complete);
    EXPECT_TRUE(s.stopped_by_ci);
    EXPECT_EQ(s.n_done, 4u);
  }
  EXPECT_EQ(together.rounds(), 2u);
  tc::merge_results({dir_ / "a0.h5", dir_ / "a1.h5"}, dir_ / "a.h5");
  expect_identical(snapshot(dir_ / "single.h5"), snapshot(dir_ / "a.h5"), "adaptive shards merged");

  // Both ranks stopped cleanly after the first round: resumable files of runs 0, 2 and 1, 3.
  Rendezvous cut(2, 1);
  const std::vector<tc::RunnerSummary> b = fly_ranks("b", cut, false);
  for (const tc::RunnerSummary& s : b) {
    EXPECT_TRUE(s.interrupted);
    EXPECT_FALSE(s.complete);
    EXPECT_EQ(s.n_done, 2u);
  }

  // A crash that caught rank 1 before rank 0 finished: rank 0 resumes its finished file (it only
  // takes part in the rounds, with its counts), rank 1 resumes its cut one and flies runs 5 and 7.
  fs::copy_file(dir_ / "a0.h5", dir_ / "c0.h5");
  fs::copy_file(dir_ / "b1.h5", dir_ / "c1.h5");
  Rendezvous resumed(2);
  const std::vector<tc::RunnerSummary> r = fly_ranks("c", resumed, true);
  EXPECT_TRUE(r[0].complete);
  EXPECT_EQ(r[0].n_resumed, 4u);
  EXPECT_TRUE(r[0].stopped_by_ci);
  EXPECT_TRUE(r[1].complete);
  EXPECT_EQ(r[1].n_resumed, 2u);
  EXPECT_EQ(r[1].n_flown, 2u);
  EXPECT_TRUE(r[1].stopped_by_ci);
  EXPECT_EQ(resumed.rounds(), 2u);
  tc::merge_results({dir_ / "c0.h5", dir_ / "c1.h5"}, dir_ / "c.h5");
  expect_identical(snapshot(dir_ / "single.h5"), snapshot(dir_ / "c.h5"), "finished rank resumed beside a cut one");
}

}  // namespace
