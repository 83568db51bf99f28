# touchdown: 6-DOF booster simulation, dispersion campaigns and landing statistics.
cmake_minimum_required(VERSION 3.25)
project(touchdown VERSION 0.1.0 LANGUAGES C CXX)  # C is needed by CMake's FindHDF5

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TOUCHDOWN_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(TOUCHDOWN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TOUCHDOWN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TOUCHDOWN_BUILD_BENCH "Build the benchmarks" ON)
set(TOUCHDOWN_MARCH "native" CACHE STRING "Value for -march (e.g. native, x86-64-v3); empty to omit")

list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(OpenMP REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Compile options shared by every target of the project.
add_library(touchdown_options INTERFACE)
target_compile_options(touchdown_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough
  # sqrt etc. without errno side effects, so per-lane loops vectorise; unlike -ffast-math it keeps
  # IEEE results and NaN/Inf semantics (a diverging run is still detected).
  -fno-math-errno
  # GCC 12 at -O3 reports false -Wrestrict positives inside libstdc++'s std::string (GCC bug 105329)
  # and false -Wmaybe-uninitialized positives inside avx512fintrin.h when Eigen is built for
  # AVX-512 (GCC bug 105593); -Wuninitialized stays on.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict -Wno-maybe-uninitialized>)
if(TOUCHDOWN_WERROR)
  target_compile_options(touchdown_options INTERFACE -Werror)
endif()
if(TOUCHDOWN_MARCH)
  target_compile_options(touchdown_options INTERFACE -march=${TOUCHDOWN_MARCH})
endif()
if(TOUCHDOWN_SANITIZE)
  target_compile_options(touchdown_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(touchdown_options INTERFACE -fsanitize=address,undefined)
endif()

# Version (configure time) and git revision (every build: cmake/git_sha.cmake, so that an
# incremental build never names the commit it was configured at), written into every output file.
configure_file(common/include/common/project_version.h.in ${CMAKE_BINARY_DIR}/generated/common/project_version.h @ONLY)
# Build trees configured before session 21 have a generated common/version.h that would shadow
# the source tree's (and keep its objects "up to date" with the old revision): remove it.
file(REMOVE ${CMAKE_BINARY_DIR}/generated/common/version.h)
set(TOUCHDOWN_GIT_SHA_SOURCE ${CMAKE_BINARY_DIR}/generated/common/git_sha.cpp)
add_custom_target(touchdown_git_sha
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${TOUCHDOWN_GIT_SHA_SOURCE} -P ${CMAKE_SOURCE_DIR}/cmake/git_sha.cmake
  BYPRODUCTS ${TOUCHDOWN_GIT_SHA_SOURCE}
  COMMENT "git revision"
  VERBATIM)

# Each source folder is one library; sources are picked up by glob so that a new component is a
# header/source pair and a test, with no CMake edit.
add_subdirectory(common)
add_subdirectory(aerodb)
add_subdirectory(core)
add_subdirectory(campaigns)
add_subdirectory(post)
add_subdirectory(cli)

if(TOUCHDOWN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TOUCHDOWN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
