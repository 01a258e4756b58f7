#!/usr/bin/env bash
# Sets up, builds and runs every test; exits non-zero if any fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j"${EJECTID_JOBS:-2}"
