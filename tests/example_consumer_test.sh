#!/usr/bin/env bash
# Installs critter from the build into a prefix, builds examples/cpp against it with nothing but
# find_package(critter), and runs it on a simulated history: it must get the critter world's
# groups back from the model it saved and read again.
#   example_consumer_test.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$1 source=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$source/examples/cpp" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
"$work/prefix/bin/critter" simulate --steps 20000 --seed 3 -q -o "$work/h.csv" 2>/dev/null
out=$("$work/build/learn_and_reload" "$work/h.csv" "$work/model")
echo "$out"
grep -q "groups: (0) (1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16) (17) (18) (19) (20)" <<<"$out"
test -s "$work/model/report.html"
test -s "$work/model/formation_0.svg"
