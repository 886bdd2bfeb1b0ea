#!/usr/bin/env bash
# Run a short dry drop and let ParaView (pvbatch, under a private X server) read the series;
# then tools/paraview/snapshots.py draws it, and `wetsep image-stats` checks the pictures.
# Usage: paraview_opens.sh WETSEP PVBATCH SOURCE_DIR   (the X server: SOURCE_DIR/scripts/with_xvfb)
set -euo pipefail
wetsep=$1 pvbatch=$2 src=$3
xvfb=$src/scripts/with_xvfb
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$wetsep" run "$src/cases/dry_drop.toml" --quiet --end-time 0.05 -o "$out"
"$xvfb" "$pvbatch" "$src/tests/regression/paraview_opens.py" "$out/dry_drop.pvd"
"$xvfb" "$pvbatch" "$src/tools/paraview/snapshots.py" "$out/dry_drop.pvd" "$out/pictures" 0 0.05
for t in 0 0.05; do
  "$wetsep" image-stats "$out/pictures/snapshot_front_t$t.png"
done
