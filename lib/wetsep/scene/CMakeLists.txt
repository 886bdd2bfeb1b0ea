wetsep_layer(wetsep_scene PUBLIC wetsep_core PRIVATE wetsep_models tomlplusplus::tomlplusplus)
