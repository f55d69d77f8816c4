#!/usr/bin/env bash
# Runs every fuzz target for as long as asked, in parallel, from the seed corpus, keeping what
# they find in build-fuzz/corpus/ (not in the sources):
#   scripts/fuzz.sh [SECONDS_EACH] [JOBS]     (defaults: 600 s, 2 at a time)
# Builds build-fuzz with clang, ASan, UBSan and libFuzzer first. A crash leaves its input as
# build-fuzz/crash-* and the run's log as build-fuzz/<target>.log; the summary line of each
# target gives its executions.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds=${1:-600}
jobs=${2:-2}
cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCRITTER_SANITIZE=ON -DCRITTER_FUZZ=ON -DCRITTER_BUILD_TESTS=OFF -DCRITTER_BUILD_BENCHMARKS=OFF \
  -DCRITTER_BUILD_PYTHON=OFF -DCRITTER_BUILD_CLI=OFF >/dev/null
cmake --build build-fuzz -j "$jobs" --target fuzz_history_csv fuzz_history_npy fuzz_import \
  fuzz_model_json
targets=(fuzz_history_csv fuzz_history_npy fuzz_import fuzz_model_json)
run() {
  local t=$1
  mkdir -p "build-fuzz/corpus/$t"
  (cd build-fuzz && "./fuzz/$t" -max_total_time="$seconds" -max_len=8192 -rss_limit_mb=1024 \
    -timeout=10 -print_final_stats=1 "corpus/$t" "../fuzz/corpus/$t" >"$t.log" 2>&1) || true
  printf '%-18s %s executions, %s\n' "$t" \
    "$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')" \
    "$(grep -q 'ERROR\|crash-' "build-fuzz/$t.log" && echo 'FINDINGS: see the log' || echo 'no findings')"
}
export -f run
export seconds
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run {}'
