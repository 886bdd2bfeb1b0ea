#!/usr/bin/env bash
# Run a separation case at the CI resolution into a fresh directory (a ctest fixture).
# Usage: separation_run.sh WETSEP CASE OUTDIR
set -euo pipefail
wetsep=$1 case=$2 out=$3
rm -rf "$out"
"$wetsep" run "$case" --profile coarse -t 1 --quiet -o "$out"
