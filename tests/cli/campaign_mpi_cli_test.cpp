// `mpirun -n 2 touchdown campaign` (registered with ctest like every test, so CI runs the MPI
// path): two ranks give the file a single process writes, record for record; bad input exits 2
// on every rank with one message.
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

TEST_F(CampaignCli, TwoMpiRanksEqualTheSingleRun) {
#ifndef TOUCHDOWN_HAVE_MPI
  GTEST_SKIP() << "built without MPI";
#else
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  ASSERT_EQ(run("campaign " + kCampaign + " -o " + path("one.h5") + kQuiet).exit_code, 0);
  // CI runs as root in a container: Open MPI needs --allow-run-as-root, and --oversubscribe lets
  // 2 ranks start on a machine that reports fewer slots.
  // (LeakSanitizer would report Open MPI's own allocations in a debug-asan build: off for the ranks.)
  const std::string mpirun = "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS -n 2";
  const Result r = run("campaign " + kCampaign + " -o " + path("mpi.h5") + " --chunk-lanes 4" + kQuiet, mpirun);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("12 of 12 runs done"));
  EXPECT_THAT(r.out, HasSubstr("(2 ranks)"));
  EXPECT_FALSE(fs::exists(path("mpi.rank-0-of-2.h5")));  // merged, then removed
  EXPECT_EQ(contents(path("one.h5")), contents(path("mpi.h5")));
  const tc::ResultsReader merged = tc::ResultsReader::open(path("mpi.h5"));
  EXPECT_EQ(merged.metadata().shard_count, 1u);
  // Adaptive stopping on the ranks: they add up their counts after every round of 4 runs and stop
  // together; the merged file equals the single process's adaptive run, record for record.
  const std::string adaptive = " --until-ci 0.9 --ci-check-runs 4";
  ASSERT_EQ(run("campaign " + kCampaign + " -o " + path("one_ci.h5") + adaptive + kQuiet).exit_code, 0);
  const Result ci = run("campaign " + kCampaign + " -o " + path("mpi_ci.h5") + adaptive + " --chunk-lanes 2" + kQuiet, mpirun);
  ASSERT_EQ(ci.exit_code, 0) << ci.out << ci.err;
  const tc::ResultsReader one_ci = tc::ResultsReader::open(path("one_ci.h5"));
  ASSERT_LT(one_ci.n_rows(), 12u);  // the rule stopped it before the 12 runs
  EXPECT_EQ(one_ci.n_rows() % 4, 0u);
  EXPECT_EQ(contents(path("one_ci.h5")), contents(path("mpi_ci.h5")));
  // Bad input under MPI: exit 2 on every rank, the message printed once.
  const Result bad = run("campaign " + kCampaign + " -o " + path("x.h5") + " --shard 0/2" + kQuiet, mpirun);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("cannot be combined with mpirun"));
  EXPECT_EQ(bad.err.find("cannot be combined"), bad.err.rfind("cannot be combined"));
#endif
}

}  // namespace
