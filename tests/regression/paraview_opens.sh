#!/usr/bin/env bash
# Run a short dry drop and let ParaView (pvbatch, under a private X server) read the series;
# then tools/paraview/snapshots.py draws it, and `wetsep image-stats` checks the pictures.
# Usage: paraview_opens.sh WETSEP PVBATCH XVFB_RUN SOURCE_DIR
set -euo pipefail
wetsep=$1 pvbatch=$2 xvfb=$3 src=$4
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$wetsep" run "$src/cases/dry_drop.toml" --quiet --end-time 0.05 -o "$out"
"$xvfb" -a "$pvbatch" "$src/tests/regression/paraview_opens.py" "$out/dry_drop.pvd"
"$xvfb" -a "$pvbatch" "$src/tools/paraview/snapshots.py" "$out/dry_drop.pvd" "$out/pictures" 0 0.05
for t in 0 0.05; do
  "$wetsep" image-stats "$out/pictures/snapshot_front_t$t.png"
done
