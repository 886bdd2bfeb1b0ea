wetsep_layer(wetsep_models PUBLIC wetsep_core)
