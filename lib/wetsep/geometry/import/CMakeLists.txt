# Mesh files (assimp), STEP and IGES (OpenCASCADE, cad.cpp), mesh checks with CGAL's exact
# predicates (GMP).
wetsep_layer(wetsep_geometry_import PUBLIC wetsep_geometry PRIVATE assimp::assimp CGAL::CGAL
             TKSTEP TKIGES TKXSBase TKSTEPBase TKMesh TKBO TKPrim TKTopAlgo TKBRep TKG3d
             TKGeomBase TKMath TKernel)
target_include_directories(wetsep_geometry_import SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
