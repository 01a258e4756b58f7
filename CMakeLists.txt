cmake_minimum_required(VERSION 3.22)
project(ejectid LANGUAGES CXX)

# Data flows footage/ -> digitised/ -> identify/ (uses model/) -> reports/;
# run_folder/ owns the formats identify writes and reports reads.
# model/ knows nothing of film or Ceres; footage/ alone links OpenCV's video
# and image code; identify/ alone links Ceres.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Every warning of GCC's -Wall -Wextra is cleared in the project's own
# code (a self-initialisation such as `const double fps = fps;` compiles
# silently without them), and CI's Release build makes them errors (EJECTID_WERROR).
option(EJECTID_WERROR "Treat compiler warnings as errors" OFF)
add_compile_options(-Wall -Wextra)
if(EJECTID_WERROR)
  add_compile_options(-Werror)
endif()

option(EJECTID_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(EJECTID_FUZZ "Build libFuzzer targets (clang only)" OFF)
option(EJECTID_BENCHMARKS "Build Google Benchmark targets" ON)
# OFF: leave out the test binaries labelled `slow` and the study tools
# (suites, probes) built on them; the sanitizer build, which runs only the
# other tests, compiles 61 of the 82 translation units (scripts/sanitize.sh).
option(EJECTID_SLOW_TESTS "Build the slow end-to-end tests and the study tools" ON)
if(EJECTID_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(glog REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
if(EJECTID_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include_directories(${CMAKE_CURRENT_SOURCE_DIR})
enable_testing()

# For the translation units that instantiate the simulator (model/simulator.cc
# for double, identify/simulator_jet.cc for the fit's Jet): GCC leaves Eigen's
# small fixed-size loops out of line in functions that large, a call for
# every Jet add. Forced inline, a Jacobian pass costs 2.6x less
# (docs/accuracy/identify.md, "Speed").
set(EJECTID_HOT_EIGEN "EIGEN_STRONG_INLINE=inline __attribute__((always_inline))")
# The same files are compiled for AVX2 when the machine that builds them has
# it: a Jet's derivatives then take half the vector operations, and a
# Jacobian pass costs half (docs/accuracy/identify.md, "Speed"). The rest of
# the build stays plain x86-64; `ejectid` refuses to start, with a message,
# on a machine without AVX2. -DEJECTID_AVX2=OFF builds for any x86-64.
option(EJECTID_AVX2 "Compile the simulator for AVX2 when the build machine has it" ON)
set(EJECTID_HOT_FLAGS "")
if(EJECTID_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS -mavx2)
  check_cxx_source_runs("int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"avx2\") ? 0 : 1; }"
                        EJECTID_BUILD_HOST_HAS_AVX2)
  unset(CMAKE_REQUIRED_FLAGS)
  if(EJECTID_BUILD_HOST_HAS_AVX2)
    # Eigen's fixed-size types keep the 16-byte alignment of the rest of the
    # build (and of Ceres): with AVX's own 32 their layout would differ
    # between these files and the others that share them.
    set(EJECTID_HOT_FLAGS -mavx2 -DEIGEN_MAX_ALIGN_BYTES=16)
  endif()
endif()
message(STATUS "ejectid: simulator compiled with '${EJECTID_HOT_FLAGS}' beside the default flags")
include(GoogleTest)

# ejectid_test(name src... LIBS lib...): one GoogleTest binary registered with ctest.
# LABELS slow keeps a long test out of the sanitizer run (scripts/sanitize.sh),
# of the fast suite (scripts/test.sh without --all), and out
# of the build when EJECTID_SLOW_TESTS is OFF.
function(ejectid_test name)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  if("slow" IN_LIST ARG_LABELS AND NOT EJECTID_SLOW_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    EJECTID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "EJECTID_BIN=${CMAKE_BINARY_DIR}/ejectid" LABELS "${ARG_LABELS}")
endfunction()

add_subdirectory(common)
add_subdirectory(case)
add_subdirectory(model)
add_subdirectory(digitised)
add_subdirectory(run_folder)
add_subdirectory(footage)
add_subdirectory(identify)
add_subdirectory(reports)
add_subdirectory(synthetic)
add_subdirectory(cli)
add_subdirectory(tests)
if(EJECTID_SLOW_TESTS)
  add_subdirectory(tools)
endif()
