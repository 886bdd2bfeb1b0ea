#!/usr/bin/env bash
# The drums with lifters, made by `wetsep make-drum` (OpenCASCADE: a cylinder about the y axis,
# centred at the origin, with the lifters cut out of it; the solid is the water's domain).
# Rerun from the repository root after building: geometry/make_drum.sh [path/to/wetsep]
set -euo pipefail
cd "$(dirname "$0")"
wetsep=${1:-../build/tools/wetsep}
# The wet separation drum (cases/drum_separation.toml): D 0.2 m, 0.05 m deep, 4 lifters of
# 12 x 6 mm (three particle diameters high). STEP in millimetres as CAD writes it, STL in metres.
"$wetsep" make-drum --diameter 0.2 --depth 0.05 --lifters 4 --lifter-height 0.012 \
  --lifter-width 0.006 --tolerance 1e-4 --step drum.step --stl drum.stl
# The dry drum of the DEM benchmark: the peer baseline's dimensions (../shared/peers/dem), 6 lifters.
"$wetsep" make-drum --diameter 0.2 --depth 0.05 --lifters 6 --lifter-height 0.012 \
  --lifter-width 0.006 --tolerance 1e-4 --stl drum6.stl
# The pilot drum (cases/drum_pilot.toml): D 0.6 m, 0.15 m deep, 8 lifters of 30 x 15 mm.
"$wetsep" make-drum --diameter 0.6 --depth 0.15 --lifters 8 --lifter-height 0.03 \
  --lifter-width 0.015 --tolerance 3e-4 --stl drum_pilot.stl
