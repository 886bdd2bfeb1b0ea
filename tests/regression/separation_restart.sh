#!/usr/bin/env bash
# Continue a copy of a finished separation run from its midway checkpoint (a ctest fixture): the
# copy's stats.csv must then equal the original's (tests/regression/separation_checks.cpp).
# Usage: separation_restart.sh WETSEP CASE RUNDIR COPYDIR
set -euo pipefail
wetsep=$1 case=$2 run=$3 copy=$4
rm -rf "$copy"
cp -r "$run" "$copy"
mapfile -t ckpts < <(ls "$copy"/checkpoints/*.ckpt | sort)
((${#ckpts[@]} >= 2)) || { echo "fewer than two checkpoints in $run" >&2; exit 1; }
mid=${ckpts[$(((${#ckpts[@]} - 1) / 2))]}
# Spoil the copy's last row (after any midway checkpoint): only a restart that drops the rows
# after its time and writes them again gives back the original table.
sed -i '$ s/.*/1e9,spoiled/' "$copy/stats.csv"
log=$("$wetsep" run "$case" --profile coarse -t 1 --restart "$mid" -o "$copy")
t=$(sed -n 's/.*restarted from .* at t = \([0-9.e+-]*\) s.*/\1/p' <<<"$log")
[ -n "$t" ] || { echo "no restart line in the log:" >&2; echo "$log" >&2; exit 1; }
echo "$t" >"$copy/restarted_from"
echo "restarted $case from $mid at t = $t s"
