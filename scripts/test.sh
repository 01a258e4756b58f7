#!/usr/bin/env bash
# Sets up, builds and runs the tests; exits non-zero if any fails.
#   bash scripts/test.sh         the fast tests (every test not labelled `slow`)
#   bash scripts/test.sh --all   every test, the long end-to-end suites too (CI)
# Each step's time goes to stderr as it ends.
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
step_start=$SECONDS
step() {
  echo "test.sh: $1 in $((SECONDS - step_start)) s" >&2
  step_start=$SECONDS
}
bash scripts/setup-debian.sh
step "set-up"
bash scripts/build.sh
step "build"
ctest --test-dir build --output-on-failure -j"${EJECTID_JOBS:-2}" "${select[@]}"
step "tests"
