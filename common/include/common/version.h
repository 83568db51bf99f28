#pragma once
/// Software version and git revision, written into every output file (results, trajectories,
/// aero databases, reports, replays) and printed by `touchdown --version`.
#include "common/project_version.h"  // generated at configure time: kSoftwareVersion

namespace touchdown {
/// The source tree's git revision when the binary was built: 12 hex digits, "+dirty" when tracked
/// files differed from that commit, "unknown" outside a git checkout. Taken at every build
/// (cmake/git_sha.cmake), not when the build was configured: until session 21 an incremental
/// build kept the revision of its configure run, and results files named an older commit.
extern const char* const kGitSha;
}  // namespace touchdown
