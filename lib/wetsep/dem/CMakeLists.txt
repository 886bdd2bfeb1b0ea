wetsep_layer(wetsep_dem PUBLIC wetsep_core wetsep_models wetsep_neighbors wetsep_decomposition
             wetsep_geometry wetsep_scene)
# The force pass compiles 24 variants of forces_impl in one file; gcc limits how much inlining
# may grow a file by a share of its size (inline-unit-growth, 40 %), and this file alone (without
# the rest of the DEM around it) would stay below what the pass needs inlined: box bench one
# thread 2.79 s with the default, 2.74 s with this, as when the pass shared one file with all of
# the DEM. Results bit-identical either way.
set_source_files_properties(forces.cpp PROPERTIES COMPILE_OPTIONS "--param=inline-unit-growth=200")
