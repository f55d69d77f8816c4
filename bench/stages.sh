#!/usr/bin/env bash
# Prints the stage table of bench/RESULTS.md: every stage of the learner timed by critter_stages
# on the critter world at 10^6 steps and on the 32 x 32 eye at 10^5 steps, with the date, the
# machine and the command.
#   bench/stages.sh [BUILD_DIR]      (default: build)
set -euo pipefail
build="${1:-build}"
stages="$build/bench/critter_stages"
[[ -x "$stages" ]] || { echo "no $stages: build with ./run.sh build first" >&2; exit 2; }
echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')) by \`bench/stages.sh\`."
echo
"$stages" critter 1000000
echo
"$stages" eye 100000 32
