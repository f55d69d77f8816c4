#!/usr/bin/env bash
# critter learn on 1 and 2 MPI ranks (one thread each) over a 32 x 32 eye history (NPY): the
# median wall time of RUNS runs, the speed-up, the median of pass 1 and pass 2 as rank 0 times
# them, and the peak RSS of every rank. Also checks that the models are byte-identical.
#   bench/mpi_scaling.sh [BUILD_DIR] [STEPS] [RUNS]      (defaults: build 8000 5)
set -euo pipefail
build="${1:-build}"
steps="${2:-8000}"
runs="${3:-5}"
critter="$build/critter"
[[ -x "$critter" ]] || { echo "no $critter: build with ./run.sh build first" >&2; exit 2; }
command -v mpirun >/dev/null || { echo "no mpirun: apt-get install openmpi-bin" >&2; exit 2; }
flags=(--oversubscribe --bind-to none)
[ "$(id -u)" -eq 0 ] && flags+=(--allow-run-as-root)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$critter" simulate --world eye --retina 32 --steps "$steps" --seed 1 -o "$work/eye" -q >/dev/null

median() { sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }

echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo |
  cut -d: -f2 | sed 's/^ //')) by \`bench/mpi_scaling.sh $build $steps $runs\`:" \
  "a 32 x 32 eye, $steps steps, --threads 1 per rank, median of $runs runs."
echo
echo "| ranks | wall s | speed-up | pass 1 s | pass 2 s | formation s | peak RSS per rank MB |"
echo "|---|---|---|---|---|---|---|"
base=""
for k in 1 2; do
  : >"$work/wall" && : >"$work/p1" && : >"$work/p2" && : >"$work/form"
  for ((r = 0; r < runs; ++r)); do
    start=$(date +%s.%N)
    # Each rank's peak RSS into rss.RANK.
    mpirun "${flags[@]}" -n "$k" sh -c \
      '/usr/bin/time -f "rss %M" -o "$0.$OMPI_COMM_WORLD_RANK" "$@"' "$work/rss" \
      "$critter" learn "$work/eye" -o "$work/model.$k" --threads 1 --timings -q >"$work/out" 2>/dev/null ||
      true
    end=$(date +%s.%N)
    echo "$end - $start" | bc >>"$work/wall"
    awk '/time pass 1:/ { print $4 }' "$work/out" >>"$work/p1"
    awk '/time pass 2:/ { print $4 }' "$work/out" >>"$work/p2"
    awk '/time formation:/ { print $3 }' "$work/out" >>"$work/form"
  done
  wall=$(median <"$work/wall")
  [ -z "$base" ] && base=$wall
  rss=$(for f in "$work"/rss.*; do awk '/rss/ { printf "%.0f ", $2 / 1024 }' "$f"; done)
  printf "| %d | %.2f | %.2f | %.2f | %.2f | %.2f | %s|\n" "$k" "$wall" "$(echo "$base / $wall" | bc -l)" \
    "$(median <"$work/p1")" "$(median <"$work/p2")" "$(median <"$work/form")" "$rss"
  rm -f "$work"/rss.*
done
cmp -s "$work/model.1/model.json" "$work/model.2/model.json" &&
  echo && echo "The models of 1 and 2 ranks are byte-identical."
