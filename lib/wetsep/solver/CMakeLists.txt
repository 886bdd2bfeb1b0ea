wetsep_layer(wetsep_solver PUBLIC wetsep_core wetsep_scene wetsep_dem wetsep_analysis
             PRIVATE wetsep_sph wetsep_coupling wetsep_decomposition wetsep_geometry_import wetsep_io)
