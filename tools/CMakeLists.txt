file(GLOB WETSEP_TOOL_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(wetsep_cli ${WETSEP_TOOL_SOURCES})
set_target_properties(wetsep_cli PROPERTIES OUTPUT_NAME wetsep)
target_link_libraries(wetsep_cli PRIVATE wetsep wetsep_render CLI11::CLI11)
target_compile_definitions(wetsep_cli PRIVATE WETSEP_CASES_DIR="${CMAKE_SOURCE_DIR}/cases"
  # Reference data for `bench --dam-break`: the shared reference set, else the copies in tests/data.
  WETSEP_REFERENCE_DIRS="${WETSEP_SHARED_DIR}/reference|${CMAKE_SOURCE_DIR}/tests/data")

# What it costs two threads to work on the halves of shared arrays (docs/performance.md).
add_executable(wetsep_layout_bench layout_bench/layout_bench.cpp)
target_link_libraries(wetsep_layout_bench PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)
target_include_directories(wetsep_layout_bench PRIVATE ${CMAKE_SOURCE_DIR}/lib)
