wetsep_layer(wetsep_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_definitions(wetsep_core PUBLIC WETSEP_VERSION="${PROJECT_VERSION}")
