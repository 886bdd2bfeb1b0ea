#!/usr/bin/env bash
# The rotating drum with lifters at the CI resolution into a fresh directory (a ctest fixture),
# and the products' charts.
# Usage: drum_run.sh WETSEP CASE OUTDIR [plots|no-plots]  (pictures need Xvfb)
set -euo pipefail
wetsep=$1 case=$2 out=$3 plots=${4:-plots}
rm -rf "$out"
"$wetsep" run "$case" --profile coarse -t 1 --quiet -o "$out"
[ "$plots" = plots ] || exit 0
"$wetsep" plot products "$out" -o "$out/products_mass.png" --quality "$out/products_quality.png" -q
"$wetsep" image-stats "$out/products_mass.png"
"$wetsep" image-stats "$out/products_quality.png"
