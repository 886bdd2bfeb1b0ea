#!/usr/bin/env bash
# The command line under mpirun on 3 ranks: `validate` shows the split over the 3 ranks once
# (rank 0), every particle in one of them; a bad case file stops all ranks with the status of
# bad input (2) and its message, at once; `run` of the hindered settling case, whose spheres move
# as one rigid block, says that the ranks do not support rigid classes yet, and a command that
# runs on one rank says so; both stop all with 2.
# Usage: cli_check.sh MPIEXEC WETSEP SOURCE_DIR
set -u
mpiexec=$1 wetsep=$2 src=$3
fail() { echo "FAIL: $*"; exit 1; }
out=$(timeout 120 "$mpiexec" -np 3 --oversubscribe "$wetsep" validate "$src/cases/dry_drop.toml" 2>&1)
rc=$?
echo "$out" | tail -5
[ $rc -eq 0 ] || fail "validate returned $rc"
[ "$(echo "$out" | grep -c 'split over 3 ranks')" -eq 1 ] || fail "the split is not printed once"
solids=$(echo "$out" | sed -n 's/.*rank [0-9]*: .* \([0-9]*\) solids,.*/\1/p' | awk '{s += $1} END {print s}')
[ "$solids" = 1000 ] || fail "the ranks hold $solids solids, not the case's 1000"
start=$(date +%s)
out=$(timeout 60 "$mpiexec" -np 3 --oversubscribe "$wetsep" validate "$src/cases/missing.toml" 2>&1)
rc=$?
took=$(($(date +%s) - start))
echo "bad case: status $rc after $took s"
[ $rc -eq 2 ] || fail "a missing case file gave status $rc, not 2"
echo "$out" | grep -q "missing.toml: cannot open" || fail "no message naming the file"
out_dir=$(mktemp -d)
out=$(timeout 120 "$mpiexec" -np 3 --oversubscribe "$wetsep" run "$src/cases/validation/hindered_settling.toml" -o "$out_dir" 2>&1)
rc=$?
rm -rf "$out_dir"
echo "run of a rigid block of spheres: status $rc"
[ $rc -eq 2 ] || fail "run of a rigid class on 3 ranks gave status $rc, not 2"
echo "$out" | grep -q "does not support rigid classes" || fail "run of a rigid class on 3 ranks does not say why it stops"
out=$(timeout 60 "$mpiexec" -np 3 --oversubscribe "$wetsep" mesh-info "$src/geometry/tank.stl" 2>&1)
rc=$?
echo "mesh-info: status $rc"
[ $rc -eq 2 ] || fail "mesh-info on 3 ranks gave status $rc, not 2"
echo "$out" | grep -q "runs on one rank" || fail "mesh-info on 3 ranks does not say why it stops"
echo ok
