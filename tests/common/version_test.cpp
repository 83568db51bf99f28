#include "common/version.h"

#include <cstdio>
#include <memory>
#include <regex>
#include <string>

#include <gtest/gtest.h>

namespace {

// Output of a shell command (trailing newline removed), or "" when it fails.
std::string run(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return "";
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, pipe.get()) != nullptr) out += buf;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

TEST(Version, TheGitRevisionIsACommitOfThisCheckout) {
  // kGitSha: 12 hex digits (+dirty with local changes) or "unknown" outside git; in a checkout, a
  // commit that HEAD descends from (HEAD itself right after a build; a commit made since the build
  // is newer until the next build regenerates it).
  const std::string sha = touchdown::kGitSha;
  ASSERT_TRUE(std::regex_match(sha, std::regex("([0-9a-f]{12}(\\+dirty)?)|unknown"))) << sha;
  EXPECT_FALSE(std::string(touchdown::kSoftwareVersion).empty());
  const std::string git = std::string("git -C '") + TOUCHDOWN_SOURCE_DIR + "' ";
  if (run(git + "rev-parse --short=12 HEAD 2>/dev/null").empty()) {
    EXPECT_EQ(sha, "unknown");
    return;
  }
  EXPECT_EQ(run(git + "merge-base --is-ancestor " + sha.substr(0, 12) + " HEAD 2>/dev/null && echo yes"), "yes") << sha;
}

TEST(Version, TheBuildTimeScriptWritesTheCheckoutsRevision) {
  // cmake/git_sha.cmake, which every build runs (so that an incremental build never names the
  // commit it was configured at, as it did until session 21), writes HEAD's revision now, and
  // leaves an unchanged file untouched (nothing recompiles).
  const std::string git = std::string("git -C '") + TOUCHDOWN_SOURCE_DIR + "' ";
  const std::string head = run(git + "rev-parse --short=12 HEAD 2>/dev/null");
  if (head.empty()) GTEST_SKIP() << "not a git checkout";
  const std::string out = testing::TempDir() + "touchdown_git_sha_test.cpp";
  std::remove(out.c_str());
  const std::string script = std::string("cmake -DSRC='") + TOUCHDOWN_SOURCE_DIR + "' -DOUT='" + out + "' -P '" +
                             TOUCHDOWN_SOURCE_DIR + "/cmake/git_sha.cmake' && echo ok";
  ASSERT_EQ(run(script), "ok");
  const std::string text = run("cat '" + out + "'");
  EXPECT_NE(text.find("kGitSha = \"" + head), std::string::npos) << text;
  const std::string before = run("stat -c %Y.%y '" + out + "'");
  ASSERT_EQ(run(script), "ok");
  EXPECT_EQ(run("stat -c %Y.%y '" + out + "'"), before);  // not rewritten
  std::remove(out.c_str());
}

}  // namespace
