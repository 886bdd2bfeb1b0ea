# GoogleTest suites, one executable per test file, labelled by folder (unit, validation,
# regression). Tests read reference data from ../shared/reference (WETSEP_SHARED_DIR) and fall back
# to tests/data/ for files copied there with their headers.
find_package(GTest REQUIRED)
include(GoogleTest)

function(wetsep_add_tests label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(stem ${src} NAME_WE)
    set(target ${label}_${stem})
    add_executable(${target} ${src})
    # Narrowest library: test_io_* need only the VTK layer, test_scene_* the case reader, ...
    if(stem MATCHES "^test_io_")
      set(lib wetsep_io)
    elseif(stem MATCHES "^test_scene_")
      set(lib wetsep_scene)
    elseif(stem MATCHES "^test_cli")
      set(lib wetsep_io)
    elseif(stem MATCHES "^test_geometry_")
      set(lib wetsep_geometry)
    else()
      set(lib wetsep)
    endif()
    target_link_libraries(${target} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE
      WETSEP_SHARED_DIR="${WETSEP_SHARED_DIR}"
      WETSEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      WETSEP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      WETSEP_CLI="$<TARGET_FILE:wetsep_cli>")
    if(stem MATCHES "^test_cli")
      add_dependencies(${target} wetsep_cli)
    endif()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

wetsep_add_tests(unit)
wetsep_add_tests(validation)
wetsep_add_tests(regression)
