#!/usr/bin/env bash
# Sets up, builds and runs the demo: a synthetic K-36DM case rendered to
# film, digitised, identified and reported in out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh
bash scripts/build.sh
build/ejectid demo --out out/demo --force
