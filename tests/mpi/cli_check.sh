#!/usr/bin/env bash
# The command line under mpirun on 3 ranks: `validate` shows the split over the 3 ranks once
# (rank 0), every particle in one of them; a bad case file stops all ranks with the status of
# bad input (2) and its message, at once; `validate` of S1 (water and spheres) shows the one
# split of both phases, every fluid particle and every sphere in one rank; `bench` of S1 gives
# each rank's owned particles and traffic per phase and counts the whole's particles; a command
# that runs on one rank says so and stops all with 2.
# Usage: cli_check.sh MPIEXEC WETSEP SOURCE_DIR
set -u
mpiexec=$1 wetsep=$2 src=$3
fail() { echo "FAIL: $*"; exit 1; }
out=$(timeout 120 "$mpiexec" -np 3 --oversubscribe "$wetsep" validate "$src/cases/dry_drop.toml" 2>&1)
rc=$?
echo "$out" | tail -5
[ $rc -eq 0 ] || fail "validate returned $rc"
[ "$(echo "$out" | grep -c 'split over 3 ranks')" -eq 1 ] || fail "the split is not printed once"
# The rank lines of the split at the start (the first of the two splits printed): a column summed.
first_split() { echo "$out" | sed '/split weighted/q' | sed -n "s/.*rank [0-9]*: .* \([0-9]*\) $1,.*/\1/p" | awk '{s += $1} END {print s}'; }
solids=$(first_split solids)
[ "$solids" = 1000 ] || fail "the ranks hold $solids solids, not the case's 1000"
start=$(date +%s)
out=$(timeout 60 "$mpiexec" -np 3 --oversubscribe "$wetsep" validate "$src/cases/missing.toml" 2>&1)
rc=$?
took=$(($(date +%s) - start))
echo "bad case: status $rc after $took s"
[ $rc -eq 2 ] || fail "a missing case file gave status $rc, not 2"
echo "$out" | grep -q "missing.toml: cannot open" || fail "no message naming the file"
out=$(timeout 120 "$mpiexec" -np 3 --oversubscribe "$wetsep" validate "$src/cases/s1_separation.toml" 2>&1)
rc=$?
echo "$out" | tail -5
[ $rc -eq 0 ] || fail "validate of S1 returned $rc"
[ "$(echo "$out" | grep -c 'split over 3 ranks at the start')" -eq 1 ] || fail "the split of S1 is not printed once"
fluid=$(first_split fluid) solids=$(first_split solids)
echo "S1 at the start on 3 ranks: $fluid fluid particles, $solids spheres"
[ "$fluid" = 6250 ] || fail "the ranks hold $fluid fluid particles, not S1's 6250"
[ "$solids" = 1000 ] || fail "the ranks hold $solids spheres, not S1's 1000"
# bench of a coupled case on 3 ranks: per rank and phase its owned particles and traffic, and the
# particles counted are those of the whole (every owned sphere and fluid particle once).
out=$(timeout 120 "$mpiexec" -np 3 --oversubscribe "$wetsep" bench "$src/cases/s1_separation.toml" --profile coarse -t 1 --end-time 0.005 2>&1)
rc=$?
echo "$out" | grep "^# rank"
[ $rc -eq 0 ] || fail "bench of S1 on 3 ranks returned $rc"
[ "$(echo "$out" | grep -c '^# rank, solids: ')" -eq 3 ] || fail "bench does not give the solids of each of the 3 ranks"
[ "$(echo "$out" | grep -c '^# rank, fluid: ')" -eq 3 ] || fail "bench does not give the fluid of each of the 3 ranks"
owned=$(echo "$out" | sed -n 's/^# rank, [a-z]*: \([0-9]*\) owned.*/\1/p' | awk '{s += $1} END {print s}')
counted=$(echo "$out" | awk '$1 == 1 && NF >= 7 {print $2}')
one=$(timeout 120 "$wetsep" bench "$src/cases/s1_separation.toml" --profile coarse -t 1 --end-time 0.005 2>&1 | awk '$1 == 1 && NF >= 7 {print $2}')
echo "bench of S1: $owned owned over the ranks, $counted counted, $one in one process"
[ -n "$one" ] && [ "$owned" = "$one" ] && [ "$counted" = "$one" ] || fail "bench on 3 ranks counts $counted particles ($owned owned), one process $one"
out=$(timeout 60 "$mpiexec" -np 3 --oversubscribe "$wetsep" mesh-info "$src/geometry/tank.stl" 2>&1)
rc=$?
echo "mesh-info: status $rc"
[ $rc -eq 2 ] || fail "mesh-info on 3 ranks gave status $rc, not 2"
echo "$out" | grep -q "runs on one rank" || fail "mesh-info on 3 ranks does not say why it stops"
echo ok
