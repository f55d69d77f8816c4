#!/usr/bin/env bash
# Pass 1 on the 32 x 32 eye (1024 receptors): critter's pair sums and histograms against
# scipy.spatial.distance.cdist(S.T, S.T, 'cityblock') on the same history, and their ratio.
#   bench/baseline/pass1_eye.sh [STEPS]   (default 20000: cdist takes minutes; needs
#                                          build/bench/critter_stages and python3-scipy)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
steps=${1:-20000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# critter_stages simulates the same history (world seed 1, action stream 2) as simulate --seed 1.
build/critter simulate --world eye --retina 32 --steps "$steps" --seed 1 -o "$work/eye" \
  --format npy -q 2>/dev/null
one=$(build/bench/critter_stages eye "$steps" 32 1 | awk -F'|' '/pass 1/ {print $3}')
all=$(build/bench/critter_stages eye "$steps" 32 0 | awk -F'|' '/pass 1/ {print $3}')
/usr/bin/python3 - "$work/eye" "$one" "$all" <<'PY'
import sys, time
import numpy as np
from scipy.spatial.distance import cdist
senses = np.load(sys.argv[1] + "/senses.npy")
start = time.perf_counter()
cdist(senses.T, senses.T, "cityblock")
seconds = time.perf_counter() - start
one, every = float(sys.argv[2]), float(sys.argv[3])
print(f"{senses.shape[0]} steps x {senses.shape[1]} receptors")
print(f"scipy cdist cityblock: {seconds:.2f} s")
print(f"critter pass 1 (pair sums and both histograms), 1 thread: {one:.2f} s: {seconds / one:.0f}x")
print(f"critter pass 1, all cores: {every:.2f} s: {seconds / every:.0f}x")
PY
