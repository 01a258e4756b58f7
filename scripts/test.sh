#!/usr/bin/env bash
# Sets up, builds and runs the tests; exits non-zero if any fails.
#   bash scripts/test.sh         the fast tests (every test not labelled `slow`)
#   bash scripts/test.sh --all   every test, the long end-to-end suites too (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
select=(-LE slow)
if [ "${1:-}" = "--all" ]; then
  select=()
  shift
fi
if [ $# -gt 0 ]; then
  echo "usage: bash scripts/test.sh [--all]" >&2
  exit 2
fi
bash scripts/setup-debian.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j"${EJECTID_JOBS:-2}" "${select[@]}"
