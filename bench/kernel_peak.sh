#!/usr/bin/env bash
# The pass 1 kernel against the machine's peak for a vectorized |a - b| accumulate, measured back
# to back (this VM's speed drifts, so only figures of the same minute compare): the medians of 5
# repetitions of BM_AbsDifferencePeak (two arrays in L1, latency hidden, one core) and of
# BM_PairKernel (one block of 1 024 senses x 512 steps, as pass 1 sums it, and of 2 304 senses)
# on 1 and 2 threads.
#   bench/kernel_peak.sh [BUILD_DIR]      (default: build)
set -euo pipefail
build="${1:-build}"
bench="$build/bench/sense_statistics_bench"
[[ -x "$bench" ]] || { echo "no $bench: build with ./run.sh build first" >&2; exit 2; }
runs=$(mktemp)
trap 'rm -f "$runs"' EXIT
"$bench" --benchmark_filter='AbsDifference|PairKernel' --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$runs" 2>/dev/null
/usr/bin/python3 - "$runs" <<'PY'
import json, sys
runs = json.load(open(sys.argv[1]))["benchmarks"]
median = {r["run_name"]: r["items_per_second"] / 1e9 for r in runs if r["aggregate_name"] == "median"}
peak = median["BM_AbsDifferencePeak"]
print(f"{'peak: sum |a - b| in L1, 1 core':44s} {peak:6.2f} G/s")
print(f"{'the same in one 8-lane chain':44s} {median['BM_AbsDifferenceOneChain']:6.2f} G/s")
for senses in (1024, 2304):
    for threads in (1, 2):
        kernel = median[f"BM_PairKernel/{threads}/{senses}/real_time"]
        label = f"pair-sum kernel, {senses} senses, {threads} thread" + ("s" if threads > 1 else "")
        print(f"{label:44s} {kernel:6.2f} G pair-steps/s = {kernel / peak:.2f} x the 1-core peak")
PY
