#!/usr/bin/env bash
# Builds build-asan/ with AddressSanitizer + UBSan (-O1 -g1, so stack traces
# keep file and line) and runs every test not labelled `slow` under them.
# Not part of CI (see .ci/run): the autodiff code compiles slowly under the
# sanitizers. Run it before merging a change to the digitiser, the parsers or
# the model.
# Leaks in third-party libraries we cannot fix go in .ci/lsan.supp, each
# with the reason; UBSan stops at the first report, failing the test.
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$PWD/.ci/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# -O1 -g1 compiles the autodiff code 2.3x faster than RelWithDebInfo's
# -O2 -g; the slow tests (and the tools built on them) are not built.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DEJECTID_SANITIZE=ON \
  -DEJECTID_BENCHMARKS=OFF -DEJECTID_SLOW_TESTS=OFF
cmake --build build-asan -j"${EJECTID_JOBS:-2}"
ctest --test-dir build-asan --output-on-failure -j"${EJECTID_JOBS:-2}" -LE slow "$@"
