#!/usr/bin/env bash
# The S1 pictures and the Fig. 2-like plot from the CI runs of S1 and S2 (ctest fixtures), made
# headless as `wetsep render` and `wetsep plot` make them for a user; each must not be blank
# (`wetsep image-stats` exits 1 for a blank picture).
# Usage: separation_pictures.sh WETSEP RUNS_DIR
set -euo pipefail
wetsep=$1 runs=$2
pics="$runs/pictures"
rm -rf "$pics"
env -u DISPLAY "$wetsep" render "$runs/s1" --time 0 0.3 1.0 -o "$pics"
env -u DISPLAY "$wetsep" plot heights "$runs/s1" "$runs/s2" --label S1 S2 -o "$pics/mean_height.png"
n=0
for png in "$pics"/*.png; do
  "$wetsep" image-stats "$png"
  n=$((n + 1))
done
((n == 4)) || { echo "expected 4 pictures in $pics, found $n" >&2; exit 1; }
