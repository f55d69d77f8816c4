#!/usr/bin/env bash
# critter learn under mpirun: 1, 2, 3 and 4 ranks write a model.json byte-identical to the one of
# a single process (with 4, rank 2 merges rank 3's nodes before it sends them on to rank 0), on the critter world (CSV) and the eye (NPY); many files with episode
# boundaries at the ranks' cuts equal one file with an episode column; a bad value in the file
# that rank 1 reads ends every rank with exit 2 and the single process's one-line message.
# usage: mpi_test.sh CRITTER MPIEXEC WORKDIR
set -euo pipefail
critter=$1
mpiexec=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work"
flags=(--oversubscribe)
[ "$(id -u)" -eq 0 ] && flags+=(--allow-run-as-root)
run() { "$mpiexec" "${flags[@]}" -n "$@"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# same HISTORY... : the model of a single process and of 1, 2, 3 and 4 ranks.
same() {
  local name=$1
  shift
  "$critter" learn "$@" -o "$name.solo" -q >/dev/null
  for k in 1 2 3 4; do
    run "$k" "$critter" learn "$@" -o "$name.$k" -q >/dev/null
    cmp -s "$name.solo/model.json" "$name.$k/model.json" ||
      fail "$name: the model of $k ranks differs from the single process's"
  done
  echo "ok: $name on 1, 2, 3 and 4 ranks"
}

"$critter" simulate --world critter --steps 20000 --seed 5 -o critter.csv -q >/dev/null
same critter critter.csv
"$critter" simulate --world eye --steps 12000 --seed 3 -o eye -q >/dev/null
same eye eye

# Four files, cut at steps 4096 and 8192 (where 3 and 2 ranks cut the history: 4096-step
# segments for this width) and at 15000, against one file labelled 0..3 at the same rows.
awk -F, 'NR == 1 { print $0 ",episode"; next }
         { n = NR - 1; print $0 "," (n > 15000 ? 3 : n > 8192 ? 2 : n > 4096 ? 1 : 0) }' \
  critter.csv >labelled.csv
awk 'NR == 1 { for (k = 0; k < 4; ++k) print > ("part" k ".csv"); next }
     { n = NR - 1; k = n > 15000 ? 3 : n > 8192 ? 2 : n > 4096 ? 1 : 0; print > ("part" k ".csv") }' \
  critter.csv
"$critter" learn labelled.csv -o labelled -q >/dev/null
cmp -s critter.solo/model.json labelled/model.json &&
  fail "the episode boundaries changed nothing: the test would not see them credited"
for k in 2 3; do
  run "$k" "$critter" learn part0.csv part1.csv part2.csv part3.csv -o "parts.$k" -q >/dev/null
  cmp -s labelled/model.json "parts.$k/model.json" ||
    fail "four files on $k ranks differ from one file with episode labels"
done
echo "ok: four files on 2 and 3 ranks equal one labelled file"

# A value that is not a number in part3.csv (step 15000 on: rank 1's of 2).
awk 'NR == 2000 { sub(/^[^,]*/, "oops") } { print }' part3.csv >bad.csv
set +e
"$critter" learn part0.csv part1.csv part2.csv bad.csv -o bad.solo -q 2>solo.err
solo=$?
run 2 "$critter" learn part0.csv part1.csv part2.csv bad.csv -o bad.2 -q 2>ranks.err
ranks=$?
set -e
[ "$solo" -eq 2 ] || fail "a single process exits $solo on the bad file, not 2"
[ "$ranks" -eq 2 ] || fail "mpirun -n 2 exits $ranks on the bad file, not 2"
message=$(head -1 solo.err)
case "$message" in *"bad.csv:2000:1:"*"'oops' is not a number"*) ;; *) fail "solo: $message" ;; esac
[ "$(grep -c '^critter: ' ranks.err)" -eq 1 ] || fail "the ranks printed not one error line"
grep -qxF "$message" ranks.err || fail "the ranks' message differs from '$message'"
[ ! -e bad.2 ] || fail "a failed run left its output folder"
echo "ok: a bad file on rank 1 ends both ranks with exit 2 and '$message'"

# Run alone, critter loads none of MPI's libraries (they are in its module); under mpirun with
# no module beside it or installed, it says so and exits 1.
ldd "$critter" | grep -q 'libmpi' && fail "critter itself links MPI's libraries"
mkdir -p alone
cp "$critter" alone/critter
set +e
run 1 alone/critter learn critter.csv -o alone/m -q 2>alone.err
alone=$?
set -e
[ "$alone" -eq 1 ] || fail "mpirun with no MPI module exits $alone, not 1"
grep -q "^critter: started by mpirun, but critter's MPI module (libcritter_mpi.so) could not be loaded" alone.err ||
  fail "no MPI module: $(head -1 alone.err)"
echo "ok: critter alone loads no MPI library; with no module, mpirun says so"
