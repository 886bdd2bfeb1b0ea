wetsep_layer(wetsep_validation PUBLIC wetsep_core wetsep_scene wetsep_solver wetsep_analysis
             wetsep_dem wetsep_sph)
