#!/usr/bin/env bash
# Faults of a run across ranks (the dry drop on 2 ranks):
# - SIGTERM to every rank (as a batch system sends it): all ranks stop at the same step and write
#   the checkpoint (a piece each, named by the checkpoint file written last); status 130; the
#   run continues from it on another number of ranks (1, without mpirun);
# - SIGKILL to one rank: the job ends, never hangs; the newest checkpoint file names complete
#   pieces, and the run continues from it on 3 ranks;
# - an error on the ranks (a mesh that cannot be read) stops all of them with the status of bad
#   input (2) and the message, at once;
# - the same for a fluid (the dam break on 2 ranks): SIGTERM writes every rank's piece and the run
#   continues on one rank; an unstable state (a fluid particle above run.max_speed) stops every
#   rank with the status the run as one process gives (3) and the stability monitor's message.
# Usage: runs_check.sh MPIEXEC WETSEP SOURCE_DIR
set -u
mpiexec=$1 wetsep=$2 src=$3
fail() { echo "FAIL: $*"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ranks_of() { pgrep -f -- "^$wetsep run .* -o $1\$" || true; }  # (not mpirun)

# SIGTERM
out="$work/term"
"$mpiexec" -np 2 --oversubscribe "$wetsep" run "$src/cases/dry_drop.toml" -t 1 -q --end-time 20 \
  -o "$out" > "$work/term.log" 2>&1 &
job=$!
for _ in $(seq 100); do [ -f "$out/stats.csv" ] && [ "$(wc -l < "$out/stats.csv")" -gt 20 ] && break; sleep 0.1; done
pids=$(ranks_of "$out")
[ "$(echo "$pids" | wc -w)" -eq 2 ] || fail "expected 2 ranks running, found: $pids"
kill -TERM $pids
timeout 60 tail --pid=$job -f /dev/null || fail "the ranks did not stop within 60 s of SIGTERM"
wait $job
rc=$?
echo "SIGTERM: status $rc"
[ $rc -eq 130 ] || { cat "$work/term.log"; fail "a run stopped by SIGTERM gave status $rc, not 130"; }
ckpt=$(ls "$out"/checkpoints/step_*.ckpt | tail -1)
[ -f "$ckpt.pieces/rank_0.bin" ] && [ -f "$ckpt.pieces/rank_1.bin" ] || fail "no piece of each rank beside $ckpt"
grep -q '"status": "interrupted"' "$out/run.json" || fail "run.json does not say interrupted"
timeout 120 "$wetsep" run "$src/cases/dry_drop.toml" -t 1 -q --end-time 0.4 -o "$out" --restart "$ckpt" \
  || fail "the run did not continue on one rank from $ckpt"
echo "continued on 1 rank from $(basename "$ckpt")"

# SIGKILL
out="$work/kill"
"$mpiexec" -np 2 --oversubscribe "$wetsep" run "$src/cases/dry_drop.toml" -t 1 -q --end-time 20 \
  -o "$out" > "$work/kill.log" 2>&1 &
job=$!
for _ in $(seq 600); do [ "$(ls "$out"/checkpoints/step_*.ckpt 2>/dev/null | wc -l)" -ge 1 ] && break; sleep 0.1; done
pids=$(ranks_of "$out")
kill -KILL $(echo "$pids" | head -1)
timeout 60 tail --pid=$job -f /dev/null || fail "the job did not end within 60 s of a rank's SIGKILL"
wait $job
rc=$?
echo "SIGKILL of one rank: status $rc"
[ $rc -ne 0 ] || fail "a job with a killed rank reported success"
ckpt=$(ls "$out"/checkpoints/step_*.ckpt | tail -1)
timeout 240 "$mpiexec" -np 3 --oversubscribe "$wetsep" run "$src/cases/dry_drop.toml" -t 1 -q \
  --end-time 0.3 -o "$out" --restart "$ckpt" || fail "the run did not continue on 3 ranks from $ckpt"
grep -q '"status": "finished"' "$out/run.json" || fail "the continued run did not finish"
echo "continued on 3 ranks from $(basename "$ckpt")"

# An error at the start: a mesh that cannot be read
sed "s|../geometry/tank.stl|$work/missing.stl|" "$src/cases/dry_drop.toml" > "$work/bad.toml"
start=$(date +%s)
msg=$(timeout 60 "$mpiexec" -np 2 --oversubscribe "$wetsep" run "$work/bad.toml" -o "$work/bad" 2>&1)
rc=$?
echo "missing mesh: status $rc after $(($(date +%s) - start)) s"
[ $rc -eq 2 ] || fail "a missing mesh gave status $rc, not 2"
echo "$msg" | grep -q "missing.stl" || fail "the message does not name the mesh"

# The fluid: SIGTERM
dam="$src/cases/validation/dam_break.toml"
out="$work/fterm"
"$mpiexec" -np 2 --oversubscribe "$wetsep" run "$dam" -t 1 -q --end-time 20 -o "$out" \
  > "$work/fterm.log" 2>&1 &
job=$!
for _ in $(seq 1200); do [ -f "$out/fluid.csv" ] && [ "$(wc -l < "$out/fluid.csv")" -gt 3 ] && break; sleep 0.1; done
pids=$(ranks_of "$out")
[ "$(echo "$pids" | wc -w)" -eq 2 ] || fail "expected 2 ranks of the dam break running, found: $pids"
kill -TERM $pids
timeout 60 tail --pid=$job -f /dev/null || fail "the fluid's ranks did not stop within 60 s of SIGTERM"
wait $job
rc=$?
echo "fluid, SIGTERM: status $rc"
[ $rc -eq 130 ] || { cat "$work/fterm.log"; fail "a fluid run stopped by SIGTERM gave status $rc, not 130"; }
ckpt=$(ls "$out"/checkpoints/step_*.ckpt | tail -1)
[ -f "$ckpt.pieces/rank_0.bin" ] && [ -f "$ckpt.pieces/rank_1.bin" ] || fail "no fluid piece of each rank beside $ckpt"
t=$(tail -1 "$out/fluid.csv" | cut -d, -f1)
end=$(awk -v t="$t" 'BEGIN { print t + 0.01 }')
timeout 120 "$wetsep" run "$dam" -t 1 -q --end-time "$end" -o "$out" --restart "$ckpt" \
  || fail "the fluid run did not continue on one rank from $ckpt"
grep -q '"status": "finished"' "$out/run.json" || fail "the continued fluid run did not finish"
echo "fluid continued on 1 rank from $(basename "$ckpt") to $end s"

# The fluid: an unstable state
sed -e "s|../../geometry/|$src/geometry/|" -e 's|^end_time = .*|end_time = 0.2\nmax_speed = 0.3|' \
  "$dam" > "$work/fast.toml"
grep -q "max_speed = 0.3" "$work/fast.toml" || fail "could not make the unstable case"
one=$(timeout 120 "$wetsep" run "$work/fast.toml" -t 1 -q -o "$work/fast1" 2>&1)
rc1=$?
start=$(date +%s)
two=$(timeout 120 "$mpiexec" -np 2 --oversubscribe "$wetsep" run "$work/fast.toml" -t 1 -q -o "$work/fast2" 2>&1)
rc2=$?
echo "fluid above max_speed: status $rc1 as one process, $rc2 on 2 ranks after $(($(date +%s) - start)) s"
[ $rc1 -eq 3 ] || fail "one process gave status $rc1, not 3"
[ $rc2 -eq $rc1 ] || fail "2 ranks gave status $rc2, not the one process's $rc1"
echo "$two" | grep -q "above the limit 0.3 m/s" || fail "2 ranks do not give the stability monitor's message: $two"
echo ok
