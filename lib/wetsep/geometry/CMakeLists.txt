# CGAL's AABB tree from its headers alone (mesh_tree.cpp): Simple_cartesian<double> needs no GMP,
# so the physics links no CGAL dependency. -frounding-math as CGAL's own target sets it.
wetsep_layer(wetsep_geometry PUBLIC wetsep_core wetsep_scene)
target_compile_definitions(wetsep_geometry PRIVATE CGAL_DISABLE_GMP=1)
target_compile_options(wetsep_geometry PRIVATE -frounding-math)
