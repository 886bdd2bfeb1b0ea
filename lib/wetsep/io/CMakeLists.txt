wetsep_layer(wetsep_io PUBLIC wetsep_core PRIVATE ${VTK_LIBRARIES})
