#!/usr/bin/env bash
# Prints, per world, the fewest steps (of a ladder) at which every seed meets every measure of
# its report (`critter demo`'s quality table, against the simulator's truth), with default flags.
#   bench/sample_efficiency.sh [BUILD_DIR] [WORLD...]    (default: build; critter tank laser eye)
# SEEDS (default "1 2 3 4 5") sets the seeds. Each world's ladder is tried from the bottom and
# stops at the first rung that every seed passes; a world that passes none says so. For every
# rung tried it prints how many seeds passed, so the table shows how the pass rate grows.
set -euo pipefail
build="${1:-build}"
shift || true
critter="$build/critter"
[[ -x "$critter" ]] || { echo "no $critter: build with ./run.sh build first" >&2; exit 2; }
worlds=("$@")
[[ ${#worlds[@]} -gt 0 ]] || worlds=(critter tank laser eye)
read -r -a seeds <<< "${SEEDS:-1 2 3 4 5}"
ladder() {
  case "$1" in
    critter) echo 1000 1500 2000 2500 3000 3500 5000 10000 20000 ;;
    tank) echo 5000 10000 15000 20000 40000 ;;
    laser) echo 5000 10000 20000 40000 80000 ;;
    eye) echo 20000 40000 60000 80000 120000 ;;
    *) echo "unknown world '$1'" >&2; exit 2 ;;
  esac
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores by \`bench/sample_efficiency.sh\`, seeds ${seeds[*]}."
echo
echo "| world | steps: seeds meeting every measure | fewest steps for all ${#seeds[@]} |"
echo "| --- | --- | --- |"
for world in "${worlds[@]}"; do
  tried=()
  fewest="more than the ladder"
  for steps in $(ladder "$world"); do
    passed=0
    for seed in "${seeds[@]}"; do
      out="$work/$world-$steps-$seed"
      if "$critter" demo --world "$world" --steps "$steps" --seed "$seed" -o "$out" > /dev/null 2>&1; then
        met=$(grep -o '[0-9]* of [0-9]* measures met' "$out/report.html" | head -1 || true)
        read -r got _ all _ <<< "$met"
        [[ -n "${got:-}" && "$got" == "$all" ]] && passed=$((passed + 1))
      fi
      rm -rf "$out"
    done
    tried+=("$steps: $passed")
    if [[ $passed -eq ${#seeds[@]} ]]; then
      fewest="$steps"
      break
    fi
  done
  (IFS=','; echo "| $world | ${tried[*]} | $fewest |" | sed 's/,/, /g')
done
