#!/usr/bin/env bash
# Builds the libFuzzer targets in build-fuzz/ (clang++), replays the seed
# corpora, then runs each target for SECONDS (default 25), one process on
# one core, starting from tests/fuzz/corpus/<target>/.
# New inputs go to build-fuzz/corpus/<target>/ (the seed corpus is never
# written to); a crash leaves build-fuzz/crash-* and makes this exit non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-25}"
targets=(digitised case timestamps fitted seat)

cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DEJECTID_FUZZ=ON -DEJECTID_BENCHMARKS=OFF >/dev/null
cmake --build build-fuzz -j"${EJECTID_JOBS:-2}" --target "${targets[@]/%/_fuzz}"

# Replay the seed corpora first: every past finding kept there must pass.
ctest --test-dir build-fuzz -R '_fuzz_corpus$' --output-on-failure

status=0
# Under CI the mutation sequence starts from a fixed seed, so a run that
# passed here replays the same first inputs there; locally it is random.
for t in "${targets[@]}"; do
  work="build-fuzz/corpus/$t"
  mkdir -p "$work"
  echo "fuzz: $t for ${seconds}s"
  if ! build-fuzz/tests/fuzz/${t}_fuzz "$work" "tests/fuzz/corpus/$t" \
      -dict="tests/fuzz/$t.dict" -max_total_time="$seconds" ${CI:+-seed=1} \
      -max_len=4096 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/" 2>"build-fuzz/$t.log"; then
    echo "fuzz: $t FAILED; see build-fuzz/$t.log and build-fuzz/crash-*" >&2
    tail -40 "build-fuzz/$t.log" >&2
    status=1
  fi
  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "build-fuzz/$t.log" || true
done
exit $status
