#!/usr/bin/env bash
# Configures and builds build/ (Release, ccache when present, 2 jobs).
# Extra arguments go to the configure step, e.g. -DEJECTID_BENCHMARKS=OFF.
# EJECTID_WERROR=ON in the environment makes warnings errors (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${EJECTID_JOBS:-2}"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DEJECTID_WERROR="${EJECTID_WERROR:-OFF}" "$@"
cmake --build build -j"$jobs"
