#!/usr/bin/env bash
# Times `critter learn` against the numpy/scipy/scikit-learn baseline on the same history and
# checks that both found the same groups.
#   bench/baseline/compare.sh [STEPS]   (default 1000000; needs build/critter and
#                                        python3-numpy python3-scipy python3-sklearn)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
steps=${1:-1000000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build/critter simulate --steps "$steps" --seed 1 -o "$work/h.csv" -q 2>/dev/null
mv "$work/h.truth.json" "$work/truth.json"  # the learner's report needs no truth here
echo "history: $steps critter steps, $(du -h "$work/h.csv" | cut -f1)"
# The whole run without --timings, whose ceilings take some tenths of a second of their own;
# then the stages from a second run with it.
start=$(date +%s.%N)
build/critter learn "$work/h.csv" -o "$work/model" -q >/dev/null
critter_seconds=$(echo "$(date +%s.%N) - $start" | bc)
build/critter learn "$work/h.csv" -o "$work/model" -q --timings >"$work/critter.txt"
echo "--- baseline (numpy $(/usr/bin/python3 -c 'import numpy; print(numpy.__version__)'))"
/usr/bin/python3 bench/baseline/baseline.py "$work/h.csv" --json "$work/baseline.json" 2>/dev/null
/usr/bin/python3 - "$work" "$critter_seconds" <<'PY'
import json, re, sys
work, critter = sys.argv[1], float(sys.argv[2])
# Per stage: critter's pass 1 includes reading the CSV, so it stands against load + pass 1.
mine = {m[1]: float(m[2]) for m in re.finditer(r"time (.+): ([0-9.]+) s", open(f"{work}/critter.txt").read())}
model = json.load(open(f"{work}/model/model.json"))
base = json.load(open(f"{work}/baseline.json"))
same = sorted(map(sorted, model["groups"])) == sorted(map(sorted, base["groups"]))
total = base["times"]["total"]
t = base["times"]
pairs = [("load + pass 1", t["load"] + t["pass 1"], mine["pass 1"]),
         ("metrics + groups", t["metrics"] + t["groups"], mine["metrics and groups"]),
         ("formation", t["formation"], mine["formation"]),
         ("pass 2", t["pass 2"], mine["pass 2"]),
         ("svd + primitives", t["svd"], mine["action space"])]
print(f"--- {'stage':18s} {'baseline':>10s} {'critter':>10s} {'ratio':>8s}")
for name, b, c in pairs:
    ratio = f"{b / c:7.1f}x" if c > 0.0005 else "      -"
    print(f"    {name:18s} {b:9.3f}s {c:9.3f}s {ratio}")
print(f"--- critter learn {critter:.3f} s, baseline {total:.3f} s: critter {total / critter:.1f}x faster")
print(f"same groups: {'yes' if same else 'NO'}")
sys.exit(0 if same else 1)
PY
