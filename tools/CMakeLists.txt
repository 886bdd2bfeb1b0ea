file(GLOB WETSEP_TOOL_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(wetsep_cli ${WETSEP_TOOL_SOURCES})
set_target_properties(wetsep_cli PROPERTIES OUTPUT_NAME wetsep)
target_link_libraries(wetsep_cli PRIVATE wetsep wetsep_render CLI11::CLI11)
target_compile_definitions(wetsep_cli PRIVATE WETSEP_CASES_DIR="${CMAKE_SOURCE_DIR}/cases"
  # Reference data for `bench --dam-break`: the shared reference set, else the copies in tests/data.
  WETSEP_REFERENCE_DIRS="${WETSEP_SHARED_DIR}/reference|${CMAKE_SOURCE_DIR}/tests/data")
