wetsep_layer(wetsep_scene PUBLIC wetsep_core PRIVATE tomlplusplus::tomlplusplus)
