# Writes OUT (a C++ source defining touchdown::kGitSha) from the source tree's git revision, at
# build time (CMakeLists.txt runs this script on every build): "<12-digit sha>", with "+dirty"
# when tracked files differ from that commit, or "unknown" outside a git checkout. The file is
# rewritten only when its content changes, so an unchanged revision recompiles nothing.
# Usage: cmake -DSRC=<source dir> -DOUT=<file> -P git_sha.cmake
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE sha OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT sha)
  set(sha "unknown")
else()
  execute_process(COMMAND git diff --quiet HEAD -- WORKING_DIRECTORY ${SRC} RESULT_VARIABLE dirty ERROR_QUIET)
  if(NOT dirty EQUAL 0)
    set(sha "${sha}+dirty")
  endif()
endif()
set(text "// Generated at build time by cmake/git_sha.cmake: do not edit.\n#include \"common/version.h\"\n\nnamespace touchdown {\nconst char* const kGitSha = \"${sha}\";\n}  // namespace touchdown\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE ${OUT} "${text}")
endif()
