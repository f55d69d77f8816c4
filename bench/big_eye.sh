#!/usr/bin/env bash
# A big roving eye learned end to end, against scipy's cdist on the same senses (issue 18, item 5).
#   bench/big_eye.sh [RETINA] [STEPS] [BUILD_DIR]   (default 48 20000 build; needs python3-scipy)
# Simulates a RETINA x RETINA eye (seed 1) into an NPY folder, then, back to back:
#   - `critter learn` on it (default flags), wall time and peak RSS; then again with --timings for
#     its stages (whose ceilings take some tenths of a second more at this width, so not timed);
#   - scipy.spatial.distance.cdist(X.T, X.T, "cityblock") over the same senses in chunks of 2 000
#     steps, summed (pass 1's d1 alone: one call over every step is far slower, its rows thrash
#     the cache);
# and prints their ratio and the model's sizes. RUNS (default 1) repeats both, alternating.
set -euo pipefail
retina="${1:-48}"
steps="${2:-20000}"
build="${3:-build}"
runs="${RUNS:-1}"
critter="$build/critter"
[[ -x "$critter" ]] || { echo "no $critter: build with ./run.sh build first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$critter" simulate --world eye --retina "$retina" --steps "$steps" --seed 1 -o "$work/eye" \
  --format npy -q
echo "eye ${retina} x ${retina} ($((retina * retina)) receptors), ${steps} steps, NPY;" \
  "$(nproc) cores, $(date -u +%Y-%m-%d)"
for run in $(seq "$runs"); do
  rm -rf "$work/m"
  /usr/bin/time -f '%e %M' -o "$work/time" "$critter" learn "$work/eye" -o "$work/m" --quiet \
    > /dev/null 2>&1
  read -r wall rss < "$work/time"
  "$critter" learn "$work/eye" -o "$work/m" --timings --quiet > "$work/timings" 2>&1
  cdist=$(/usr/bin/python3 - "$work/eye" <<'PY'
import sys, time
import numpy as np
from scipy.spatial.distance import cdist
senses = np.load(sys.argv[1] + "/senses.npy")
total = 0.0
for first in range(0, senses.shape[0], 2000):
    chunk = np.ascontiguousarray(senses[first:first + 2000].T)
    start = time.perf_counter()
    cdist(chunk, chunk, "cityblock")
    total += time.perf_counter() - start
print(f"{total:.2f}")
PY
)
  echo "run ${run}: critter learn ${wall} s (peak RSS $((rss / 1024)) MB); scipy cdist d1 alone" \
    "${cdist} s; ratio $(/usr/bin/python3 -c "print(f'{$cdist / $wall:.2f}')")"
done
echo "stages of the last run:"
grep -E "time |sensorium|action space|primitive" "$work/timings" | sed 's/^ */  /'
echo "model: model.json $(du -k "$work/m/model.json" | cut -f1) kB, folder $(du -sk "$work/m" | cut -f1) kB"
